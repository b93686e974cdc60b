//! `gazeflow train detector` and `gazeflow eval detector` end to end on simulated drives: a
//! run with predicted attention writes its checkpoints, report and curves and caches the
//! attention maps beside the recordings; `--resume` continues it; the evaluation scores it per
//! brightness; the 3-channel baseline trains too; bad input is named.

mod common;

use common::*;
use std::path::Path;
use std::time::Duration;

fn cli(dir: &TestDir, args: &[&str]) -> std::process::Output {
    run_with_timeout(gazeflow(&dir.path, args), Duration::from_secs(900))
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("json")
}

const SMALL: &[&str] = &["--every", "6", "--batch", "4", "--warmup-epochs", "1"];

/// `gazeflow eval detector` of `model` on `data`, then `rest`.
fn eval_detector<'a>(model: &'a std::path::Path, data: &'a str, rest: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "eval",
        "detector",
        "--model",
        model.to_str().expect("utf8"),
        "--data",
        data,
    ];
    args.extend_from_slice(rest);
    args
}

/// The JSON objects a command printed, one a line.
fn json_lines(out: &std::process::Output) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

fn attention_model() -> String {
    workspace()
        .join("models/attention-small.bpk")
        .to_str()
        .expect("utf8")
        .to_string()
}

#[test]
fn a_run_with_predicted_attention_reports_caches_resumes_and_evaluates() {
    let dir = TestDir::new("train-detector");
    let a = sim_drive(&dir, "a.mcap", "31", "48");
    let b = sim_drive(&dir, "b.mcap", "32", "48");
    let out_dir = dir.path.join("run");
    let run = out_dir.to_str().expect("utf8");
    let model = attention_model();
    let mut args = vec![
        "train",
        "detector",
        &a,
        "--val",
        &b,
        "--epochs",
        "1",
        "--out",
        run,
        "--attention-model",
        &model,
    ];
    args.extend_from_slice(SMALL);
    let out = cli(&dir, &args);
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(t.contains("Att-YOLOv7"), "{t}");
    assert!(t.contains("attention maps predicted and cached"), "{t}");
    for f in [
        "last.bpk",
        "last.json",
        "best.bpk",
        "raw.bpk",
        "optimizer.bpk",
        "curves.png",
    ] {
        assert!(out_dir.join(f).exists(), "{f} missing:\n{t}");
    }
    // The maps of both recordings were cached beside them, keyed by the model's hash.
    let cached: Vec<_> = std::fs::read_dir(&dir.path)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".attention-") && n.ends_with(".mcap"))
        .collect();
    assert_eq!(cached.len(), 2, "{cached:?}");
    let report = json(&out_dir.join("report.json"));
    assert_eq!(report["epochs"].as_array().map(Vec::len), Some(1));
    assert_eq!(report["setup"]["attention"], "predicted");
    let map = report["epochs"][0]["val"]["map50_95"]
        .as_f64()
        .expect("map");
    assert!((0.0..=1.0).contains(&map), "{report}");

    // Resume to 2 epochs: one more row, the cache used (nothing predicted again).
    let mut args = vec![
        "train",
        "detector",
        &a,
        "--val",
        &b,
        "--epochs",
        "2",
        "--out",
        run,
        "--resume",
        "--attention-model",
        &model,
    ];
    args.extend_from_slice(SMALL);
    let out = cli(&dir, &args);
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(!t.contains("predicted and cached"), "{t}");
    let report = json(&out_dir.join("report.json"));
    let epochs: Vec<u64> = report["epochs"]
        .as_array()
        .expect("epochs")
        .iter()
        .filter_map(|e| e["epoch"].as_u64())
        .collect();
    assert_eq!(epochs, vec![1, 2]);

    // Evaluation per brightness, one JSON object each.
    let last = out_dir.join("last.bpk");
    let eval = eval_detector(
        &last,
        &b,
        &[
            "--brightness",
            "0.75,1",
            "--every",
            "6",
            "--json",
            "--attention-model",
            &model,
        ],
    );
    let out = cli(&dir, &eval);
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    let rows = json_lines(&out);
    assert_eq!(rows.len(), 2, "{t}");
    assert_eq!(rows[0]["brightness"], 0.75);
    assert_eq!(rows[1]["attention"], "predicted");
    assert!(rows.iter().all(|r| r["frames"].as_u64() == Some(8)), "{t}");
    // The darkened frames' maps went to a cache of their own: a second evaluation predicts
    // nothing and scores the same.
    assert!(t.contains("attention maps predicted and cached"), "{t}");
    let darkened = std::fs::read_dir(&dir.path)
        .expect("test dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("-brightness0.75."))
        .count();
    assert_eq!(darkened, 1, "one cache for the darkened frames of b.mcap");
    let again = cli(&dir, &eval);
    let t = text(&again);
    assert!(again.status.success(), "{t}");
    assert!(!t.contains("attention maps predicted"), "{t}");
    assert_eq!(json_lines(&again), rows);
    // One factor reads the recording as it goes, several decode its frames once: the same
    // scores, to the last bit.
    let single = eval_detector(
        &last,
        &b,
        &[
            "--brightness",
            "0.75",
            "--every",
            "6",
            "--json",
            "--attention-model",
            &model,
        ],
    );
    let out = cli(&dir, &single);
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(json_lines(&out), rows[..1].to_vec());
}

