//! `gazeflow eval policy`: closed-loop drives of a policy and of the expert on the same seeds,
//! per drive and in total, as a table and as JSON lines; bad input is named.

mod common;

use common::*;
use gazeflow_nn::Device;
use gazeflow_policy::{MarkSource, PolicyConfig, PolicyModel};
use std::time::Duration;

#[test]
fn drives_of_the_policy_and_the_expert_are_reported_per_seed_and_in_total() {
    let dir = TestDir::new("eval-policy");
    let model = dir.path.join("policy.bpk");
    let d = Device::flex();
    d.seed(3);
    let cfg = PolicyConfig::small(MarkSource::Recorded);
    gazeflow_policy::checkpoint::save(&PolicyModel::new(&cfg, &d), &cfg, &model).expect("policy");
    let m = model.to_str().expect("utf8");
    let run = |args: &[&str]| run_with_timeout(gazeflow(&dir.path, args), Duration::from_secs(300));
    let out = run(&[
        "eval", "policy", "--model", m, "--seeds", "5", "6", "--frames", "60", "--json",
    ]);
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    let rows: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    let drivers: Vec<&str> = rows
        .iter()
        .map(|r| r["driver"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(
        drivers,
        [
            "policy",
            "policy",
            "policy (total)",
            "expert",
            "expert",
            "expert (total)"
        ]
    );
    for r in &rows {
        for key in [
            "progress_m",
            "mean_abs_lateral_m",
            "steering_mse",
            "speed_mse",
        ] {
            assert!(r[key].as_f64().is_some_and(f64::is_finite), "{key}: {r}");
        }
    }
    assert_eq!(rows[2]["frames"], 120);
    let expert = &rows[5];
    assert_eq!(expert["off_track_events"], 0, "{expert}");
    assert!(expert["progress_m"].as_f64().expect("m") > 3.0, "{expert}");
    // An untrained policy does not imitate the expert: its offline error is measured.
    assert!(rows[2]["steering_mse"].as_f64().expect("mse") > 0.0);

    let out = run(&[
        "eval", "policy", "--model", m, "--seeds", "5", "6", "--frames", "30",
    ]);
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(
        t.contains("steering MSE") && t.contains("expert (total)"),
        "{t}"
    );
    // The headline: means over the tracks with intervals, clean tracks, the paired distance.
    assert!(t.contains("over 2 tracks, mean [95 % interval]"), "{t}");
    let expert = t
        .lines()
        .rev()
        .find(|l| l.starts_with("expert "))
        .expect("expert row");
    assert!(expert.ends_with("2 of 2") && expert.contains(" ["), "{t}");
    assert!(t.contains("paired by track"), "{t}");

    let out = run(&["eval", "policy", "--model", m, "--delay", "0"]);
    assert!(
        !out.status.success() && text(&out).contains("--delay"),
        "{}",
        text(&out)
    );
    let out = run(&["eval", "policy", "--model", "missing.bpk"]);
    assert!(
        !out.status.success() && text(&out).contains("missing"),
        "{}",
        text(&out)
    );
}

#[test]
fn bench_policy_prints_one_json_object_per_case() {
    let dir = TestDir::new("bench-policy");
    let args = [
        "bench",
        "policy",
        "--json",
        "--frames",
        "1",
        "--steps",
        "1",
        "--batch",
        "2",
        "--loop-frames",
        "20",
    ];
    let out = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(600));
    assert!(out.status.success(), "{}", text(&out));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    let cases: Vec<(&str, &str)> = lines
        .iter()
        .map(|l| {
            (
                l["case"].as_str().unwrap_or(""),
                l["preset"].as_str().unwrap_or(""),
            )
        })
        .collect();
    assert_eq!(
        cases,
        [
            ("inference", "small"),
            ("forward_unfolded", "small"),
            ("forward_folded", "small"),
            ("inference", "paper"),
            ("forward_unfolded", "paper"),
            ("forward_folded", "paper"),
            ("train_step", "small"),
            ("closed_loop", "small")
        ]
    );
    assert_eq!(lines[3]["params"], 11_349_122);
    assert_eq!(lines[7]["batch"], 20, "the closed loop's frames");
    for l in &lines {
        assert!(l["ms_per_frame"].as_f64().is_some_and(|v| v > 0.0), "{l}");
    }
}
