//! `gazeflow train attention` end to end on simulated drives: a run writes its checkpoints,
//! report (epochs, baselines, held-out scores) and curves; `--resume` continues the same run;
//! a split by time keeps a gap between training and held-out frames; bad input is named.

mod common;

use common::*;
use std::path::Path;
use std::time::Duration;

fn train(dir: &TestDir, args: &[&str]) -> std::process::Output {
    let mut all = vec!["train", "attention"];
    all.extend_from_slice(args);
    run_with_timeout(gazeflow(&dir.path, &all), Duration::from_secs(900))
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("json")
}

const SMALL: &[&str] = &[
    "--every",
    "6",
    "--batch",
    "4",
    "--scale",
    "0.125",
    "--warmup-steps",
    "1",
];

#[test]
fn a_run_reports_resumes_and_its_checkpoint_loads() {
    let dir = TestDir::new("train-attention");
    let a = sim_drive(&dir, "a.mcap", "21", "60");
    let b = sim_drive(&dir, "b.mcap", "22", "60");
    let run = dir.path.join("run");
    let run_s = run.to_str().expect("utf8");
    let mut args = vec![
        a.as_str(),
        "--val",
        b.as_str(),
        "--epochs",
        "2",
        "--out",
        run_s,
    ];
    args.extend_from_slice(SMALL);
    let out = train(&dir, &args);
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("centre bias") && stdout.contains("previous map"),
        "{stdout}"
    );

    let report = json(&run.join("report.json"));
    let epochs = report["epochs"].as_array().expect("epochs");
    assert_eq!(epochs.len(), 2);
    assert_eq!(report["sources"][0]["train"], 10);
    assert_eq!(report["sources"][1]["val"], 10);
    for key in ["cc", "nss", "kld", "sim"] {
        assert!(
            report["held_out_model"][key]
                .as_f64()
                .is_some_and(f64::is_finite),
            "{key}"
        );
        assert!(report["baselines"]["centre_bias"][key]
            .as_f64()
            .is_some_and(f64::is_finite));
    }
    // The previous map is nearly the current one: a baseline that is hard to beat.
    assert!(
        report["baselines"]["previous_map"]["cc"]
            .as_f64()
            .unwrap_or(0.0)
            > 0.8
    );
    assert!(report["command"]
        .as_str()
        .unwrap_or("")
        .contains("train attention"));
    let png = image::open(run.join("curves.png")).expect("curves.png");
    assert!(png.width() >= 800 && png.height() >= 500);
    let progress = json(&run.join("progress.json"));
    assert_eq!(
        (progress["epochs_done"].as_u64(), progress["step"].as_u64()),
        (Some(2), Some(6))
    );
    let (best, cfg) = gazeflow_attention::checkpoint::load(
        &run.join("best.bpk"),
        None,
        &gazeflow_attention::Device::flex(),
    )
    .expect("best checkpoint loads");
    assert_eq!(cfg.input.scale, 0.125, "--scale is the model's input size");
    // 106x40 padded to 128x64; the prior starts as the training data's mean map.
    assert_eq!(
        cfg.prior,
        Some([64, 128]),
        "the prior follows the input size"
    );
    let peak: f32 = best
        .centre_prior
        .expect("the small preset has a centre prior")
        .val()
        .max()
        .into_scalar();
    assert!(peak > 0.05, "prior peak {peak}: not set from the data");

    // Resume to a third epoch: the first two stay as they were, the schedule goes on.
    let mut args = vec![
        a.as_str(),
        "--val",
        b.as_str(),
        "--epochs",
        "3",
        "--out",
        run_s,
        "--resume",
    ];
    args.extend_from_slice(SMALL);
    let out = train(&dir, &args);
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("resuming after epoch 2"),
        "{}",
        text(&out)
    );
    let resumed = json(&run.join("report.json"));
    let again = resumed["epochs"].as_array().expect("epochs");
    assert_eq!(again.len(), 3);
    assert_eq!(again[..2], epochs[..]);
    assert_eq!(json(&run.join("progress.json"))["step"], 9);

    // From that checkpoint without its prior: the saved model and its config agree.
    let plain = dir.path.join("plain");
    let best = run.join("best.bpk");
    let mut args = vec![
        a.as_str(),
        "--val",
        b.as_str(),
        "--epochs",
        "1",
        "--init",
        best.to_str().expect("utf8"),
        "--no-prior",
        "--out",
        plain.to_str().expect("utf8"),
    ];
    args.extend_from_slice(SMALL);
    let out = train(&dir, &args);
    assert!(out.status.success(), "{}", text(&out));
    let (model, cfg) = gazeflow_attention::checkpoint::load(
        &plain.join("last.bpk"),
        None,
        &gazeflow_attention::Device::flex(),
    )
    .expect("checkpoint without a prior loads");
    assert_eq!(cfg.prior, None);
    assert!(model.centre_prior.is_none());
    // The saved model is the one that was trained and scored (the report scores the reloaded
    // best checkpoint, the epoch line the model in memory).
    let report = json(&plain.join("report.json"));
    let (reloaded, trained) = (
        report["held_out_model"]["cc"].as_f64().unwrap_or(f64::NAN),
        report["epochs"][0]["val"]["cc"]
            .as_f64()
            .unwrap_or(f64::NAN),
    );
    assert!(
        (reloaded - trained).abs() < 1e-6,
        "reloaded CC {reloaded} vs trained {trained}"
    );
}

