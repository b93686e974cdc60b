//! Attention inference: camera frames in, predicted attention maps out, newest frame first.

use anyhow::{Context, Result};
use gazeflow_attention::checkpoint;
use gazeflow_attention::predict::Predictor;
use gazeflow_attention::ModelConfig;
use gazeflow_node::frame_loop::{self, FrameCounts, FrameModel, FrameQueue};
use gazeflow_node::msg::{FrameInfo, PixelEncoding};
use gazeflow_node::pairing::Dropped;
use gazeflow_node::{InputMessage, Node, NodeError, Output};
use serde::Deserialize;
use std::path::Path;
use std::time::Instant;

#[derive(Deserialize)]
struct Params {
    model: String,
    preset: String,
    backend: String,
    report_secs: f64,
}

/// The model and its output; frames wait as the messages themselves (read in place from
/// shared memory, only the newest is kept).
struct Runner {
    predictor: Predictor,
    out: Output,
}

impl FrameModel for Runner {
    type Frame = InputMessage;
    type Companion = ();

    fn file(
        &mut self,
        msg: InputMessage,
        queue: &mut FrameQueue<InputMessage, ()>,
        counts: &mut FrameCounts,
    ) {
        counts.received += 1;
        queue.frame(msg.header.source_sequence, msg, counts);
    }

    fn process(
        &mut self,
        msg: InputMessage,
        _: Option<()>,
        counts: &mut FrameCounts,
    ) -> Result<(), NodeError> {
        let seq = msg.header.sequence;
        let frame = match msg.image_view(PixelEncoding::Rgb8) {
            Ok(v) => v,
            Err(e) => {
                counts.reject("frame", seq, &e);
                return Ok(());
            }
        };
        let (w, h) = frame.size();
        let map_info = FrameInfo::packed(w as u32, h as u32, PixelEncoding::Mono8);
        let t = Instant::now();
        let mut map = vec![0u8; w * h];
        if let Err(e) = self.predictor.predict(frame, &mut map) {
            counts.reject("frame", seq, &e);
            return Ok(());
        }
        self.out
            .send_image(map_info, msg.lineage(), |dst| dst.copy_from_slice(&map))?;
        counts.infer.since(t);
        counts.processed += 1;
        Ok(())
    }

    fn line(&self, counts: &FrameCounts, since: Instant, dropped: Dropped) -> String {
        format!(
            "{}, {} rejected; inference {}",
            counts.head(since, "processed", dropped),
            counts.rejected,
            counts.infer.summary()
        )
    }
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
    let out = node
        .take_output("attention")
        .context("attention-inference needs its `attention` output")?;
    let mut runner = Runner {
        predictor: Predictor::new(model, cfg, dev),
        out,
    };
    let every = frame_loop::report_period(p.report_secs);
    frame_loop::run(&mut node, &mut runner, FrameQueue::alone(false), every)?;
    Ok(())
}
