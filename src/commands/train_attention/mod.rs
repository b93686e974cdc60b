//! `gazeflow train attention`: the attention model trained on recordings with the paper's
//! recipe (`gazeflow_attention::train`), with a progress bar, per-epoch validation, checkpoints
//! that resume, and a report (JSON + PNG curves) judged against two baselines.

mod baseline;
mod data;
mod report;

use crate::cli::TrainAttentionArgs;
use anyhow::{bail, Context, Result};
use gazeflow_attention::train::{validate, Progress, TrainParams, Trainer};
use gazeflow_attention::{backend, checkpoint, AttentionModel, Device, ModelConfig};
use gazeflow_learn::curves::Curves;
use gazeflow_learn::fit::{fit, Span};
use gazeflow_learn::run::RunFolder;
use gazeflow_learn::tasks::AttentionTask;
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
    let device = backend::device(args.train.backend.name()).map_err(anyhow::Error::msg)?;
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

    let mut trainer = Trainer::new(model, plan, params.clone(), &device);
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
    let span = Span {
        epochs: params.epochs,
        stop_after: args.train.stop_after,
    };
    let mut task = AttentionTask {
        trainer,
        cfg,
        train: &set.train,
        val: &val,
    };
    fit(&mut task, &files, &mut report, span)?;

    // Held-out report with the best epoch's model.
    let scoring = std::time::Instant::now();
    let (best, _) = checkpoint::load(&files.best(), None, &device)?;
    let model_scores = validate(&best, &val, &plan, &params, &device);
    let baselines = report.baselines.clone().unwrap_or_default();
    report.held_out_model = Some(model_scores);
    // The epochs' time is in; this adds the held-out scoring's.
    report.train_secs += scoring.elapsed().as_secs_f64();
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
    let mut cfg = ModelConfig::preset(args.preset.name()).with_context(|| {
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
