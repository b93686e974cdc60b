//! `gazeflow train policy`: the imitation policy over recorded drives, with a progress bar,
//! held-out error after every epoch, checkpoints that resume, and a report.
//!
//! Run folder: `last.bpk` (the weights after the last epoch), `best.bpk` (the epoch with the
//! lowest held-out MSE), `optimizer.bpk` and `progress.json` (what `--resume` needs),
//! `report.json` and `curves.png`.

use super::data::{load_sets, speed_stats, Sets, Source};
use crate::cli::TrainPolicyArgs;
use anyhow::{bail, Context, Result};
use gazeflow_learn::fit::{fit, Span};
use gazeflow_learn::policy_report::{LastEpochs, Recipe, Report, Setup};
use gazeflow_learn::run::RunFolder;
use gazeflow_learn::tasks::PolicyTask;
use gazeflow_policy::checkpoint;
use gazeflow_policy::config::{MarkSource, OutputScale, PolicyConfig};
use gazeflow_policy::train::{ModelTrainer, TrainParams, Trainer};
use gazeflow_policy::PolicyModel;
use std::path::{Path, PathBuf};

/// One training run, however its examples were read (the command and the budget experiment).
pub struct RunSpec {
    /// Preset name (new runs).
    pub preset: String,
    /// The recipe.
    pub params: TrainParams,
    /// Device name.
    pub backend: String,
    /// The run folder.
    pub out: PathBuf,
    /// Continue the run in `out`.
    pub resume: bool,
    /// Stop after this many epochs of this invocation (`--stop-after`).
    pub stop_after: Option<usize>,
    /// The output scaling of a new run; `None`: from its training examples' speeds. Runs that
    /// are compared with each other (the budget experiment) share one, so their held-out MSE
    /// is in the same units.
    pub output: Option<OutputScale>,
    /// A new run starts from these weights (and their configuration), with a new optimiser:
    /// a DAgger round from the round before.
    pub init: Option<PathBuf>,
}

/// The configuration of the run: the checkpoint's when resuming, else the preset's.
pub fn config(spec: &RunSpec, marks: MarkSource) -> Result<PolicyConfig> {
    if spec.resume {
        let last = RunFolder::new(&spec.out).last();
        return gazeflow_nn::checkpoint::load_config(&last)
            .with_context(|| format!("--resume: no run in {}", spec.out.display()));
    }
    if let Some(init) = &spec.init {
        return gazeflow_nn::checkpoint::load_config(init)
            .with_context(|| format!("no policy to start from at {}", init.display()));
    }
    PolicyConfig::preset(&spec.preset, marks)
        .with_context(|| format!("unknown preset `{}` (small, paper)", spec.preset))
}

/// The trainer of a new run (seeded weights, output scaled to the training speeds) or of the
/// run in `spec.out`.
fn start(
    spec: &RunSpec,
    mut cfg: PolicyConfig,
    train: &[gazeflow_policy::examples::Example],
    device: &gazeflow_nn::Device,
) -> Result<(Trainer, PolicyConfig, Report)> {
    if spec.resume {
        let files = RunFolder::new(&spec.out);
        let (model, cfg) = checkpoint::load(&files.last(), device)?;
        let progress = files.read_progress().context("--resume")?;
        let trainer = Trainer::new(model, cfg.clone(), spec.params.clone(), device)
            .resume(&files.optimizer(), progress)?;
        return Ok((trainer, cfg, Report::load(&spec.out).unwrap_or_default()));
    }
    if let Some(init) = &spec.init {
        let (model, cfg) = checkpoint::load(init, device)
            .with_context(|| format!("no policy to start from at {}", init.display()))?;
        let trainer = Trainer::new(model, cfg.clone(), spec.params.clone(), device);
        return Ok((trainer, cfg, Report::default()));
    }
    cfg.output = spec.output.unwrap_or_else(|| {
        let (speed_offset, speed_scale) = speed_stats(train);
        OutputScale {
            speed_offset,
            speed_scale,
            ..cfg.output
        }
    });
    // The same seed gives the same initial weights.
    device.seed(spec.params.seed);
    let model = PolicyModel::new(&cfg, device);
    Ok((
        Trainer::new(model, cfg.clone(), spec.params.clone(), device),
        cfg,
        Report::default(),
    ))
}

