//! Policy speed: inference per 848x480 frame (scale, marks, normalise, forward: the node's
//! path) for `small` and `paper`, one training step at batch 32, and the closed loop in
//! lockstep (simulator, policy and actuation delay in one process) in frames per second.

use super::{forward_ms, print_model_cases, time_runs, ModelBench, ModelCase};
use anyhow::{Context, Result};
use gazeflow_learn::policy_drive::drive_closed_loop;
use gazeflow_msg::ImageView;
use gazeflow_nn::burn::module::Module;
use gazeflow_nn::burn::tensor::{Distribution, Tensor};
use gazeflow_policy::examples::Example;
use gazeflow_policy::train::{TrainParams, Trainer};
use gazeflow_policy::{MarkSource, Policy, PolicyConfig, PolicyModel};
use std::time::Instant;

use crate::model_case::{camera_frame as frame, HEIGHT, WIDTH};

fn case(
    case: &'static str,
    preset: &str,
    cfg: &PolicyConfig,
    backend: &str,
    batch: usize,
    ms: Vec<f64>,
) -> ModelCase {
    let params = PolicyModel::new(cfg, &gazeflow_nn::Device::flex()).trainable_params();
    let input = format!("{}x{}", cfg.input[0], cfg.input[1]);
    ModelCase::timed((case, preset, None), (backend, params, input), batch, ms)
}

/// Options of `gazeflow bench policy`.
#[derive(Debug, Clone)]
pub struct PolicyBench {
    /// What every model benchmark is told.
    pub model: ModelBench,
    /// Configurations to time for inference.
    pub presets: Vec<String>,
    /// Frames of the closed-loop drive.
    pub loop_frames: u64,
}

/// Entry point of `gazeflow bench policy`.
pub fn main(args: &PolicyBench) -> Result<i32> {
    let (json, backend, frames, steps, batch) = args.model.parts()?;
    anyhow::ensure!(args.loop_frames > 0, "--loop-frames must be at least 1");
    let (presets, loop_frames) = (&args.presets, args.loop_frames);
    let device = gazeflow_nn::backend::device(backend)?;
    device.seed(0);
    let px = frame();
    let view = ImageView::packed(&px, (WIDTH, HEIGHT), 3)?;
    let points = [(300.0, 260.0), (520.0, 240.0), (424.0, 300.0)];
    let mut cases = Vec::new();
    for preset in presets {
        let cfg = PolicyConfig::preset(preset, MarkSource::Recorded)
            .with_context(|| format!("unknown preset `{preset}`"))?;
        let policy = Policy::new(PolicyModel::new(&cfg, &device), cfg.clone(), &device);
        let ms = time_runs(frames, || {
            policy.command(view, &points)?;
            Ok(())
        })?;
        cases.push(case("inference", preset, &cfg, backend, 1, ms));
        let [w, h] = cfg.input;
        let x = Tensor::<4>::random([1, 3, h, w], Distribution::Normal(0.0, 1.0), &device);
        let model = PolicyModel::new(&cfg, &device).valid();
        let ms = forward_ms(frames, |x| vec![model.forward(x)], &x)?;
        cases.push(case("forward_unfolded", preset, &cfg, backend, 1, ms));
        let model = model.fold();
        let ms = forward_ms(frames, |x| vec![model.forward(x)], &x)?;
        cases.push(case("forward_folded", preset, &cfg, backend, 1, ms));
    }
    let cfg = PolicyConfig::small(MarkSource::Recorded);
    let ex = Example::from_frame(view, &points, (0.1, 1.5), &cfg)?;
    let pool = vec![ex; batch * (steps + 1)];
    let params = TrainParams {
        epochs: 1,
        batch,
        ..TrainParams::default()
    };
    let mut trainer = Trainer::new(
        PolicyModel::new(&cfg, &device),
        cfg.clone(),
        params.clone(),
        &device,
    );
    let mut ms = Vec::with_capacity(steps);
    let mut last = Instant::now();
    trainer.epoch(&pool, &[], |step, _, _| {
        if step > 1 {
            ms.push(last.elapsed().as_secs_f64() * 1e3);
        }
        last = Instant::now();
    });
    cases.push(case("train_step", "small", &cfg, backend, batch, ms));
    let policy = Policy::new(PolicyModel::new(&cfg, &device), cfg.clone(), &device);
    let t = Instant::now();
    let drive = drive_closed_loop(7, loop_frames, 2, Some(&policy), None)?;
    let total_ms = t.elapsed().as_secs_f64() * 1e3;
    cases.push(case(
        "closed_loop",
        "small",
        &cfg,
        backend,
        drive.frames as usize,
        vec![total_ms],
    ));
    let title = format!("policy on {backend}: inference per {WIDTH}x{HEIGHT} frame (scale, 3 marks, forward), training step = flip + HSV + forward + backward + AdamW, closed loop = simulator + policy per frame in lockstep");
    print_model_cases(json, &title, &cases)?;
    Ok(0)
}
