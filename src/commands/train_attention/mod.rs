//! `gazeflow train attention`: the attention model trained on recordings with the paper's
//! recipe (`gazeflow_attention::train`), with a progress bar, per-epoch validation, checkpoints
//! that resume, and a report (JSON + PNG curves) judged against two baselines.

mod baseline;
mod data;
mod report;

use crate::cli::TrainAttentionArgs;
use crate::commands::run_report::Curves;
use anyhow::{bail, Context, Result};
use gazeflow_attention::train::{validate, EpochReport, Example, Progress, TrainParams, Trainer};
use gazeflow_attention::{backend, checkpoint, AttentionModel, Device, ModelConfig};
use gazeflow_learn::run::RunFolder;
use indicatif::{ProgressBar, ProgressStyle};
use report::{HeldOut, Report};

/// Where a run starts: a new model (or `--init`), or the last epoch of `--resume`.
struct Start {
    model: AttentionModel,
    cfg: ModelConfig,
    progress: Progress,
    report: Report,
    /// The centre prior is new: set it to the training data's mean map before the first step.
    new_prior: bool,
}

/// Runs the command; exit code 0 when the run finished.
pub fn attention(args: &TrainAttentionArgs) -> Result<i32> {
    let device = backend::device(&args.train.backend).map_err(anyhow::Error::msg)?;
    let files = RunFolder::new(&args.train.out);
    let start = if args.train.resume {
        resumed(args, &files, &device)?
    } else {
        fresh(args, &device)?
    };
    let params = train_params(args)?;
    let Start {
        mut model,
        mut cfg,
        progress,
        mut report,
        new_prior,
    } = start;

    let (set, plan) = read_data(args, &cfg)?;
    let val: Vec<_> = set.val.iter().map(|h| h.example.clone()).collect();
    tracing::info!(
        "{} training examples, {} held out ({} frames read; one in {}); model {} ({} parameters) at {}x{} on {}",
        set.train.len(),
        val.len(),
        set.sources.iter().map(|s| s.frames).sum::<usize>(),
        args.train.every,
        args.preset,
        AttentionModel::new(&cfg, &device).trainable_params(),
        plan.padded.0,
        plan.padded.1,
        args.train.backend
    );
    let centre = baseline::centre_bias(&set.train, plan.scaled.0 * plan.scaled.1);
    if new_prior && cfg.prior.is_some() {
        // The network starts as good as the centre bias and learns what the image adds.
        cfg.prior = Some([plan.padded.1, plan.padded.0]);
        model = model.with_centre_prior(&centre, plan.scaled, plan.padded);
    }
    report.set_up(args, &set.sources, &cfg);
    report.baselines = Some(HeldOut {
        centre_bias: baseline::score(&set.val, plan.scaled, |_| Some(centre.clone())),
        previous_map: baseline::score(&set.val, plan.scaled, baseline::previous),
    });

    let mut trainer = Trainer::new(model, &plan, &params, &device);
    if args.train.resume {
        trainer = trainer
            .resume(&files.optimizer(), progress)
            .map_err(|e| anyhow::anyhow!("--resume: {e}"))?;
        tracing::info!(
            "resuming after epoch {} (step {})",
            progress.epochs_done,
            progress.step
        );
    }
    let started = std::time::Instant::now();
    let budget = (&params, args.train.stop_after);
    train_epochs(&mut trainer, &set.train, &val, budget, |trainer, epoch| {
        save_epoch(trainer, &cfg, &files, epoch, &mut report)
    })?;

    // Held-out report with the best epoch's model.
    let (best, _) = checkpoint::load(&files.best(), None, &device)?;
    let model_scores = validate(&best, &val, &plan, &params, &device);
    let baselines = report.baselines.clone().unwrap_or_default();
    report.held_out_model = Some(model_scores);
    report.train_secs += started.elapsed().as_secs_f64();
    report.save(&args.train.out)?;
    println!("{}", report::table(&model_scores, &baselines));
    println!(
        "checkpoint {} (best), {} (last); report {}, curves {}",
        files.best().display(),
        files.last().display(),
        args.train.out.join("report.json").display(),
        args.train.out.join("curves.png").display()
    );
    Ok(0)
}

