//! `gazeflow train policy` end to end on simulated drives: a run with recorded marks writes its
//! checkpoints, report and curves; `--resume` continues it to the asked epochs; a budget trains
//! on its seeded share; predicted marks use the attention model's cached maps; bad input is
//! named.

mod common;

use common::*;
use std::path::Path;
use std::time::Duration;

fn cli(dir: &TestDir, args: &[&str]) -> std::process::Output {
    run_with_timeout(gazeflow(&dir.path, args), Duration::from_secs(600))
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("json")
}

#[test]
fn a_run_reports_resumes_and_takes_a_budget() {
    let dir = TestDir::new("train-policy");
    let a = sim_drive(&dir, "a.mcap", "41", "60");
    let b = sim_drive(&dir, "b.mcap", "42", "30");
    let out_dir = dir.path.join("run");
    let run = out_dir.to_str().expect("utf8");
    let base = [
        "train", "policy", &a, "--val", &b, "--every", "2", "--batch", "8", "--out", run,
    ];
    let with = |extra: &[&str]| -> Vec<String> {
        base.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let args = with(&["--epochs", "1"]);
    let out = cli(&dir, &args.iter().map(String::as_str).collect::<Vec<_>>());
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(t.contains("30 training examples"), "{t}");
    assert!(t.contains("marks recorded"), "{t}");
    for f in [
        "last.bpk",
        "last.json",
        "best.bpk",
        "optimizer.bpk",
        "progress.json",
        "curves.png",
    ] {
        assert!(out_dir.join(f).exists(), "{f} missing:\n{t}");
    }
    let report = json(&out_dir.join("report.json"));
    assert_eq!(report["setup"]["marks"], "recorded");
    let mse = report["epochs"][0]["val"]["mse"].as_f64().expect("mse");
    assert!(mse.is_finite() && mse > 0.0, "{mse}");
    // The output scale was set from the training speeds.
    let cfg = json(&out_dir.join("last.json"));
    assert!(
        cfg["output"]["speed_offset"].as_f64().expect("offset") > 0.1,
        "{cfg}"
    );

    let args = with(&["--epochs", "2", "--resume"]);
    let out = cli(&dir, &args.iter().map(String::as_str).collect::<Vec<_>>());
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(t.contains("epoch   2"), "{t}");
    assert!(
        !t.contains("epoch   1 "),
        "the finished epoch is not run again:\n{t}"
    );
    let report = json(&out_dir.join("report.json"));
    assert_eq!(report["epochs"].as_array().map(Vec::len), Some(2));

    let budget_dir = dir.path.join("budget");
    let args: Vec<String> = [
        "train", "policy", &a, "--val", &b, "--every", "2", "--batch", "8", "--epochs", "1",
        "--budget", "0.2", "--marks", "none", "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([budget_dir.to_str().expect("utf8").to_string()])
    .collect();
    let out = cli(&dir, &args.iter().map(String::as_str).collect::<Vec<_>>());
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(
        t.contains("6 training examples (6 of 30 at budget 0.2)"),
        "{t}"
    );
    assert_eq!(
        json(&budget_dir.join("report.json"))["setup"]["marks"],
        "none"
    );
}

#[test]
fn predicted_marks_come_from_the_attention_model_and_bad_input_is_named() {
    let dir = TestDir::new("train-policy-predicted");
    let a = sim_drive(&dir, "a.mcap", "43", "20");
    let b = sim_drive(&dir, "b.mcap", "44", "12");
    let model = workspace().join("models/attention-small.bpk");
    let model = model.to_str().expect("utf8");
    let run = dir.path.join("run");
    let run = run.to_str().expect("utf8");
    let out = cli(
        &dir,
        &[
            "train",
            "policy",
            &a,
            "--val",
            &b,
            "--every",
            "4",
            "--batch",
            "4",
            "--epochs",
            "1",
            "--marks",
            "predicted",
            "--attention-model",
            model,
            "--out",
            run,
        ],
    );
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(t.contains("attention maps predicted and cached"), "{t}");
    let report = json(&Path::new(run).join("report.json"));
    assert_eq!(report["setup"]["marks"], "predicted");
    let points = report["setup"]["train"][0]["points"]
        .as_u64()
        .expect("points");
    assert!(
        points > 0,
        "peaks of the predicted maps became marks: {report}"
    );

    let bad = |args: &[&str], needle: &str| {
        let out = cli(&dir, args);
        let t = text(&out);
        assert!(!out.status.success(), "{t}");
        assert!(t.contains(needle), "wanted `{needle}`:\n{t}");
    };
    bad(
        &["train", "policy", &a, "--marks", "gaze"],
        "unknown marks `gaze`",
    );
    bad(&["train", "policy", &a], "--val");
    bad(
        &["train", "policy", &a, "--val", &b, "--budget", "0"],
        "--budget",
    );
    bad(
        &["train", "policy", &a, "--val", &b, "--preset", "huge"],
        "[possible values: small, paper]",
    );
    let nothing = dir.path.join("missing.mcap");
    bad(
        &[
            "train",
            "policy",
            &a,
            "--val",
            nothing.to_str().expect("utf8"),
        ],
        "missing.mcap",
    );
}

/// Interactive imitation at a tiny scale: round 0 clones the expert; round 1 drives that policy
/// on another track with the expert labelling every frame, and trains on the original frames
/// and the new ones; a run stopped inside round 1 goes on with `--resume` without driving again.
#[test]
fn dagger_rounds_add_expert_labelled_drives_and_resume() {
    let dir = TestDir::new("train-policy-dagger");
    let a = sim_drive(&dir, "a.mcap", "41", "60");
    let b = sim_drive(&dir, "b.mcap", "42", "30");
    let out_dir = dir.path.join("dagger");
    let run = out_dir.to_str().expect("utf8");
    let base = [
        "train",
        "policy",
        &a,
        "--val",
        &b,
        "--every",
        "2",
        "--batch",
        "8",
        "--epochs",
        "1",
        "--dagger",
        "1",
        "--drive-seeds",
        "43",
        "--drive-frames",
        "40",
        "--round-epochs",
        "2",
        "--round-lr",
        "0.0003",
        "--out",
        run,
    ];
    let with = |extra: &[&str]| -> Vec<String> {
        base.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let call = |args: Vec<String>| cli(&dir, &args.iter().map(String::as_str).collect::<Vec<_>>());

    let out = call(with(&["--stop-after", "1"]));
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(t.contains("stopped in round 1 after epoch 1 of 2"), "{t}");
    let drive = out_dir.join("round-1/drives/seed-43.mcap");
    assert!(drive.exists(), "{t}");
    let facts = json(&out_dir.join("round-1/drives/seed-43.json"));
    assert_eq!(facts["driver"], "policy", "{facts}");
    assert_eq!(facts["frames"], 40, "{facts}");
    // The expert's command labelled every new frame: 30 original examples and 20 new ones.
    let r0 = json(&out_dir.join("round-0/report.json"));
    let r1 = json(&out_dir.join("round-1/report.json"));
    assert_eq!(r0["setup"]["examples"], 30, "{r0}");
    assert_eq!(r1["setup"]["examples"], 50, "{r1}");
    assert_eq!(r1["epochs"].as_array().map(Vec::len), Some(1));
    assert_eq!(
        (r0["setup"]["lr"].as_f64(), r1["setup"]["lr"].as_f64()),
        (Some(1e-3), Some(3e-4))
    );
    let recorded = std::fs::metadata(&drive)
        .and_then(|m| m.modified())
        .expect("mtime");

    let out = call(with(&[]));
    let t = text(&out);
    assert!(
        !out.status.success(),
        "an existing run is never overwritten:\n{t}"
    );
    assert!(t.contains("--resume"), "{t}");
    let out = call(with(&["--beta", "1.5", "--resume"]));
    assert!(
        !out.status.success() && text(&out).contains("--beta"),
        "{}",
        text(&out)
    );

    let out = call(with(&["--resume"]));
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(t.contains("epoch   2"), "{t}");
    let again = std::fs::metadata(&drive)
        .and_then(|m| m.modified())
        .expect("mtime");
    assert_eq!(recorded, again, "the finished drive was recorded again");
    let report = json(&out_dir.join("dagger.json"));
    let rounds = report["rounds"].as_array().expect("rounds");
    assert_eq!(rounds.len(), 2, "{report}");
    assert_eq!(rounds[1]["epochs"], 2, "{report}");
    assert_eq!(rounds[1]["beta"], 0.5, "{report}");
    assert!(out_dir.join("round-1/best.bpk").exists());
}

/// `--tracks-per-round` gives each round its own tracks from the pool, and `--select-seeds`
/// chooses each round's policy (best.bpk or last.bpk) by closed-loop drives on validation
/// tracks: the choice is a file, in dagger.json, and is what the next round drives.
#[test]
fn dagger_rounds_take_new_tracks_and_choose_their_policy_by_driving() {
    let dir = TestDir::new("train-policy-dagger-select");
    let a = sim_drive(&dir, "a.mcap", "41", "60");
    let b = sim_drive(&dir, "b.mcap", "42", "30");
    let out_dir = dir.path.join("dagger");
    let args = [
        "train",
        "policy",
        &a,
        "--val",
        &b,
        "--every",
        "2",
        "--batch",
        "8",
        "--epochs",
        "2",
        "--dagger",
        "1",
        "--drive-seeds",
        "43",
        "45",
        "--tracks-per-round",
        "1",
        "--select-seeds",
        "44",
        "--drive-frames",
        "40",
        "--round-epochs",
        "1",
        "--out",
        out_dir.to_str().expect("utf8"),
    ];
    let out = cli(&dir, &args);
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(out_dir.join("round-1/drives/seed-43.mcap").exists(), "{t}");
    assert!(!out_dir.join("round-1/drives/seed-45.mcap").exists(), "{t}");
    let report = json(&out_dir.join("dagger.json"));
    for r in 0..2 {
        let chosen = &report["rounds"][r]["selection"]["chosen"];
        assert!(chosen == "best" || chosen == "last", "{report}");
        assert_eq!(report["rounds"][r]["selection"]["seeds"][0], 44, "{report}");
        let policy = out_dir.join(format!("round-{r}/policy.bpk"));
        let from = out_dir.join(format!("round-{r}/{}.bpk", chosen.as_str().unwrap_or("")));
        assert_eq!(
            std::fs::read(&policy).expect("policy.bpk"),
            std::fs::read(&from).expect("the chosen checkpoint"),
            "round {r}"
        );
    }
    assert!(t.contains("validation tracks without leaving them"), "{t}");
    assert!(t.contains("round-1/policy.bpk"), "{t}");
    let mut bad = args.to_vec();
    bad[17] = "3";
    assert_eq!(bad[16], "--tracks-per-round");
    let bad = cli(&dir, &bad);
    assert!(!bad.status.success() && text(&bad).contains("--tracks-per-round"));
}