#[test]
fn a_split_by_time_keeps_a_gap_and_bad_input_is_named() {
    let dir = TestDir::new("train-split");
    let a = sim_drive(&dir, "a.mcap", "23", "120");
    let run = dir.path.join("run");
    let mut args = vec![
        a.as_str(),
        "--val-split",
        "0.5",
        "--epochs",
        "1",
        "--no-prior",
        "--out",
        run.to_str().expect("utf8"),
    ];
    args.extend_from_slice(SMALL);
    let out = train(&dir, &args);
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        json(&run.join("last.json"))["prior"].is_null(),
        "--no-prior leaves the prior out"
    );
    let src = &json(&run.join("report.json"))["sources"][0];
    let (tr, va) = (
        src["train"].as_u64().unwrap_or(0),
        src["val"].as_u64().unwrap_or(0),
    );
    // 20 examples (one in 6 of 120 frames); a second (5 examples) before the boundary is dropped.
    assert!(
        tr > 0 && va > 0 && tr + va < 20 && tr + va >= 14,
        "train {tr} val {va}"
    );

    let missing = dir.path.join("nope.mcap");
    let out = train(&dir, &[missing.to_str().expect("utf8"), "--epochs", "1"]);
    assert!(!out.status.success());
    assert!(text(&out).contains("nope.mcap"), "{}", text(&out));
    let out = train(&dir, &[&a, "--val-split", "1.5"]);
    assert!(!out.status.success());
    assert!(text(&out).contains("--val-split"), "{}", text(&out));
    let out = train(
        &dir,
        &[&a, "--out", run.to_str().expect("utf8"), "--preset", "huge"],
    );
    // A closed set: refused while parsing, with the names it could have been.
    let t = text(&out);
    assert!(!out.status.success(), "{t}");
    assert!(t.contains("invalid value 'huge' for '--preset"), "{t}");
    assert!(t.contains("small, resnet18, resnet34"), "{t}");
}

#[test]
fn bench_attention_prints_one_json_object_per_case() {
    let dir = TestDir::new("bench-attention");
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "bench",
                "attention",
                "--json",
                "--presets",
                "small",
                "--train",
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
    assert!(out.status.success(), "{}", text(&out));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    let cases: Vec<_> = lines.iter().map(|l| l["case"].as_str()).collect();
    assert_eq!(
        cases,
        [
            Some("inference"),
            Some("forward_unfolded"),
            Some("forward_folded"),
            Some("train_step")
        ]
    );
    for l in &lines {
        assert_eq!(l["params"], 1_047_284);
        assert!(l["ms_per_frame"].as_f64().is_some_and(|v| v > 0.0), "{l}");
        assert!(l["fps"].as_f64().is_some_and(|v| v > 0.0), "{l}");
    }
    assert_eq!(lines[3]["batch"], 2);
}
