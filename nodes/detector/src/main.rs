//! Detector: camera frames (and, for Att-YOLOv7, their attention maps) in, obstacle boxes out,
//! newest frame first.

use anyhow::{bail, Context, Result};
use gazeflow_detect::decode::{DecodeOptions, Detection as Found};
use gazeflow_detect::infer::{frame_sample, FrameDetector};
use gazeflow_node::msg::{Detection, PixelEncoding};
use gazeflow_node::pairing::{self, Pairing};
use gazeflow_node::{Event, InputMessage, Lineage, Node, Output};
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

/// A frame copied out of shared memory while it waits for its map.
struct Frame {
    rgb: Vec<u8>,
    width: usize,
    height: usize,
    lineage: Lineage,
}

/// Rate, latency and what was dropped.
#[derive(Default)]
struct Stats {
    received: u64,
    processed: u64,
    skipped: u64,
    rejected: u64,
    boxes: u64,
    infer: gazeflow_node::timing::Latencies,
}

impl Stats {
    fn line(&self, since: Instant, dropped: pairing::Dropped) -> String {
        format!(
            "{} frames received, {} processed ({:.2} per s), {} skipped for newer ones, {} without their map in time, {} stray maps, {} rejected; {:.2} boxes per frame; inference {}",
            self.received,
            self.processed,
            self.processed as f64 / since.elapsed().as_secs_f64().max(1e-9),
            self.skipped + dropped.for_newer,
            dropped.unpaired,
            dropped.stray,
            self.rejected,
            self.boxes as f64 / self.processed.max(1) as f64,
            self.infer.summary()
        )
    }
}

/// The image's pixels without row padding, if it is `encoding`; `(width, height, pixels)`.
fn packed(msg: &InputMessage, encoding: PixelEncoding) -> Result<(usize, usize, Vec<u8>), String> {
    let (info, px) = msg.image().map_err(|e| e.to_string())?;
    if info.encoding != encoding {
        return Err(format!("{}, not {}", info.encoding.name(), encoding.name()));
    }
    let (w, h, stride) = (
        info.width as usize,
        info.height as usize,
        info.stride as usize,
    );
    let row = w * encoding.bytes_per_pixel();
    let mut out = Vec::with_capacity(row * h);
    for y in 0..h {
        out.extend_from_slice(&px[y * stride..y * stride + row]);
    }
    Ok((w, h, out))
}

/// The frame's pixels, packed, if it is an rgb8 frame.
fn frame_of(msg: &InputMessage) -> Result<Frame, String> {
    let (width, height, rgb) = packed(msg, PixelEncoding::Rgb8)?;
    Ok(Frame {
        rgb,
        width,
        height,
        lineage: msg.lineage(),
    })
}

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

struct Runner {
    detector: FrameDetector,
    out: Output,
    stats: Stats,
}

impl Runner {
    /// Detects in `frame` (with `map` for a 4-channel model) and publishes the list.
    fn process(&mut self, frame: &Frame, map: Option<&[u8]>) -> Result<()> {
        let t = Instant::now();
        let found = frame_sample(&frame.rgb, frame.width, frame.height, frame.width * 3, map)
            .and_then(|sample| self.detector.detect(&[&sample]));
        let found = match found {
            Ok(mut f) => f.pop().unwrap_or_default(),
            Err(e) => {
                self.stats.rejected += 1;
                let seq = frame.lineage.source_sequence;
                tracing::warn!("frame {seq} rejected: {e}");
                return Ok(());
            }
        };
        let list: Vec<Detection> = found.iter().map(to_message).collect();
        self.out
            .send(&Detection::encode_list(&list), frame.lineage)?;
        self.stats.infer.since(t);
        self.stats.processed += 1;
        self.stats.boxes += list.len() as u64;
        Ok(())
    }
}

/// Files an arriving frame or map: a 4-channel model's frames wait for their map; otherwise
/// the newest frame replaces any unprocessed one.
fn take(
    msg: &InputMessage,
    four: bool,
    stats: &mut Stats,
    pairing: &mut Pairing<Frame, Vec<u8>>,
    newest: &mut Option<Frame>,
) {
    let seq = msg.header.source_sequence;
    if &*msg.input == "frame" {
        stats.received += 1;
        match frame_of(msg) {
            Ok(f) if four => pairing.frame(seq, f, Instant::now()),
            Ok(f) => stats.skipped += u64::from(newest.replace(f).is_some()),
            Err(e) => {
                stats.rejected += 1;
                tracing::warn!("frame {} rejected: {e}", msg.header.sequence);
            }
        }
    } else if four {
        match packed(msg, PixelEncoding::Mono8) {
            Ok((_, _, map)) => pairing.companion(seq, map),
            Err(e) => {
                stats.rejected += 1;
                tracing::warn!("map {} rejected: {e}", msg.header.sequence);
            }
        }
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
        stats: Stats::default(),
    };
    let mut pairing: Pairing<Frame, Vec<u8>> =
        Pairing::new(Duration::from_secs_f64(p.attention_wait_ms / 1e3));
    let start = Instant::now();
    let mut last = Instant::now();
    let every = (p.report_secs > 0.0).then(|| Duration::from_secs_f64(p.report_secs));
    let mut newest: Option<Frame> = None;
    // Everything already queued is read before anything runs, so the newest frame (or the
    // newest frame with its map) is the one processed.
    let mut drained = false;
    loop {
        let timeout = if drained {
            pairing
                .next_deadline()
                .map_or(Duration::from_millis(100), |d| {
                    d.saturating_duration_since(Instant::now())
                })
        } else {
            Duration::ZERO
        };
        match node.recv_timeout(timeout)? {
            Some(Event::Input(msg)) => {
                drained = false;
                take(&msg, four, &mut runner.stats, &mut pairing, &mut newest);
            }
            Some(_) => drained = false,
            None if node.is_finished() && newest.is_none() => break,
            None => {
                drained = true;
                if let Some(f) = newest.take() {
                    runner.process(&f, None)?;
                    drained = false;
                }
                pairing.expire(Instant::now());
                if let Some((_, f, map)) = pairing.take_ready() {
                    runner.process(&f, Some(&map))?;
                    drained = false;
                }
            }
        }
        if every.is_some_and(|d| last.elapsed() >= d) {
            last = Instant::now();
            tracing::info!("{}", runner.stats.line(start, pairing.dropped));
        }
    }
    tracing::info!("{}", runner.stats.line(start, pairing.dropped));
    Ok(())
}
