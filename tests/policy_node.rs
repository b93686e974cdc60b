//! The policy node in a graph behind the gaze projector: it loads a checkpoint written by the
//! policy's `checkpoint::save`, publishes one command per processed frame with that frame's
//! lineage, only for frames whose own points came, within the car's limits; a model with marks
//! and no `points` input is refused.

mod common;

use common::*;
use gazeflow_msg::DriveCommand;
use gazeflow_nn::Device;
use gazeflow_policy::{MarkSource, PolicyConfig, PolicyModel};
use gazeflow_record::Recording;
use std::collections::BTreeMap;
use std::path::Path;

/// A fresh policy whose outputs are scaled far beyond the car's limits.
fn wild_policy(path: &Path, marks: MarkSource) {
    let d = Device::flex();
    d.seed(5);
    let mut cfg = PolicyConfig::small(marks);
    cfg.output.steering_scale = 500.0;
    cfg.output.speed_offset = 0.0;
    cfg.output.speed_scale = 500.0;
    gazeflow_policy::checkpoint::save(&PolicyModel::new(&cfg, &d), &cfg, path)
        .expect("policy checkpoint");
}

#[test]
fn one_command_per_processed_frame_with_its_own_points_within_the_limits() {
    let dir = TestDir::new("policy-node");
    let model = dir.path.join("models/policy.bpk");
    wild_policy(&model, MarkSource::Recorded);
    let rec = dir.path.join("commands.mcap");
    let graph = format!(
        "name: e2e_policy
nodes:
  - id: camera
    path: camera-source
    params: {{backend: sim, seed: 4, frames: 45, fps: 10}}
  - id: projector
    path: gaze-projector
    inputs:
      frame: {{source: camera/frame, queue_size: 8}}
      scene: {{source: camera/scene, queue_size: 8}}
      gaze: camera/gaze
  - id: policy
    path: policy
    params: {{model: \"{}\", max_speed_mps: 2.5, points_wait_ms: 2000.0}}
    inputs:
      frame: {{source: camera/frame, queue_size: 8}}
      points: {{source: projector/points, queue_size: 64}}
  - id: log
    path: logger
    params: {{path: \"{}\"}}
    inputs:
      frame: {{source: camera/frame, queue_size: 64}}
      points: {{source: projector/points, queue_size: 64}}
      command: {{source: policy/command, queue_size: 64}}
",
        model.display(),
        rec.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let r = Recording::open(&rec).expect("open");
    let frames: BTreeMap<u64, u64> = samples(&r, "camera/frame")
        .into_iter()
        .map(|(s, c, _)| (s, c))
        .collect();
    let points: BTreeMap<u64, u64> = samples(&r, "projector/points")
        .into_iter()
        .map(|(s, c, _)| (s, c))
        .collect();
    let commands = samples(&r, "policy/command");
    assert_eq!(frames.len(), 45, "the logger recorded every frame");
    assert!(commands.len() >= 10, "{} commands", commands.len());
    let mut last = None;
    let mut at_limit = 0;
    for (seq, capture, payload) in &commands {
        assert_eq!(frames.get(seq), Some(capture), "frame {seq}");
        assert_eq!(
            points.get(seq),
            Some(capture),
            "command for frame {seq} without its points"
        );
        assert!(
            last.is_none_or(|l| *seq > l),
            "lineage {seq} after {last:?}"
        );
        last = Some(*seq);
        let c = DriveCommand::decode(payload).expect("command");
        assert!(
            c.steering_rad.abs() <= 0.46 && (0.0..=2.5).contains(&c.speed_mps),
            "{c:?}"
        );
        at_limit +=
            usize::from(c.steering_rad.abs() == 0.46 || c.speed_mps == 2.5 || c.speed_mps == 0.0);
    }
    assert_eq!(
        at_limit,
        commands.len(),
        "outputs 500 times too large are all clamped"
    );
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_policy/policy.log"))
        .unwrap_or_default();
    assert!(log.contains("marks recorded"), "{log}");
    assert!(
        log.contains(&format!("{} commands", commands.len())),
        "{log}"
    );
    assert!(
        log.contains(&format!("{} clamped", commands.len())),
        "{log}"
    );
}

#[test]
fn a_model_with_marks_without_its_points_input_is_refused() {
    let dir = TestDir::new("policy-node-unwired");
    let model = dir.path.join("models/policy.bpk");
    wild_policy(&model, MarkSource::Recorded);
    let graph = format!(
        "name: e2e_policy_unwired
nodes:
  - id: camera
    path: camera-source
    params: {{backend: sim, seed: 3, frames: 5, pace: fast}}
  - id: policy
    path: policy
    params: {{model: \"{}\"}}
    restart: never
    inputs:
      frame: camera/frame
",
        model.display()
    );
    let out = run_graph(&dir, &graph);
    let t = text(&out);
    let log = std::fs::read_to_string(
        dir.path
            .join(".gazeflow/logs/e2e_policy_unwired/policy.log"),
    )
    .unwrap_or_default();
    assert!(
        format!("{t}{log}").contains("wire the `points` input"),
        "{t}\n{log}"
    );
}
