//! `gazeflow eval attention`: the shipped attention model's maps scored against a simulated
//! drive's recorded gaze, per recording and brightness, in JSON.

mod common;

use common::*;
use std::time::Duration;

/// The command's `--json` output, one object a line.
fn json_rows(out: &std::process::Output) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object a line"))
        .collect()
}

#[test]
fn eval_attention_scores_each_recording_and_brightness_against_the_gaze() {
    let dir = TestDir::new("eval-attention");
    let a = sim_drive(&dir, "a.mcap", "51", "60");
    let b = sim_drive(&dir, "b.mcap", "52", "60");
    let model = workspace().join("models/attention-small.bpk");
    let model = model.to_str().expect("utf8");
    let args = [
        "eval",
        "attention",
        "--model",
        model,
        "--data",
        &a,
        &b,
        "--every",
        "10",
        "--brightness",
        "1,1.85",
        "--json",
    ];
    let out = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(600));
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    let rows = json_rows(&out);
    // Two recordings and the summary, at each of two factors.
    assert_eq!(rows.len(), 6, "{t}");
    for r in rows.iter().filter(|r| r["recording"] != "all") {
        let cc = r["cc"].as_f64().expect("cc");
        assert!(cc > -1.0 && cc <= 1.0, "{r}");
        assert!(r["frames"].as_u64().unwrap_or(0) >= 5, "{r}");
        if r["brightness"] == 1.0 {
            // At 1 the map is the unperturbed one itself.
            let moved = r["cc_to_unperturbed"].as_f64().expect("cc_to_unperturbed");
            assert!((moved - 1.0).abs() < 1e-9, "{r}");
        }
    }
    let all: Vec<&serde_json::Value> = rows.iter().filter(|r| r["recording"] == "all").collect();
    assert_eq!(all.len(), 2, "{t}");
    assert_eq!(all[0]["cc"]["n"], 2, "{t}");

    let missing = dir.path.join("none.mcap");
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "eval",
                "attention",
                "--model",
                model,
                "--data",
                missing.to_str().expect("utf8"),
            ],
        ),
        Duration::from_secs(60),
    );
    assert!(!out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("none.mcap"), "{}", text(&out));
}

/// `gazeflow sim record` of drive `seed` with the eyes of `gaze_seed`.
fn driver(dir: &TestDir, seed: &str, gaze_seed: &str) -> String {
    let f = dir.path.join(format!("d{seed}-g{gaze_seed}.mcap"));
    let f = f.to_str().expect("utf8").to_string();
    let args = [
        "sim",
        "record",
        &f,
        "--frames",
        "45",
        "--no-scene",
        "--seed",
        seed,
        "--gaze-seed",
        gaze_seed,
    ];
    let out = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(120));
    assert!(out.status.success(), "{}", text(&out));
    f
}

#[test]
fn eval_observers_groups_drivers_by_drive_and_scores_each_against_the_others() {
    let dir = TestDir::new("eval-observers");
    let files = [
        driver(&dir, "51", "1"),
        driver(&dir, "52", "1"),
        driver(&dir, "51", "2"),
        driver(&dir, "52", "2"),
        driver(&dir, "51", "3"),
    ];
    let mut args = vec!["eval", "observers", "--every", "3", "--json", "--data"];
    args.extend(files.iter().map(String::as_str));
    let out = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(300));
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    let rows = json_rows(&out);
    let of = |drive: &str| -> Vec<&serde_json::Value> {
        rows.iter()
            .filter(|r| r["drive"].as_str().is_some_and(|d| d.ends_with(drive)))
            .collect()
    };
    // Drive 51 has three drivers (1 and 2 others, and the limit), drive 52 two.
    let (a, b) = (of("d51-g1.mcap"), of("d52-g1.mcap"));
    assert_eq!((a.len(), b.len()), (3, 2), "{t}");
    assert!(
        a.iter().all(|r| r["drivers"] == 3) && b.iter().all(|r| r["drivers"] == 2),
        "{t}"
    );
    for r in a.iter().chain(&b) {
        let cc = r["cc"].as_f64().expect("cc");
        assert!(cc > -1.0 && cc <= 1.0, "{r}");
        assert!(r["frames"].as_u64().unwrap_or(0) >= 5, "{r}");
    }
    let all: Vec<&serde_json::Value> = rows.iter().filter(|r| r["drive"] == "all").collect();
    // k = 1 over both drives, k = 2 over drive 51 alone, and the limit.
    assert_eq!(all.len(), 3, "{t}");
    assert_eq!(all[0]["cc"]["n"], 2, "{t}");
    assert_eq!(all[1]["cc"]["n"], 1, "{t}");

    // A drive with one driver has nothing to compare with: refused, by name.
    let args = ["eval", "observers", "--data", &files[0], &files[1]];
    let out = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(120));
    assert!(!out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("d51-g1.mcap"), "{}", text(&out));
}