/// Trains `sets` as `spec` says; the report of the finished run.
pub fn run(spec: &RunSpec, cfg: PolicyConfig, sets: &Sets, mut setup: Setup) -> Result<Report> {
    let device = gazeflow_nn::backend::device(&spec.backend)?;
    let (trainer, cfg, mut report) = start(spec, cfg, &sets.train, &device)?;
    setup.recipe.parameters = trainer.model().trainable_params();
    report.setup = setup;
    let mut task = PolicyTask {
        trainer,
        cfg,
        train: &sets.train,
        val: &sets.val,
    };
    let span = Span {
        epochs: spec.params.epochs,
        stop_after: spec.stop_after,
    };
    fit(&mut task, &RunFolder::new(&spec.out), &mut report, span)?;
    Ok(report)
}

/// What a finished run printed: the best held-out epoch, the last epochs' MSE, the files.
pub fn print_summary(args: &TrainPolicyArgs, report: &Report, out: &Path) {
    if let Some(best) = report.best() {
        println!(
            "held out, best epoch {} (best.bpk): MSE {:.4}, steering {:.5} rad², speed {:.4} (m/s)²",
            best.epoch, best.val.mse, best.val.steering_mse, best.val.speed_mse
        );
    }
    let k = args.train.epochs.min(10);
    if let Some((mean, sd)) = report.last_epochs_mse(k) {
        println!("held-out MSE over the last {k} epochs: {mean:.4} ± {sd:.4}");
    }
    crate::commands::run_report::print_files(out);
}

/// Runs the command; exit code 0 when the run finished.
pub fn main(args: &TrainPolicyArgs) -> Result<i32> {
    if args.dagger.dagger > 0 {
        return super::dagger::main(args);
    }
    let spec = spec(
        args,
        &args.train.out,
        args.train.epochs,
        None,
        args.train.resume,
    )?;
    let report = train_on(args, &spec, &args.train.recordings, &args.train.val)?;
    print_summary(args, &report, &args.train.out);
    Ok(0)
}

/// The run the command's options describe in `out`, checked: `epochs` long, from `init`'s
/// weights or new, or resumed.
pub fn spec(
    args: &TrainPolicyArgs,
    out: &Path,
    epochs: usize,
    init: Option<PathBuf>,
    resume: bool,
) -> Result<RunSpec> {
    if args.train.batch == 0 || epochs == 0 || args.train.every == 0 {
        bail!("--batch, --epochs and --every must be at least 1");
    }
    if !(args.lr > 0.0 && args.lr < 1.0) {
        bail!("--lr must be in 0..1 (got {})", args.lr);
    }
    Ok(RunSpec {
        preset: args.preset.name().into(),
        params: TrainParams {
            epochs,
            batch: args.train.batch,
            lr: args.lr,
            weight_decay: args.weight_decay,
            seed: args.train.seed,
            ..TrainParams::default()
        },
        backend: args.train.backend.name().into(),
        out: out.to_path_buf(),
        resume,
        stop_after: args.train.stop_after,
        output: None,
        init,
    })
}

/// Reads `recordings` (held out: `val`) as the command's options say and trains `spec` on
/// them; the run's report.
pub fn train_on(
    args: &TrainPolicyArgs,
    spec: &RunSpec,
    recordings: &[PathBuf],
    val: &[PathBuf],
) -> Result<Report> {
    let cfg = config(spec, args.marks)?;
    let device = gazeflow_nn::backend::device(args.train.backend.name())?;
    let src = Source {
        recordings,
        val,
        every: args.train.every,
        attention_model: &args.attention_model,
        budget: args.budget,
        seed: args.train.seed,
    };
    let sets = load_sets(&src, &cfg, &device)?;
    tracing::info!(
        "{} training examples ({} of {} at budget {}), {} held out; {} policy (marks {}, {}x{}), on {}",
        sets.train.len(),
        sets.train.len(),
        sets.available,
        args.budget,
        sets.val.len(),
        args.preset,
        cfg.marks.name(),
        cfg.input[0],
        cfg.input[1],
        args.train.backend
    );
    let setup = Setup {
        preset: args.preset.name().into(),
        marks: cfg.marks.name().into(),
        attention_model: sets
            .predictor_hash
            .clone()
            .map(|h| (args.attention_model.display().to_string(), h)),
        budget: args.budget,
        examples: sets.train.len(),
        available: sets.available,
        recipe: Recipe {
            epochs: spec.params.epochs,
            batch: args.train.batch,
            lr: spec.params.lr,
            seed: args.train.seed,
            every: args.train.every,
            parameters: 0,
            backend: args.train.backend.name().into(),
        },
        train: sets.train_stats.clone(),
        val: sets.val_stats.clone(),
    };
    run(spec, cfg, &sets, setup)
}
