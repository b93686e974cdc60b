//! `gazeflow train detector`: the paper's recipe over recordings with the simulator's boxes,
//! with a progress bar, held-out mAP after every epoch, checkpoints that resume, and a report.
//!
//! Run folder: `last.bpk` (the averaged weights after the last epoch: what is evaluated and
//! shipped), `best.bpk` (the epoch with the best held-out mAP@.5:.95), `raw.bpk` and
//! `optimizer.bpk` (the raw weights and momenta a resumed run needs), `progress.json`,
//! `report.json` and `curves.png`.

use super::data::{load_sets, Sets};
use crate::cli::TrainDetectorArgs;
use anyhow::{bail, Context, Result};
use gazeflow_detect::augment::{AugmentParams, Sample};
use gazeflow_detect::checkpoint;
use gazeflow_detect::train::{ModelTrainer, TrainParams, Trainer};
use gazeflow_detect::{Detector, DetectorConfig};
use gazeflow_learn::attention_maps::AttentionChannel;
use gazeflow_learn::detector_report::{table, Recipe, Report, Setup};
use gazeflow_learn::detector_run::RunParams;
use gazeflow_learn::fit::{fit, Span};
use gazeflow_learn::run::RunFolder;
use gazeflow_learn::tasks::DetectorTask;
use gazeflow_nn::augment::Hsv;

/// A run's weights, as loaded or freshly made.
struct Start {
    trainer: Trainer,
    cfg: DetectorConfig,
    report: Report,
}

fn run_params(args: &TrainDetectorArgs) -> Result<RunParams> {
    if args.train.batch == 0 || args.train.epochs == 0 || args.train.every == 0 {
        bail!("--batch, --epochs and --every must be at least 1");
    }
    if !(args.lr > 0.0 && args.lr < 1.0) {
        bail!("--lr must be in 0..1 (got {})", args.lr);
    }
    if !(0.0..1.0).contains(&args.hsv_value) {
        bail!("--hsv-value must be in 0..1 (got {})", args.hsv_value);
    }
    Ok(RunParams {
        epochs: args.train.epochs,
        batch: args.train.batch,
        seed: args.train.seed,
        augment: AugmentParams {
            mosaic: !args.no_mosaic,
            hsv: Hsv {
                v: args.hsv_value,
                ..Hsv::default()
            },
            ..AugmentParams::default()
        },
        recipe: TrainParams {
            lr: args.lr,
            weight_decay: args.weight_decay,
            warmup_epochs: args.warmup_epochs,
            ..TrainParams::default()
        },
    })
}

/// A new run, or the one in `--out` continued.
fn start(
    args: &TrainDetectorArgs,
    channel: AttentionChannel,
    run: &RunParams,
    device: &gazeflow_nn::Device,
) -> Result<Start> {
    let files = RunFolder::new(&args.train.out);
    if args.train.resume {
        let ctx = |what: &str| format!("--resume: no {what} in {}", args.train.out.display());
        let (raw, cfg) = checkpoint::load(&files.raw(), device).with_context(|| ctx("raw.bpk"))?;
        let (ema, _) = checkpoint::load(&files.last(), device).with_context(|| ctx("last.bpk"))?;
        let progress = files.read_progress().context("--resume")?;
        let trainer = Trainer::new(raw, &cfg, &run.recipe, device).resume(
            ema,
            &files.optimizer(),
            progress,
        )?;
        let report = Report::load(&args.train.out).unwrap_or_default();
        return Ok(Start {
            trainer,
            cfg,
            report,
        });
    }
    let cfg = DetectorConfig::preset(args.preset.name(), channel.channels(), 2)
        .with_context(|| format!("unknown preset `{}` (small, tiny)", args.preset))?;
    // The same seed gives the same initial weights.
    device.seed(args.train.seed);
    let model = Detector::new(&cfg, device);
    Ok(Start {
        trainer: Trainer::new(model, &cfg, &run.recipe, device),
        cfg,
        report: Report::default(),
    })
}

/// Logs what is about to be trained and puts it into the report's setup.
fn describe(
    args: &TrainDetectorArgs,
    channel: AttentionChannel,
    run: &RunParams,
    cfg: &DetectorConfig,
    sets: Sets,
    parameters: usize,
) -> (Vec<Sample>, Vec<Sample>, Setup) {
    let Sets {
        train,
        val,
        predictor_hash,
        train_stats,
        val_stats,
    } = sets;
    tracing::info!(
        "{} training samples ({} objects), {} held out; {} {} ({} parameters, {}x{}, {} channels, attention {}), Mosaic {}, on {}",
        train.len(),
        train_stats.iter().map(|s| s.objects).sum::<usize>(),
        val.len(),
        args.preset,
        if cfg.in_channels == 4 { "Att-YOLOv7" } else { "YOLOv7" },
        parameters,
        cfg.input[0],
        cfg.input[1],
        cfg.in_channels,
        channel.name(),
        if run.augment.mosaic { "on" } else { "off" },
        args.train.backend
    );
    let setup = Setup {
        preset: args.preset.name().into(),
        attention: channel.name().into(),
        attention_model: predictor_hash.map(|h| (args.attention_model.display().to_string(), h)),
        mosaic: run.augment.mosaic,
        hsv_value: run.augment.hsv.v,
        recipe: Recipe {
            epochs: run.epochs,
            batch: run.batch,
            lr: run.recipe.lr,
            seed: run.seed,
            every: args.train.every,
            parameters,
            backend: args.train.backend.name().into(),
        },
        train: train_stats,
        val: val_stats,
    };
    (train, val, setup)
}

/// The closing lines: the best epoch's table and where everything is.
fn summary(args: &TrainDetectorArgs, report: &Report) {
    if let Some(best) = report.best() {
        println!(
            "held out, best epoch {} (best.bpk):\n{}",
            best.epoch,
            table(&best.val)
        );
    }
    crate::commands::run_report::print_files(&args.train.out);
}

/// Runs the command; exit code 0 when the run finished.
pub fn main(args: &TrainDetectorArgs) -> Result<i32> {
    let channel = args.attention;
    let run = run_params(args)?;
    let device = gazeflow_nn::backend::device(args.train.backend.name())?;
    let Start {
        trainer,
        cfg,
        mut report,
    } = start(args, channel, &run, &device)?;
    let sets = load_sets(args, channel, cfg.input, &device)?;
    let parameters = trainer.model().trainable_params();
    let (train, val, setup) = describe(args, channel, &run, &cfg, sets, parameters);
    report.setup = setup;
    let span = Span {
        epochs: run.epochs,
        stop_after: args.train.stop_after,
    };
    let mut task = DetectorTask {
        trainer,
        cfg,
        run,
        device,
        train: &train,
        val: &val,
    };
    fit(
        &mut task,
        &RunFolder::new(&args.train.out),
        &mut report,
        span,
    )?;
    summary(args, &report);
    Ok(0)
}
