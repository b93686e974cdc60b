//! Glass to command: a graph (the default one unless told otherwise) runs for a while in real
//! time with its logger, plus the shipped policy in open loop (reading the camera and the
//! projector, as on the car; its commands go nowhere); then, per stage, the latency from a car
//! frame's capture to the stage's output, from the lineage every message carries (publish time
//! − capture time of the source frame), and the share of the camera's frames the stage
//! handled. Measured at the logger, so a stage that skips frames shows it in `processed_pct`.

use anyhow::{Context, Result};
use gazeflow_graph::source::{load_checked, to_stderr, GraphSource};
use gazeflow_launcher::{self as launcher, RunOptions};
use gazeflow_record::scan::scan;
use serde::Serialize;
use std::path::Path;
use std::time::Duration;

#[derive(Serialize)]
struct Stage {
    stage: String,
    messages: u64,
    processed_pct: f64,
    skipped_pct: f64,
    p50_ms: f64,
    p99_ms: f64,
    max_ms: f64,
}

/// The open-loop policy and the logger's file, added over the graph.
fn overlay(rec: &Path, policy: bool) -> String {
    let mut text = format!(
        "nodes:\n  - id: log\n    params: {{path: \"{}\"}}\n",
        rec.display()
    );
    if policy {
        text.push_str(
            "    inputs:\n      command: policy/command\n  - id: policy\n    path: policy\n    params: {model: models/policy-small.bpk}\n    env: {RAYON_NUM_THREADS: \"1\"}\n    inputs:\n      frame: {source: camera/frame, queue_size: 2, policy: drop_oldest}\n      points: {source: projector/points, queue_size: 64}\n",
        );
    }
    text
}

/// `gazeflow bench graph`: with the policy node or without, building the nodes first or
/// starting the binaries that are there.
pub fn main(json: bool, file: &Path, secs: u32, (policy, build): (bool, bool)) -> Result<i32> {
    let dir = std::env::current_dir()?.join(".gazeflow/bench");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let rec = dir.join("bench-graph.mcap");
    let _ = std::fs::remove_file(&rec);
    let over = dir.join("bench-graph-overlay.yaml");
    std::fs::write(&over, overlay(&rec, policy))?;
    let args = GraphSource {
        file: file.to_owned(),
        overlays: vec![over],
        sets: vec![format!("camera.params.frames={}", secs * 30)],
    };
    let (graph, manifests) = load_checked(&args, &mut to_stderr).context(
        "the graph with the benchmark's overlay does not check (it needs nodes `camera` and `log`)",
    )?;
    let mut opts = RunOptions::quiet(
        std::env::current_dir()?,
        Some(Duration::from_secs(u64::from(secs) + 60)),
    );
    opts.no_build = !build;
    launcher::run(&graph, &manifests, &opts)?;
    let mut info = scan(&rec).with_context(|| format!("the run's recording {}", rec.display()))?;
    let frames = info
        .topics
        .get("camera/frame")
        .map_or(0, |t| t.count)
        .max(1);
    let mut stages = Vec::new();
    for (topic, t) in &mut info.topics {
        t.pipeline_ms.sort_by(f64::total_cmp);
        let processed = 100.0 * t.count as f64 / frames as f64;
        stages.push(Stage {
            stage: topic.clone(),
            messages: t.count,
            processed_pct: processed,
            skipped_pct: (100.0 - processed).max(0.0),
            p50_ms: super::percentile(&t.pipeline_ms, 0.5),
            p99_ms: super::percentile(&t.pipeline_ms, 0.99),
            max_ms: t.pipeline_ms.last().copied().unwrap_or(f64::NAN),
        });
    }
    if json {
        for s in &stages {
            println!("{}", serde_json::to_string(s)?);
        }
        return Ok(0);
    }
    println!(
        "{} for {secs} s{}; latency = publish − capture of the car frame it came from",
        file.display(),
        if policy {
            ", with the policy in open loop"
        } else {
            ""
        }
    );
    println!(
        "{:<24} {:>8} {:>10} {:>9} {:>9} {:>9} {:>9}",
        "stage", "messages", "processed", "skipped", "p50 ms", "p99 ms", "max ms"
    );
    for s in &stages {
        println!(
            "{:<24} {:>8} {:>9.1}% {:>8.1}% {:>9.1} {:>9.1} {:>9.1}",
            s.stage, s.messages, s.processed_pct, s.skipped_pct, s.p50_ms, s.p99_ms, s.max_ms
        );
    }
    println!("(gaze and scene streams have their own rates: their shares are not of frames)");
    Ok(0)
}
