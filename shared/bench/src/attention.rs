//! Attention model speed: inference per 848x480 frame (preprocess, forward, map back to the
//! frame) for each configuration, and one training step at batch 16, on the chosen backend.

use super::{forward_ms, print_model_cases, time_runs, ModelBench, ModelCase};
use anyhow::{Context, Result};
use gazeflow_attention::predict::Predictor;
use gazeflow_attention::train::{Example, TrainParams, Trainer};
use gazeflow_attention::{backend, AttentionModel, ModelConfig};
use gazeflow_msg::ImageView;
use gazeflow_nn::burn::module::Module;
use gazeflow_nn::burn::tensor::{Distribution, Tensor};
use std::time::Instant;

use crate::model_case::{camera_frame as frame, HEIGHT, WIDTH};

fn case(
    case: &'static str,
    preset: &str,
    backend: &str,
    cfg: &ModelConfig,
    batch: usize,
    ms: Vec<f64>,
) -> ModelCase {
    let plan = cfg.input.plan(WIDTH, HEIGHT);
    let params = AttentionModel::new(cfg, &gazeflow_attention::Device::flex()).trainable_params();
    let input = format!("{}x{}", plan.padded.0, plan.padded.1);
    ModelCase::timed((case, preset, None), (backend, params, input), batch, ms)
}

/// Options of `gazeflow bench attention`.
#[derive(Debug, Clone)]
pub struct AttentionBench {
    /// What every model benchmark is told.
    pub model: ModelBench,
    /// Configurations to time for inference.
    pub presets: Vec<String>,
    /// Configurations to time one training step of.
    pub train: Vec<String>,
}

/// Entry point of `gazeflow bench attention`.
pub fn main(args: &AttentionBench) -> Result<i32> {
    let (json, backend_name, frames, steps, batch) = args.model.parts()?;
    let (presets, train_presets) = (&args.presets, &args.train);
    let device = backend::device(backend_name).map_err(anyhow::Error::msg)?;
    let rgb = frame();
    let mut cases = Vec::new();
    for preset in presets {
        let cfg =
            ModelConfig::preset(preset).with_context(|| format!("unknown preset `{preset}`"))?;
        let predictor = Predictor::new(
            AttentionModel::new(&cfg, &device),
            cfg.clone(),
            device.clone(),
        );
        let mut map = vec![0u8; WIDTH * HEIGHT];
        let ms = time_runs(frames, || {
            predictor.predict(ImageView::packed(&rgb, (WIDTH, HEIGHT), 3)?, &mut map)?;
            Ok(())
        })?;
        cases.push(case("inference", preset, backend_name, &cfg, 1, ms));
        let (w, h) = cfg.input.plan(WIDTH, HEIGHT).padded;
        let x = Tensor::<4>::random([1, 3, h, w], Distribution::Normal(0.0, 1.0), &device);
        let model = AttentionModel::new(&cfg, &device).valid();
        let ms = forward_ms(frames, |x| vec![model.forward(x)], &x)?;
        cases.push(case("forward_unfolded", preset, backend_name, &cfg, 1, ms));
        let model = model.fold();
        let ms = forward_ms(frames, |x| vec![model.forward(x)], &x)?;
        cases.push(case("forward_folded", preset, backend_name, &cfg, 1, ms));
    }
    for preset in train_presets {
        let cfg =
            ModelConfig::preset(preset).with_context(|| format!("unknown preset `{preset}`"))?;
        let plan = cfg.input.plan(WIDTH, HEIGHT);
        let (sw, sh) = plan.scaled;
        let params = TrainParams {
            batch,
            ..TrainParams::default()
        };
        let example = Example {
            rgb: (0..sw * sh * 3).map(|i| (i % 251) as u8).collect(),
            target: (0..sw * sh).map(|i| (i % 97) as u8).collect(),
            fixations: vec![(sw / 2, sh / 2)],
        };
        // Warm-up step plus the measured ones, in one epoch.
        let examples = vec![example; params.batch * (steps + 1)];
        let mut trainer = Trainer::new(
            AttentionModel::new(&cfg, &device),
            plan,
            params.clone(),
            &device,
        );
        let mut ms = Vec::with_capacity(steps);
        let mut last = Instant::now();
        trainer.epoch(&examples, &[], |step, _, _| {
            if step > 1 {
                ms.push(last.elapsed().as_secs_f64() * 1e3);
            }
            last = Instant::now();
        });
        cases.push(case(
            "train_step",
            preset,
            backend_name,
            &cfg,
            params.batch,
            ms,
        ));
    }
    let title = format!("attention model on {backend_name}: inference per {WIDTH}x{HEIGHT} frame (crop, scale, forward, map back), training step = forward + backward + AdamW");
    print_model_cases(json, &title, &cases)?;
    Ok(0)
}