/// `--resume`: the last checkpoint, its progress and the report so far.
fn resumed(args: &TrainAttentionArgs, files: &RunFolder, device: &Device) -> Result<Start> {
    let (model, cfg) = checkpoint::load(&files.last(), None, device).with_context(|| {
        format!(
            "--resume: no run to continue in {}",
            args.train.out.display()
        )
    })?;
    let progress = files.read_progress().context("--resume")?;
    Ok(Start {
        model,
        cfg,
        progress,
        report: Report::load(&args.train.out).unwrap_or_default(),
        new_prior: false,
    })
}

/// A new run: the preset with the command's changes, from scratch or from `--init`.
fn fresh(args: &TrainAttentionArgs, device: &Device) -> Result<Start> {
    let mut cfg = ModelConfig::preset(&args.preset).with_context(|| {
        format!(
            "unknown preset `{}` (small, resnet18, resnet34)",
            args.preset
        )
    })?;
    if let Some(scale) = args.scale {
        if !(0.05..=2.0).contains(&scale) {
            bail!("--scale must be in 0.05..2 (got {scale})");
        }
        cfg.input.scale = scale;
    }
    if args.no_prior {
        cfg.prior = None;
    }
    let mut new_prior = false;
    // The same seed gives the same initial weights (and a new prior the same values).
    device.seed(args.train.seed);
    let model = match &args.init {
        Some(p) => {
            let mut model = checkpoint::load(p, Some(&cfg), device)
                .with_context(|| format!("--init {}", p.display()))?
                .0;
            match (cfg.prior, &model.centre_prior) {
                // --no-prior: the network's weights only.
                (None, _) => model.centre_prior = None,
                // A checkpoint from before the prior: its weights, a new prior.
                (Some(_), None) => {
                    model.centre_prior = AttentionModel::new(&cfg, device).centre_prior;
                    new_prior = true;
                }
                // Its own prior goes on training, at its own size.
                (Some(_), Some(p)) => {
                    let [_, _, h, w] = p.val().dims();
                    cfg.prior = Some([h, w]);
                }
            }
            model
        }
        None => {
            new_prior = true;
            AttentionModel::new(&cfg, device)
        }
    };
    Ok(Start {
        model,
        cfg,
        progress: Progress::default(),
        report: Report::default(),
        new_prior,
    })
}

/// The recipe from the command line, checked.
fn train_params(args: &TrainAttentionArgs) -> Result<TrainParams> {
    let params = TrainParams {
        epochs: args.train.epochs,
        batch: args.train.batch,
        lr: args.lr,
        weight_decay: args.weight_decay,
        warmup_steps: args.warmup_steps,
        seed: args.train.seed,
        ..TrainParams::default()
    };
    if params.batch == 0 || params.epochs == 0 || args.train.every == 0 {
        bail!("--batch, --epochs and --every must be at least 1");
    }
    if !(0.0..1.0).contains(&args.val_split) {
        bail!("--val-split must be in 0..1 (got {})", args.val_split);
    }
    Ok(params)
}

