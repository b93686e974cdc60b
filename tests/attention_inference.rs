//! The attention-inference node in a graph: it loads a checkpoint written by the training
//! code's `checkpoint::save`, publishes one map per processed frame with that frame's lineage,
//! skips to the newest frame when behind, and says so in its log.

mod common;

use common::*;
use gazeflow_attention::{checkpoint, AttentionModel, Device, ModelConfig};
use gazeflow_msg::{FrameInfo, FRAME_INFO_LEN};
use gazeflow_record::Recording;

#[test]
fn one_map_per_processed_frame_with_its_lineage() {
    let dir = TestDir::new("attention-node");
    let cfg = ModelConfig::small();
    let model_path = dir.path.join("models/small.bpk");
    checkpoint::save(
        &AttentionModel::new(&cfg, &Device::flex()),
        &cfg,
        &model_path,
    )
    .expect("checkpoint");
    let rec = dir.path.join("maps.mcap");
    let graph = format!(
        "name: e2e_attention
nodes:
  - id: camera
    path: camera-source
    params: {{backend: sim, seed: 2, frames: 30, pace: fast}}
  - id: attention
    path: attention-inference
    params: {{model: \"{}\"}}
    inputs:
      frame: {{source: camera/frame, queue_size: 2, policy: drop_oldest}}
  - id: log
    path: logger
    params: {{path: \"{}\"}}
    inputs:
      frame: {{source: camera/frame, queue_size: 64}}
      attention: {{source: attention/attention, queue_size: 64}}
",
        model_path.display(),
        rec.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let r = Recording::open(&rec).expect("open");
    let maps: Vec<_> = r
        .samples(|t| t == "attention/attention")
        .expect("read")
        .collect::<Result<Vec<_>, _>>()
        .expect("decode");
    assert!(!maps.is_empty(), "no maps");
    let mut last = None;
    for m in &maps {
        let info = FrameInfo::parse(&m.sample.payload).expect("map");
        assert_eq!((info.width, info.height), (848, 480));
        let px = &m.sample.payload[FRAME_INFO_LEN..];
        // The upper third is cropped away: no attention predicted there.
        assert!(px[..160 * 848].iter().all(|&v| v == 0));
        let seq = m.sample.header.source_sequence;
        assert!(
            seq < 30 && last.is_none_or(|l| seq > l),
            "lineage {seq} after {last:?}"
        );
        last = Some(seq);
    }
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_attention/attention.log"))
        .unwrap_or_default();
    assert!(
        log.contains(&format!("{} processed", maps.len())),
        "maps {} vs log: {log}",
        maps.len()
    );
    // The camera was not held back by the slow model: the logger has every frame, and the
    // model skipped to newer frames (in its own queue, or dropped by the drop-oldest one).
    let frames = r.samples(|t| t == "camera/frame").expect("read").count();
    assert_eq!(frames, 30, "the logger recorded every frame");
    assert!(
        maps.len() < 30,
        "the model kept up with a full-speed camera? {log}"
    );
    let skipped = number_before(&log, " skipped for newer ones");
    let received = number_before(&log, " frames received");
    assert_eq!(received, maps.len() as u64 + skipped, "{log}");
    assert!(
        skipped > 0 || received < 30,
        "neither skipped nor dropped a frame: {log}"
    );
}

/// The number just before `text` in the node's summary line.
fn number_before(log: &str, text: &str) -> u64 {
    log.split(text)
        .next()
        .and_then(|head| head.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no number before {text:?} in the log: {log}"))
}
