//! Detector: camera frames (and, for Att-YOLOv7, their attention maps) in, obstacle boxes out,
//! newest frame first.

use anyhow::{bail, Context, Result};
use gazeflow_detect::decode::{DecodeOptions, Detection as Found};
use gazeflow_detect::infer::{frame_sample, FrameDetector};
use gazeflow_node::frame_loop::{self, FrameCounts, FrameModel, FrameQueue, OwnedFrame};
use gazeflow_node::msg::{Detection, PixelEncoding};
use gazeflow_node::pairing::Dropped;
use gazeflow_node::{InputMessage, Node, NodeError, Output};
use serde::Deserialize;
use std::path::Path;
use std::time::{Duration, Instant};

#[derive(Deserialize)]
struct Params {
    model: String,
    backend: String,
    score_threshold: f32,
    iou_threshold: f32,
    attention_wait_ms: f64,
    report_secs: f64,
}

/// The model and its output.
struct Runner {
    detector: FrameDetector,
    out: Output,
    boxes: u64,
}

impl FrameModel for Runner {
    type Frame = OwnedFrame;
    type Companion = Vec<u8>;

    /// A 4-channel model's frames wait for their map; otherwise the newest frame replaces any
    /// unprocessed one.
    fn file(&mut self, msg: InputMessage, queue: &mut Queue, counts: &mut FrameCounts) {
        frame_loop::file_frame_or(msg, queue, counts, "map", |m| {
            OwnedFrame::copy_of(m, PixelEncoding::Mono8).map(OwnedFrame::into_pixels)
        });
    }

    /// Detects in `frame` (with `map` for a 4-channel model) and publishes the list.
    fn process(
        &mut self,
        frame: OwnedFrame,
        map: Option<Vec<u8>>,
        counts: &mut FrameCounts,
    ) -> Result<(), NodeError> {
        let t = Instant::now();
        let found = frame_sample(frame.view(), map.as_deref())
            .and_then(|sample| self.detector.detect(&[&sample]));
        let found = match found {
            Ok(mut f) => f.pop().unwrap_or_default(),
            Err(e) => {
                counts.reject("frame", frame.lineage.source_sequence, &e);
                return Ok(());
            }
        };
        let list: Vec<Detection> = found.iter().map(to_message).collect();
        self.out
            .send(&Detection::encode_list(&list), frame.lineage)?;
        counts.infer.since(t);
        counts.processed += 1;
        self.boxes += list.len() as u64;
        Ok(())
    }

    fn line(&self, counts: &FrameCounts, since: Instant, dropped: Dropped) -> String {
        format!(
            "{}, {}; {:.2} boxes per frame; inference {}",
            counts.head(since, "processed", dropped),
            counts.paired(dropped, "map", "maps"),
            self.boxes as f64 / counts.processed.max(1) as f64,
            counts.infer.summary()
        )
    }
}

type Queue = FrameQueue<OwnedFrame, Vec<u8>>;

fn to_message(d: &Found) -> Detection {
    Detection {
        class_id: d.class as u32,
        score: d.score,
        x_px: d.bbox.x0,
        y_px: d.bbox.y0,
        width_px: d.bbox.width(),
        height_px: d.bbox.height(),
    }
}

/// Loads the model named by the params; whether it takes the map as a 4th channel.
fn load(node: &Node, p: &Params) -> Result<(FrameDetector, bool)> {
    let dev = gazeflow_nn::backend::device(&p.backend)?;
    let (model, cfg) = gazeflow_detect::checkpoint::load(Path::new(&p.model), &dev)
        .with_context(|| format!("detector model {}", p.model))?;
    let four = cfg.in_channels == 4;
    if four && !node.has_input("attention") {
        bail!(
            "{} takes the attention map as a 4th channel: wire the `attention` input",
            p.model
        );
    }
    tracing::info!(
        "{} ({}, {} channels, {}x{} input, {} parameters) on {}",
        p.model,
        if four { "Att-YOLOv7" } else { "YOLOv7" },
        cfg.in_channels,
        cfg.input[0],
        cfg.input[1],
        model.trainable_params(),
        p.backend
    );
    let opts = DecodeOptions {
        score_threshold: p.score_threshold,
        iou_threshold: p.iou_threshold,
        ..DecodeOptions::INFERENCE
    };
    Ok((FrameDetector::new(model, cfg, dev, opts), four))
}

fn main() -> Result<()> {
    gazeflow_nn::alloc::keep_freed_memory();
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    if !(p.attention_wait_ms.is_finite() && p.attention_wait_ms >= 0.0) {
        bail!("attention_wait_ms must be 0 or more");
    }
    let (detector, four) = load(&node, &p)?;
    let out = node
        .take_output("detections")
        .context("detector needs its `detections` output")?;
    let mut runner = Runner {
        detector,
        out,
        boxes: 0,
    };
    let queue = if four {
        FrameQueue::paired(Duration::from_secs_f64(p.attention_wait_ms / 1e3), false)
    } else {
        FrameQueue::alone(false)
    };
    let every = frame_loop::report_period(p.report_secs);
    frame_loop::run(&mut node, &mut runner, queue, every)?;
    Ok(())
}