/// The examples (with a spinner while the recordings are read) and the input plan.
fn read_data(
    args: &TrainAttentionArgs,
    cfg: &ModelConfig,
) -> Result<(data::DataSet, gazeflow_attention::config::Plan)> {
    let input = cfg.input;
    let plan_for = move |w: usize, h: usize| input.plan(w, h);
    let reading = ProgressBar::new_spinner().with_style(
        ProgressStyle::with_template("{spinner} reading recordings: {pos} frames ({per_sec})")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    let split = data::Split {
        train: &args.train.recordings,
        val: &args.train.val,
        val_fraction: args.val_split,
        every: args.train.every,
    };
    let set = data::load(&split, &plan_for, &mut || reading.inc(1))?;
    reading.finish_and_clear();
    if set.train.is_empty() || set.val.is_empty() {
        bail!(
            "{} training and {} validation examples: give more recordings, a smaller --every, or --val FILE",
            set.train.len(),
            set.val.len()
        );
    }
    let Some(plan) = frame_plan(&args.train.recordings, cfg) else {
        bail!("no frames in the recordings");
    };
    Ok((set, plan))
}

/// The remaining epochs with a progress bar (plain lines every 30 s off a terminal), calling
/// `after` with each epoch's report.
fn train_epochs(
    trainer: &mut Trainer,
    train: &[Example],
    val: &[Example],
    (params, stop_after): (&TrainParams, Option<usize>),
    mut after: impl FnMut(&Trainer, &EpochReport) -> Result<()>,
) -> Result<()> {
    let total = trainer.total_steps(train.len()) as u64;
    let bar = crate::commands::run_report::epoch_bar(total, trainer.progress().step as u64);
    let started = std::time::Instant::now();
    let mut plain = started;
    let first_step = trainer.progress().step;
    let first = trainer.progress().epochs_done;
    while crate::cli::more_epochs(
        first,
        trainer.progress().epochs_done,
        params.epochs,
        stop_after,
    ) {
        bar.set_prefix(format!(
            "{}/{}",
            trainer.progress().epochs_done + 1,
            params.epochs
        ));
        let mut smooth = None::<f64>;
        let epoch = trainer.epoch(train, val, |step, total, loss| {
            let s = smooth.map_or(loss, |s| 0.9 * s + 0.1 * loss);
            smooth = Some(s);
            bar.set_position(step as u64);
            bar.set_message(format!("{s:.5}"));
            // Not a terminal (a log file, CI): a plain line now and then instead of the bar.
            if bar.is_hidden() && plain.elapsed().as_secs() >= 30 {
                plain = std::time::Instant::now();
                let done = step.saturating_sub(first_step).max(1) as f64;
                let per_step = started.elapsed().as_secs_f64() / done;
                tracing::info!(
                    "step {step}/{total}  loss {s:.5}  {:.2} examples/s  ETA {:.0} min",
                    params.batch as f64 / per_step,
                    per_step * total.saturating_sub(step) as f64 / 60.0
                );
            }
        });
        bar.suspend(|| print_epoch(&epoch));
        after(trainer, &epoch)?;
    }
    bar.finish_and_clear();
    Ok(())
}

/// The input plan of the first recording's frame size.
fn frame_plan(
    recordings: &[std::path::PathBuf],
    cfg: &ModelConfig,
) -> Option<gazeflow_attention::config::Plan> {
    let rec = gazeflow_record::Recording::open(recordings.first()?).ok()?;
    let t = gazeflow_dataset::topics(&rec).ok()?;
    let first = rec.samples(|n| n == t.frame).ok()?.next()?.ok()?;
    let info = gazeflow_msg::FrameInfo::parse(&first.sample.payload).ok()?;
    Some(cfg.input.plan(info.width as usize, info.height as usize))
}

fn print_epoch(e: &EpochReport) {
    println!(
        "epoch {:>3}  train loss {:.5}  val loss {:.5}  CC {:.3}  NSS {:.3}  KLD {:.3}  SIM {:.3}  {:.1} examples/s  lr {:.2e}",
        e.epoch, e.train_loss, e.val.loss, e.val.cc, e.val.nss, e.val.kld, e.val.sim, e.examples_per_s, e.lr
    );
}

/// After each epoch: the last checkpoint, the optimiser and progress for `--resume`, the best
/// checkpoint by validation CC, and the report with its curves.
fn save_epoch(
    trainer: &Trainer,
    cfg: &ModelConfig,
    files: &RunFolder,
    epoch: &EpochReport,
    report: &mut Report,
) -> Result<()> {
    let model = trainer.model();
    checkpoint::save(&model, cfg, &files.last())?;
    trainer
        .save_optimizer(&files.optimizer())
        .map_err(anyhow::Error::msg)?;
    files.write_progress(trainer.progress())?;
    if report.record(*epoch, |new, best| new.val.cc > best.val.cc) {
        checkpoint::save(&model, cfg, &files.best())?;
    }
    report.save(files.dir())
}
