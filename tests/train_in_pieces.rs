//! A training run in pieces is the same run: for each model, two epochs in one go and the same
//! two epochs as `--stop-after 1` then `--resume` give the same report, row for row and digit for
//! digit (losses, held-out scores, learning rates, the best epoch), timings aside. This is what
//! lets a long run be cut into pieces that each fit a session, and what any change to the
//! training loop must keep.

mod common;

use common::*;
use std::path::Path;
use std::time::Duration;

fn cli(dir: &TestDir, args: &[String]) {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(600));
    assert!(out.status.success(), "{}", text(&out));
}

/// The report's epochs without the timing fields, and its best epoch.
fn rows(run: &Path) -> (Vec<serde_json::Value>, serde_json::Value) {
    let text = std::fs::read_to_string(run.join("report.json")).expect("report");
    let report: serde_json::Value = serde_json::from_str(&text).expect("json");
    let rows = report["epochs"]
        .as_array()
        .expect("epochs")
        .iter()
        .map(|e| {
            let mut e = e.clone();
            let row = e.as_object_mut().expect("row");
            row.retain(|k, _| !k.ends_with("_per_s"));
            e
        })
        .collect();
    (rows, report["best_epoch"].clone())
}

/// `model`'s two runs on the same data: in one go, and in two pieces.
fn same_in_pieces(dir: &TestDir, model: &str, data: &[String]) {
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path.join(format!("{model}-{name}"));
        let mut args: Vec<String> = ["train", model].iter().map(|s| s.to_string()).collect();
        args.extend(data.iter().cloned());
        args.extend(["--epochs", "2", "--out"].iter().map(|s| s.to_string()));
        args.push(out.to_str().expect("utf8").to_string());
        args.extend(extra.iter().map(|s| s.to_string()));
        cli(dir, &args);
        out
    };
    let whole = run("whole", &[]);
    let pieces = run("pieces", &["--stop-after", "1"]);
    let (first, _) = rows(&pieces);
    assert_eq!(first.len(), 1, "{model}: --stop-after 1 ran {first:?}");
    run("pieces", &["--resume"]);
    let (a, best_a) = rows(&whole);
    let (b, best_b) = rows(&pieces);
    assert_eq!(a.len(), 2, "{model}: {a:?}");
    assert_eq!(a, b, "{model}: the run in pieces differs");
    assert_eq!(best_a, best_b, "{model}");
}

#[test]
fn each_model_trains_the_same_in_pieces_as_in_one_go() {
    let dir = TestDir::new("train-in-pieces");
    let a = sim_drive(&dir, "a.mcap", "51", "48");
    let b = sim_drive(&dir, "b.mcap", "52", "24");
    let data = |extra: &[&str]| -> Vec<String> {
        [a.as_str(), "--val", b.as_str()]
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .collect()
    };
    same_in_pieces(&dir, "policy", &data(&["--every", "2", "--batch", "8"]));
    same_in_pieces(
        &dir,
        "detector",
        &data(&[
            "--every",
            "6",
            "--batch",
            "4",
            "--warmup-epochs",
            "1",
            "--attention",
            "none",
        ]),
    );
    same_in_pieces(
        &dir,
        "attention",
        &data(&["--every", "4", "--batch", "4", "--warmup-steps", "2"]),
    );
}
