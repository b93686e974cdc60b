//! Chaos: a graph with every node kind; each node is killed with SIGKILL in turn, then the
//! launcher once. Restart policies are followed, no corrupt frame reaches the check, every
//! recording is readable (recovered where the kill cut it), and nothing of ours remains.

mod common;

use common::*;
use gazeflow_attention::{checkpoint, AttentionModel, Device, ModelConfig};
use std::time::{Duration, Instant};

// The check first: it must live long enough after its restart to see many frames.
const KILLED: [&str; 8] = [
    "check",
    "cam",
    "pattern",
    "relay",
    "projector",
    "heat",
    "attention",
    "log",
];

fn chaos_graph(dir: &TestDir, model: &std::path::Path, report: &std::path::Path) -> String {
    let restart = "restart: {policy: on-failure, max_restarts: 3, backoff_ms: 1100}";
    format!(
        "name: e2e_chaos
nodes:
  - id: cam
    path: camera-source
    params: {{backend: sim, width: 320, height: 180, scene_width: 320, scene_height: 180}}
    {restart}
  - id: pattern
    path: test-pattern
    params: {{fps: 30, width: 160, height: 120}}
    {restart}
  - id: relay
    path: frame-relay
    inputs: {{frame: pattern/frame}}
    {restart}
  - id: check
    path: frame-check
    inputs: {{frame: relay/frame}}
    params: {{pattern_sequence: source, width: 160, height: 120, report: \"{report}\"}}
    {restart}
  - id: projector
    path: gaze-projector
    inputs: {{frame: cam/frame, scene: cam/scene, gaze: cam/gaze}}
    {restart}
  - id: heat
    path: heatmap-aggregator
    inputs: {{gaze: projector/points}}
    params: {{width: 320, height: 180}}
    {restart}
  - id: attention
    path: attention-inference
    params: {{model: \"{model}\"}}
    inputs: {{frame: {{source: cam/frame, queue_size: 2}}}}
    {restart}
  - id: log
    path: logger
    params: {{path: \"{rec}/chaos-{{time}}.mcap\"}}
    inputs: {{frame: cam/frame, points: projector/points, attention: heat/attention, pattern: relay/frame}}
    {restart}
",
        report = report.display(),
        model = model.display(),
        rec = dir.path.display(),
    )
}

#[test]
fn kill_9_of_every_node_and_the_launcher_loses_nothing_that_matters() {
    let dir = TestDir::new("chaos");
    let cfg = ModelConfig::small();
    let model = dir.path.join("small.bpk");
    checkpoint::save(&AttentionModel::new(&cfg, &Device::flex()), &cfg, &model)
        .expect("checkpoint");
    let report = dir.path.join("check.json");
    let file = dir.write("g.yaml", &chaos_graph(&dir, &model, &report));
    let mut launcher = spawn_graph(&dir.path, &file, &[]);
    let mut view = wait_for_input(&dir.path, "e2e_chaos", "check", "frame", 30);
    let mut pids = Vec::new();
    for (i, id) in KILLED.iter().enumerate() {
        let pid = node_pid(&view, id).unwrap_or_else(|| panic!("no pid for {id}: {view:?}"));
        pids.push(pid);
        let before = port(&node(&view, "check").inputs, "frame").dropped;
        let t = Instant::now();
        // SAFETY: killing a child process of the launcher this test started.
        unsafe { libc::kill(pid as i32, libc::SIGKILL) };
        view = wait_for_view(&dir.path, "e2e_chaos", Duration::from_secs(60), |v| {
            let n = node(v, id);
            n.restarts == 1 && n.status == NodeStatus::Running && n.pid != Some(pid)
        });
        let after = port(&node(&view, "check").inputs, "frame").dropped;
        eprintln!(
            "chaos: kill {} of {} ({id}): back in {} ms, check's losses {} -> {}",
            i + 1,
            KILLED.len(),
            t.elapsed().as_millis(),
            before,
            after
        );
        pids.push(node_pid(&view, id).expect("restarted pid"));
        // The restarted node is at work again (its ports move) before the next kill.
        let at_restart = activity(node(&view, id));
        view = wait_for_view(&dir.path, "e2e_chaos", Duration::from_secs(60), |v| {
            activity(node(v, id)) >= at_restart + 10
        });
    }
    // Every node was restarted exactly once, by its policy.
    for id in KILLED {
        assert_eq!(node(&view, id).restarts, 1, "{id}: {view:?}");
    }
    launcher.kill().expect("kill -9 launcher");
    let _ = launcher.wait();
    let start = Instant::now();
    while pids.iter().any(|p| alive(*p)) && start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(100));
    }
    for pid in &pids {
        assert!(!alive(*pid), "process {pid} outlived the launcher");
    }
    assert!(
        shm_files("e2e_chaos").is_empty(),
        "{:?}",
        shm_files("e2e_chaos")
    );
    // The check (restarted once, stopped by the launcher's death) saw no corrupt frame.
    let r = read_report(&report);
    assert_eq!(r["corrupt"], 0, "{r}");
    assert!(r["frames"].as_u64() > Some(30), "{r}");
    // Every recording opens, directly or once recovered.
    let recordings: Vec<_> = std::fs::read_dir(&dir.path)
        .expect("dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    assert!(
        recordings.len() >= 2,
        "the logger's two lives: {recordings:?}"
    );
    for rec in &recordings {
        let fixed = rec.with_extension("recovered");
        let out = run_with_timeout(
            gazeflow(
                &dir.path,
                &[
                    "mcap",
                    "recover",
                    rec.to_str().expect("utf8"),
                    fixed.to_str().expect("utf8"),
                ],
            ),
            Duration::from_secs(60),
        );
        assert!(out.status.success(), "{}: {}", rec.display(), text(&out));
        let frames = gazeflow_record::Recording::open(&fixed)
            .expect("recovered recording opens")
            .samples(|t| t == "cam/frame")
            .expect("readable")
            .count();
        eprintln!("chaos: {} holds {frames} camera frames", rec.display());
    }
}
