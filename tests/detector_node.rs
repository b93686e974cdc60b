//! The detector node in a graph behind attention-inference: it loads a checkpoint written by
//! the detector's `checkpoint::save`, publishes one detection list per processed frame with
//! that frame's lineage, pairs each frame only with its own attention map, and counts what it
//! skipped.

mod common;

use common::*;
use gazeflow_attention::{AttentionModel, ModelConfig};
use gazeflow_detect::{Detector, DetectorConfig};
use gazeflow_msg::Detection;
use gazeflow_nn::Device;
use gazeflow_record::Recording;
use std::collections::BTreeMap;

#[test]
fn one_list_per_processed_frame_each_with_its_own_frames_map() {
    let dir = TestDir::new("detector-node");
    let d = Device::flex();
    let mut acfg = ModelConfig::small();
    acfg.input.scale = 0.125;
    let attention = dir.path.join("models/attention.bpk");
    gazeflow_attention::checkpoint::save(&AttentionModel::new(&acfg, &d), &acfg, &attention)
        .expect("attention checkpoint");
    let dcfg = DetectorConfig::small(4, 2);
    let detector = dir.path.join("models/detector.bpk");
    gazeflow_detect::checkpoint::save(&Detector::new(&dcfg, &d), &dcfg, &detector)
        .expect("detector checkpoint");
    let rec = dir.path.join("detections.mcap");
    let graph = format!(
        "name: e2e_detector
nodes:
  - id: camera
    path: camera-source
    params: {{backend: sim, seed: 3, frames: 40, fps: 15}}
  - id: attention
    path: attention-inference
    params: {{model: \"{}\"}}
    inputs:
      frame: {{source: camera/frame, queue_size: 2, policy: drop_oldest}}
  - id: detector
    path: detector
    params: {{model: \"{}\", score_threshold: 0.0}}
    inputs:
      frame: {{source: camera/frame, queue_size: 8}}
      attention: {{source: attention/attention, queue_size: 8}}
  - id: log
    path: logger
    params: {{path: \"{}\"}}
    inputs:
      frame: {{source: camera/frame, queue_size: 64}}
      attention: {{source: attention/attention, queue_size: 64}}
      detections: {{source: detector/detections, queue_size: 64}}
",
        attention.display(),
        detector.display(),
        rec.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let r = Recording::open(&rec).expect("open");
    let frames: BTreeMap<u64, u64> = samples(&r, "camera/frame")
        .into_iter()
        .map(|(s, c, _)| (s, c))
        .collect();
    let maps: BTreeMap<u64, u64> = samples(&r, "attention/attention")
        .into_iter()
        .map(|(s, c, _)| (s, c))
        .collect();
    let lists = samples(&r, "detector/detections");
    assert_eq!(frames.len(), 40, "the logger recorded every frame");
    assert!(!lists.is_empty(), "no detections published");
    let mut last = None;
    for (seq, capture, payload) in &lists {
        // Its own frame's lineage, and only frames that had a map.
        assert_eq!(frames.get(seq), Some(capture), "frame {seq}");
        assert_eq!(
            maps.get(seq),
            Some(capture),
            "detections for frame {seq} without its map"
        );
        assert!(
            last.is_none_or(|l| *seq > l),
            "lineage {seq} after {last:?}"
        );
        last = Some(*seq);
        let dets = Detection::decode_list(payload).expect("detections");
        for det in dets {
            assert!(
                det.class_id < 2 && (0.0..=1.0).contains(&det.score),
                "{det:?}"
            );
            assert!(
                det.x_px >= 0.0 && det.x_px + det.width_px <= 848.5,
                "{det:?}"
            );
            assert!(
                det.y_px >= 0.0 && det.y_px + det.height_px <= 480.5,
                "{det:?}"
            );
        }
    }
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_detector/detector.log"))
        .unwrap_or_default();
    assert!(log.contains("Att-YOLOv7"), "{log}");
    assert!(
        log.contains(&format!("{} processed", lists.len())),
        "lists {} vs log: {log}",
        lists.len()
    );
}

#[test]
fn a_four_channel_model_without_its_attention_input_is_refused() {
    let dir = TestDir::new("detector-node-unwired");
    let d = Device::flex();
    let dcfg = DetectorConfig::small(4, 2);
    let detector = dir.path.join("models/detector.bpk");
    gazeflow_detect::checkpoint::save(&Detector::new(&dcfg, &d), &dcfg, &detector)
        .expect("detector checkpoint");
    let graph = format!(
        "name: e2e_detector_unwired
nodes:
  - id: camera
    path: camera-source
    params: {{backend: sim, seed: 3, frames: 5, pace: fast}}
  - id: detector
    path: detector
    params: {{model: \"{}\"}}
    inputs:
      frame: camera/frame
",
        detector.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(!out.status.success(), "{}", text(&out));
    let log = std::fs::read_to_string(
        dir.path
            .join(".gazeflow/logs/e2e_detector_unwired/detector.log"),
    )
    .unwrap_or_default();
    assert!(
        log.contains("wire the `attention` input"),
        "{log}\n{}",
        text(&out)
    );
}
