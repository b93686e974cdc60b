//! `gazeflow eval attention`: the shipped attention model's maps scored against a simulated
//! drive's recorded gaze, per recording and brightness, in JSON.

mod common;

use common::*;
use std::time::Duration;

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
    let rows: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object a line"))
        .collect();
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