#[test]
fn the_baseline_has_three_channels_and_bad_input_is_named() {
    let dir = TestDir::new("train-detector-baseline");
    let a = sim_drive(&dir, "a.mcap", "33", "48");
    let b = sim_drive(&dir, "b.mcap", "34", "48");
    let out_dir = dir.path.join("run");
    let run = out_dir.to_str().expect("utf8");
    let mut args = vec![
        "train",
        "detector",
        &a,
        &b,
        "--epochs",
        "1",
        "--out",
        run,
        "--attention",
        "none",
        "--no-mosaic",
    ];
    args.extend_from_slice(SMALL);
    let out = cli(&dir, &args);
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(t.contains("YOLOv7") && !t.contains("Att-YOLOv7"), "{t}");
    let cfg = json(&out_dir.join("last.json"));
    assert_eq!(cfg["in_channels"], 3);
    let report = json(&out_dir.join("report.json"));
    assert_eq!(report["setup"]["mosaic"], false);
    // The last recording was held out.
    assert_eq!(report["setup"]["val"][0]["path"], b.as_str());

    // A 3-channel model cannot take an attention channel.
    let last = out_dir.join("last.bpk");
    let out = cli(
        &dir,
        &eval_detector(&last, &b, &["--attention", "recorded"]),
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        text(&out).contains("the model takes 3 channels"),
        "{}",
        text(&out)
    );
    // One recording and no --val: no split by recording is possible.
    let out = cli(
        &dir,
        &["train", "detector", &a, "--attention", "none", "--out", run],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out).contains("--val"), "{}", text(&out));
    // Unknown attention channel, missing attention model.
    let out = cli(&dir, &["train", "detector", &a, &b, "--attention", "gaze"]);
    assert!(
        text(&out).contains("one of predicted, recorded, none"),
        "{}",
        text(&out)
    );
    let out = cli(
        &dir,
        &[
            "train",
            "detector",
            &a,
            &b,
            "--attention-model",
            "/nonexistent/model.bpk",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out).contains("/nonexistent/model"), "{}", text(&out));
}

#[test]
fn bench_detector_prints_one_json_object_per_case() {
    let dir = TestDir::new("bench-detector");
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "bench", "detector", "--json", "--frames", "1", "--steps", "1", "--batch", "2",
            ],
        ),
        Duration::from_secs(600),
    );
    assert!(out.status.success(), "{}", text(&out));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    // Three inference cases for each of small and tiny with 3 and 4 channels, then one
    // sample's augmentation and a training step of small with each.
    assert_eq!(lines.len(), 3 * 4 + 2 + 2, "{lines:?}");
    let steps: Vec<_> = lines.iter().filter(|l| l["case"] == "train_step").collect();
    assert_eq!(steps.len(), 2);
    let augments = lines.iter().filter(|l| l["case"] == "augment").count();
    assert_eq!(augments, 2, "{lines:?}");
    for s in &steps {
        assert_eq!(
            (s["preset"].as_str(), s["batch"].as_u64()),
            (Some("small"), Some(2))
        );
    }
    for l in &lines {
        assert!(l["ms_per_frame"].as_f64().is_some_and(|v| v > 0.0), "{l}");
        assert!(l["params"].as_u64().is_some_and(|p| p > 100_000), "{l}");
    }
    // `--presets` picks the inference presets; the training rows stay.
    let small = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "bench",
                "detector",
                "--json",
                "--presets",
                "small",
                "--frames",
                "1",
                "--steps",
                "1",
                "--batch",
                "2",
            ],
        ),
        Duration::from_secs(600),
    );
    assert!(small.status.success(), "{}", text(&small));
    let cases = json_lines(&small);
    assert_eq!(cases.len(), 3 * 2 + 2 + 2, "{cases:?}");
    assert!(cases.iter().all(|l| l["preset"] == "small"), "{cases:?}");
    // A count of zero is refused, not timed.
    let zero = run_with_timeout(
        gazeflow(&dir.path, &["bench", "detector", "--steps", "0"]),
        Duration::from_secs(60),
    );
    assert!(
        !zero.status.success() && text(&zero).contains("--steps"),
        "{}",
        text(&zero)
    );
}
