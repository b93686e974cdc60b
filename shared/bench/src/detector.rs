//! Detector speed: inference per 848x480 frame (pack, letterbox, forward, decode, NMS, back to
//! frame pixels: the node's path) for `tiny` and `small` with 3 and 4 channels, one training
//! sample's augmentation (Mosaic, affine, flip, HSV; on the CPU, beside the step) and one
//! training step (augmentation included) at batch 16.

use super::{forward_ms, print_model_cases, time_runs, ModelBench, ModelCase};
use anyhow::{Context, Result};
use gazeflow_detect::augment::{augment, AugmentParams, Sample};
use gazeflow_detect::boxes::BBox;
use gazeflow_detect::decode::DecodeOptions;
use gazeflow_detect::infer::{fit, frame_sample, FrameDetector};
use gazeflow_detect::train::Trainer;
use gazeflow_detect::{Detector, DetectorConfig};
use gazeflow_learn::detector_run::{train_epoch, RunParams};
use gazeflow_msg::ImageView;
use gazeflow_nn::augment::seeded;
use gazeflow_nn::burn::module::Module;
use gazeflow_nn::burn::tensor::{Distribution, Tensor};
use std::time::Instant;

use crate::model_case::{camera_frame, HEIGHT, WIDTH};

fn case(
    case: &'static str,
    preset: &str,
    cfg: &DetectorConfig,
    backend: &str,
    batch: usize,
    ms: Vec<f64>,
) -> ModelCase {
    let params = Detector::new(cfg, &gazeflow_nn::Device::flex()).trainable_params();
    let input = format!("{}x{}", cfg.input[0], cfg.input[1]);
    ModelCase::timed(
        (case, preset, Some(cfg.in_channels)),
        (backend, params, input),
        batch,
        ms,
    )
}

/// A frame and map with structure in them, and two objects (content does not change the cost).
fn frame(channels: usize) -> Sample {
    let rgb = camera_frame();
    let map: Vec<u8> = (0..WIDTH * HEIGHT).map(|i| (i % 253) as u8).collect();
    let view = ImageView::packed(&rgb, (WIDTH, HEIGHT), 3).expect("the bench's own frame fits");
    let mut s = frame_sample(view, (channels == 4).then_some(&map[..]))
        .expect("the bench's own frame fits");
    s.objects = vec![
        (0, BBox::from_centre(300.0, 300.0, 60.0, 50.0)),
        (1, BBox::from_centre(600.0, 280.0, 120.0, 80.0)),
    ];
    s
}

/// Options of `gazeflow bench detector`.
#[derive(Debug, Clone)]
pub struct DetectorBench {
    /// What every model benchmark is told.
    pub model: ModelBench,
    /// The presets timed for inference (`small`, `tiny`).
    pub presets: Vec<String>,
}

/// Entry point of `gazeflow bench detector`.
pub fn main(args: &DetectorBench) -> Result<i32> {
    let (json, backend, frames, steps, batch) = args.model.parts()?;
    let device = gazeflow_nn::backend::device(backend)?;
    let mut cases = Vec::new();
    for preset in &args.presets {
        for channels in [3, 4] {
            let cfg = DetectorConfig::preset(preset, channels, 2).context("preset")?;
            let det = FrameDetector::new(
                Detector::new(&cfg, &device),
                cfg.clone(),
                device.clone(),
                DecodeOptions::INFERENCE,
            );
            let f = frame(channels);
            let ms = time_runs(frames, || {
                det.detect(&[&f])?;
                Ok(())
            })?;
            cases.push(case("inference", preset, &cfg, backend, 1, ms));
            let [w, h] = cfg.input;
            let x = Tensor::<4>::random(
                [1, channels, h, w],
                Distribution::Uniform(0.0, 1.0),
                &device,
            );
            let model = Detector::new(&cfg, &device).valid();
            let ms = forward_ms(frames, |x| model.forward(x), &x)?;
            cases.push(case("forward_unfolded", preset, &cfg, backend, 1, ms));
            let model = model.fold();
            let ms = forward_ms(frames, |x| model.forward(x), &x)?;
            cases.push(case("forward_folded", preset, &cfg, backend, 1, ms));
        }
    }
    for channels in [3, 4] {
        let cfg = DetectorConfig::small(channels, 2);
        let pool = vec![fit(&frame(channels), cfg.input); batch * (steps + 1)];
        let mut rng = seeded(0);
        let ms = time_runs(frames, || {
            augment(&pool, 0, cfg.input, &AugmentParams::default(), &mut rng);
            Ok(())
        })?;
        cases.push(case("augment", "small", &cfg, "cpu", 1, ms));
        let run = RunParams {
            epochs: 1,
            batch,
            seed: 0,
            augment: Default::default(),
            recipe: Default::default(),
        };
        let mut trainer = Trainer::new(Detector::new(&cfg, &device), &cfg, &run.recipe, &device);
        let mut ms = Vec::with_capacity(steps);
        let mut last = Instant::now();
        train_epoch(&mut trainer, &pool, &cfg, &run, &device, |step, _, _| {
            if step > 1 {
                ms.push(last.elapsed().as_secs_f64() * 1e3);
            }
            last = Instant::now();
        });
        cases.push(case("train_step", "small", &cfg, backend, batch, ms));
    }
    let title = format!("detector on {backend}: inference per {WIDTH}x{HEIGHT} frame (pack, letterbox, forward, decode, NMS), training step = Mosaic + forward + backward + SGD + EMA");
    print_model_cases(json, &title, &cases)?;
    Ok(0)
}
