//! `gazeflow train detector`: the paper's recipe over recordings with the simulator's boxes,
//! with a progress bar, held-out mAP after every epoch, checkpoints that resume, and a report.
//!
//! Run folder: `last.bpk` (the averaged weights after the last epoch: what is evaluated and
//! shipped), `best.bpk` (the epoch with the best held-out mAP@.5:.95), `raw.bpk` and
//! `optimizer.bpk` (the raw weights and momenta a resumed run needs), `progress.json`,
//! `report.json` and `curves.png`.

use super::data::{load_sets, Sets};
use super::report::{table, EpochRow, Report, Setup};
use crate::cli::TrainDetectorArgs;
use crate::commands::run_report::Curves;
use anyhow::{bail, Context, Result};
use gazeflow_detect::augment::{AugmentParams, Sample};
use gazeflow_detect::checkpoint;
use gazeflow_detect::train::{learning_rate, TrainParams, Trainer};
use gazeflow_detect::{Detector, DetectorConfig};
use gazeflow_learn::attention_maps::AttentionChannel;
use gazeflow_learn::detector_run::{score, steps_per_epoch, train_epoch, Progress, RunParams};
use gazeflow_learn::run::RunFolder;
use gazeflow_nn::augment::Hsv;

/// A run's weights, as loaded or freshly made.
struct Start {
    trainer: Trainer,
    cfg: DetectorConfig,
    progress: Progress,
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
            progress.step,
            &files.optimizer(),
        )?;
        let report = Report::load(&args.train.out).unwrap_or_default();
        return Ok(Start {
            trainer,
            cfg,
            progress,
            report,
        });
    }
    let cfg = DetectorConfig::preset(&args.preset, channel.channels(), 2)
        .with_context(|| format!("unknown preset `{}` (small, tiny)", args.preset))?;
    // The same seed gives the same initial weights.
    device.seed(args.train.seed);
    let model = Detector::new(&cfg, device);
    Ok(Start {
        trainer: Trainer::new(model, &cfg, &run.recipe, device),
        cfg,
        progress: Progress::default(),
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
        preset: args.preset.clone(),
        attention: channel.name().into(),
        attention_model: predictor_hash.map(|h| (args.attention_model.display().to_string(), h)),
        mosaic: run.augment.mosaic,
        hsv_value: run.augment.hsv.v,
        epochs: run.epochs,
        batch: run.batch,
        lr: run.recipe.lr,
        seed: run.seed,
        every: args.train.every,
        parameters,
        backend: args.train.backend.clone(),
        train: train_stats,
        val: val_stats,
    };
    (train, val, setup)
}

/// One epoch: train (progress on the bar, or a line every 30 s without a terminal), score the
/// averaged weights on the held-out set, print the line, save.
struct EpochRun<'a> {
    args: &'a TrainDetectorArgs,
    cfg: &'a DetectorConfig,
    run: &'a RunParams,
    device: &'a gazeflow_nn::Device,
    train: &'a [Sample],
    val: &'a [Sample],
    bar: indicatif::ProgressBar,
}

impl EpochRun<'_> {
    fn epoch(
        &self,
        trainer: &mut Trainer,
        progress: &mut Progress,
        report: &mut Report,
        plain: &mut std::time::Instant,
    ) -> Result<()> {
        let (run, b) = (self.run, &self.bar);
        let epoch_start = std::time::Instant::now();
        b.set_prefix(format!("{}/{}", progress.epochs_done + 1, run.epochs));
        let mut smooth = None::<f64>;
        let loss = train_epoch(
            trainer,
            self.train,
            self.cfg,
            run,
            self.device,
            progress,
            |step, total, l| {
                let s = smooth.map_or(l, |s| 0.9 * s + 0.1 * l);
                smooth = Some(s);
                b.set_position(step as u64);
                b.set_message(format!("{s:.4}"));
                if b.is_hidden() && plain.elapsed().as_secs() >= 30 {
                    *plain = std::time::Instant::now();
                    tracing::info!("step {step}/{total}  loss {s:.4}");
                }
            },
        );
        let spe = steps_per_epoch(self.train.len(), run.batch);
        let row = EpochRow {
            epoch: progress.epochs_done,
            loss,
            lr: learning_rate(
                &run.recipe,
                progress.step.saturating_sub(1),
                spe,
                run.epochs,
            ),
            samples_per_s: self.train.len() as f64 / epoch_start.elapsed().as_secs_f64().max(1e-9),
            val: score(trainer.ema(), self.cfg, self.val, run.batch, self.device)?,
        };
        b.suspend(|| {
            println!(
                "epoch {:>3}  loss {:.4} (box {:.4}, obj {:.4}, cls {:.4})  val mAP@.5 {:.3}  mAP@.5:.95 {:.3}  {:.1} samples/s  lr {:.2e}",
                row.epoch, row.loss.total, row.loss.boxes, row.loss.objectness, row.loss.classes,
                row.val.map50, row.val.map50_95, row.samples_per_s, row.lr
            )
        });
        save_epoch(
            trainer,
            self.cfg,
            &RunFolder::new(&self.args.train.out),
            *progress,
            row,
            report,
        )?;
        report.train_secs += epoch_start.elapsed().as_secs_f64();
        report.save(&self.args.train.out)
    }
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
    let device = gazeflow_nn::backend::device(&args.train.backend)?;
    let Start {
        mut trainer,
        cfg,
        mut progress,
        mut report,
    } = start(args, channel, &run, &device)?;
    let sets = load_sets(args, channel, cfg.input, &device)?;
    let parameters = trainer.model().trainable_params();
    let (train, val, setup) = describe(args, channel, &run, &cfg, sets, parameters);
    report.setup = setup;
    let spe = steps_per_epoch(train.len(), run.batch);
    let epochs = EpochRun {
        args,
        cfg: &cfg,
        run: &run,
        device: &device,
        train: &train,
        val: &val,
        bar: crate::commands::run_report::epoch_bar(
            (spe * run.epochs) as u64,
            progress.step as u64,
        ),
    };
    let mut plain = std::time::Instant::now();
    let first = progress.epochs_done;
    while crate::cli::more_epochs(
        first,
        progress.epochs_done,
        run.epochs,
        args.train.stop_after,
    ) {
        epochs.epoch(&mut trainer, &mut progress, &mut report, &mut plain)?;
    }
    epochs.bar.finish_and_clear();
    summary(args, &report);
    Ok(0)
}

/// After each epoch: the averaged and raw weights, the optimiser and progress for `--resume`,
/// and the best checkpoint by held-out mAP@.5:.95.
fn save_epoch(
    trainer: &Trainer,
    cfg: &DetectorConfig,
    files: &RunFolder,
    progress: Progress,
    row: EpochRow,
    report: &mut Report,
) -> Result<()> {
    checkpoint::save(trainer.ema(), cfg, &files.last())?;
    checkpoint::save(&trainer.model(), cfg, &files.raw())?;
    trainer.save_optimizer(&files.optimizer())?;
    files.write_progress(progress)?;
    if report.record(row, |new, best| new.val.map50_95 > best.val.map50_95) {
        checkpoint::save(trainer.ema(), cfg, &files.best())?;
    }
    Ok(())
}
