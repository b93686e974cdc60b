//! The graph-level benchmarks print one JSON object per row with the keys their tables promise
//! (the figures themselves live in BENCHMARKS.md, not in tests).

mod common;

use common::*;
use std::time::Duration;

fn json_rows(out: &std::process::Output) -> Vec<serde_json::Value> {
    assert!(out.status.success(), "{}", text(out));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

/// A camera at 320x240, the projector and the logger, named `NAME` (graphs running at once
/// need names of their own).
const SMALL_GRAPH: &str = "name: NAME\nnodes:\n  - id: camera\n    path: camera-source\n    params: {width: 320, height: 240, scene_width: 320, scene_height: 180}\n  - id: projector\n    path: gaze-projector\n    inputs:\n      frame: {source: camera/frame, queue_size: 8}\n      scene: {source: camera/scene, queue_size: 8}\n      gaze: camera/gaze\n  - id: log\n    path: logger\n    inputs:\n      frame: camera/frame\n      points: projector/points\n";

#[test]
fn bench_graph_reports_every_stage_of_a_graph() {
    let dir = TestDir::new("bench-graph");
    let file = dir.write("g.yaml", &SMALL_GRAPH.replace("NAME", "bench_graph_test"));
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "bench",
                "graph",
                "--file",
                file.to_str().expect("utf8"),
                "--secs",
                "3",
                "--no-policy",
                "--json",
            ],
        ),
        Duration::from_secs(240),
    );
    let rows = json_rows(&out);
    let row = |stage: &str| {
        rows.iter()
            .find(|r| r["stage"] == stage)
            .unwrap_or_else(|| panic!("no row for {stage}: {rows:?}"))
    };
    assert_eq!(row("camera/frame")["messages"], 90);
    let points = row("projector/points");
    for key in ["processed_pct", "skipped_pct", "p50_ms", "p99_ms", "max_ms"] {
        assert!(points[key].as_f64().is_some(), "{key}: {points}");
    }
    let (p50, p99) = (
        points["p50_ms"].as_f64().unwrap_or(-1.0),
        points["p99_ms"].as_f64().unwrap_or(-1.0),
    );
    assert!(p50 > 0.0 && p99 >= p50, "{points}");
}

#[test]
fn bench_graph_starts_the_binaries_that_are_there_with_no_build() {
    let dir = TestDir::new("bench-graph-no-build");
    let file = dir.write(
        "g.yaml",
        &SMALL_GRAPH.replace("NAME", "bench_graph_no_build"),
    );
    let file = file.to_str().expect("utf8");
    let bench = |extra: &[&str]| {
        let mut args = vec![
            "bench",
            "graph",
            "--file",
            file,
            "--secs",
            "1",
            "--no-policy",
        ];
        args.extend_from_slice(extra);
        let mut cmd = gazeflow(&dir.path, &args);
        // A cargo that always fails: only a run that does not build can succeed.
        cmd.env("CARGO", "false");
        run_with_timeout(cmd, Duration::from_secs(240))
    };
    let built = bench(&["--json"]);
    assert!(!built.status.success(), "{}", text(&built));
    let rows = json_rows(&bench(&["--json", "--no-build"]));
    let frames = rows.iter().find(|r| r["stage"] == "camera/frame");
    assert_eq!(
        frames.map(|r| r["messages"].clone()),
        Some(30.into()),
        "{rows:?}"
    );
}

#[test]
#[ignore = "needs Node.js and tests/foxglove/node_modules (tests/run installs them); run with --include-ignored (CI does)"]
fn bench_foxglove_reports_one_row_per_case() {
    let dir = TestDir::new("bench-foxglove");
    let out = run_with_timeout(
        gazeflow(&dir.path, &["bench", "foxglove", "--secs", "1", "--json"]),
        Duration::from_secs(300),
    );
    let rows = json_rows(&out);
    assert_eq!(rows.len(), 5, "{rows:?}");
    for r in &rows {
        for key in [
            "fps",
            "p50_us",
            "p99_us",
            "max_us",
            "mb_per_s",
            "bridge_cpu_percent",
        ] {
            assert!(r[key].as_f64().is_some(), "{key}: {r}");
        }
        assert!(r["received"].as_u64() > Some(0), "{r}");
    }
}
