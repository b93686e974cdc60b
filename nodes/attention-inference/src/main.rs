//! Attention inference: camera frames in, predicted attention maps out, newest frame first.

use anyhow::{Context, Result};
use gazeflow_attention::checkpoint;
use gazeflow_attention::predict::Predictor;
use gazeflow_attention::ModelConfig;
use gazeflow_node::msg::{FrameInfo, PixelEncoding};
use gazeflow_node::{Event, InputMessage, Node};
use serde::Deserialize;
use std::path::Path;
use std::time::{Duration, Instant};

#[derive(Deserialize)]
struct Params {
    model: String,
    preset: String,
    backend: String,
    report_secs: f64,
}

/// Rate and latency so far.
#[derive(Default)]
struct Stats {
    received: u64,
    processed: u64,
    skipped: u64,
    rejected: u64,
    infer: gazeflow_node::timing::Latencies,
}

impl Stats {
    fn line(&self, since: Instant) -> String {
        format!(
            "{} frames received, {} processed ({:.2} per s), {} skipped for newer ones, {} rejected; inference {}",
            self.received,
            self.processed,
            self.processed as f64 / since.elapsed().as_secs_f64().max(1e-9),
            self.skipped,
            self.rejected,
            self.infer.summary()
        )
    }
}

/// The newest frame: after one arrives, everything already waiting replaces it.
fn newest(node: &mut Node, first: InputMessage, stats: &mut Stats) -> Result<InputMessage> {
    let mut msg = first;
    while let Some(ev) = node.recv_timeout(Duration::ZERO)? {
        if let Event::Input(next) = ev {
            stats.received += 1;
            stats.skipped += 1;
            msg = next;
        }
    }
    Ok(msg)
}

fn main() -> Result<()> {
    gazeflow_nn::alloc::keep_freed_memory();
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    let dev = gazeflow_attention::backend::device(&p.backend).map_err(anyhow::Error::msg)?;
    let preset = if p.preset.is_empty() {
        None
    } else {
        Some(ModelConfig::preset(&p.preset).with_context(|| {
            format!("unknown preset `{}` (resnet34, resnet18, small)", p.preset)
        })?)
    };
    let (model, cfg) = checkpoint::load(Path::new(&p.model), preset.as_ref(), &dev)?;
    tracing::info!(
        "{} ({:?}, width {}, {} parameters) on {}",
        p.model,
        cfg.depth,
        cfg.width,
        model.trainable_params(),
        p.backend
    );
    let predictor = Predictor::new(model, cfg, dev);
    let mut out = node
        .take_output("attention")
        .context("attention-inference needs its `attention` output")?;
    let mut stats = Stats::default();
    let start = Instant::now();
    let mut last = Instant::now();
    let every = (p.report_secs > 0.0).then(|| Duration::from_secs_f64(p.report_secs));
    while let Some(event) = node.recv()? {
        let Event::Input(first) = event else { continue };
        stats.received += 1;
        let msg = newest(&mut node, first, &mut stats)?;
        let (info, px) = match msg.image() {
            Ok(v) => v,
            Err(e) => {
                stats.rejected += 1;
                tracing::warn!("frame {} rejected: {e}", msg.header.sequence);
                continue;
            }
        };
        if info.encoding != PixelEncoding::Rgb8 {
            stats.rejected += 1;
            tracing::warn!(
                "frame {} is {}, not rgb8",
                msg.header.sequence,
                info.encoding.name()
            );
            continue;
        }
        let (w, h) = (info.width as usize, info.height as usize);
        let map_info = FrameInfo::packed(info.width, info.height, PixelEncoding::Mono8);
        let t = Instant::now();
        let mut map = vec![0u8; w * h];
        if let Err(e) = predictor.predict(px, w, h, info.stride as usize, &mut map) {
            stats.rejected += 1;
            tracing::warn!("frame {} rejected: {e}", msg.header.sequence);
            continue;
        }
        out.send_image(map_info, msg.lineage(), |dst| dst.copy_from_slice(&map))?;
        stats.infer.since(t);
        stats.processed += 1;
        drop(msg);
        if every.is_some_and(|d| last.elapsed() >= d) {
            last = Instant::now();
            tracing::info!("{}", stats.line(start));
        }
    }
    tracing::info!("{}", stats.line(start));
    Ok(())
}
