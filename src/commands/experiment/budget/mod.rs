//! `gazeflow experiment budget`: the paper's second experiment. The imitation policy with the
//! recorded attention marked into its frames (Agent+Att) and without (Agent−Att), trained on
//! nested seeded fractions of one training set, several seeds each; the mean held-out MSE of the
//! last epochs per budget, and what the paper could not measure: how each trained agent drives
//! the simulated car in closed loop. Every (agent, budget, seed) is a resumable cell.

pub(super) mod results;
mod scale;

use super::record_drives;
use crate::cli::ExperimentBudgetArgs;
use crate::commands::policy::dagger::{drive_round, RoundDrives};
use crate::commands::policy::data::{read_all, speed_stats, Sets};
use crate::commands::policy::eval::total;
use crate::commands::policy::train::{config, run, RunSpec};
use anyhow::{bail, Context, Result};
use gazeflow_learn::policy_drive::{drive_closed_loop, DriveResult};
use gazeflow_learn::policy_report::{Recipe, Report, Setup};
use gazeflow_policy::config::OutputScale;
use gazeflow_policy::examples::{budget_subset, Example};
use gazeflow_policy::train::TrainParams;
use gazeflow_policy::{MarkSource, Policy, PolicyConfig};
use results::BudgetCell;
use scale::{same_budget, Agent, BudgetScale, DaggerPlan};
use std::path::{Path, PathBuf};

/// Actuation delay of the closed-loop drives (frames), as in `examples/closed-loop.yaml`.
const DRIVE_DELAY: u64 = 2;

/// The training pool (budget 1.0) and the held-out examples, read once for every cell: the
/// points are kept, and an Agent−Att cell simply does not draw them.
struct Data {
    pool: Vec<Example>,
    val: Vec<Example>,
    /// One output scaling for every cell (from the whole pool), so their MSEs compare.
    output: OutputScale,
}

fn read_data(scale: &BudgetScale, train: &[PathBuf], val: &[PathBuf]) -> Result<Data> {
    let cfg = PolicyConfig::preset(scale.preset, MarkSource::Recorded)
        .with_context(|| format!("preset {}", scale.preset))?;
    let (mut pool, _) = read_all(train, &cfg, scale.every, None)?;
    pool.truncate(scale.pool);
    let (val, _) = read_all(val, &cfg, scale.every, None)?;
    tracing::info!(
        "{} training examples (budget 1.0), {} held out",
        pool.len(),
        val.len()
    );
    let (speed_offset, speed_scale) = speed_stats(&pool);
    let output = OutputScale {
        speed_offset,
        speed_scale,
        ..cfg.output
    };
    Ok(Data { pool, val, output })
}

fn cell_file(out: &Path, agent: &Agent, budget: f64, seed: u64) -> PathBuf {
    out.join("cells")
        .join(format!("{}-b{budget:.2}-seed{seed}.json", agent.id))
}

/// Runs the command.
pub fn budget(args: &ExperimentBudgetArgs) -> Result<i32> {
    let scale = BudgetScale::named(args.scale.name())?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("experiments/budget-{}", scale.name)));
    std::fs::create_dir_all(out.join("cells"))
        .with_context(|| format!("cannot create {}", out.display()))?;
    let cells = scale.cells();
    let selected =
        |b: f64| args.budgets.is_empty() || args.budgets.iter().any(|&x| same_budget(x, b));
    if let Some(b) = args
        .budgets
        .iter()
        .find(|&&b| !cells.iter().any(|c| same_budget(c.1, b)))
    {
        bail!("scale {} has no cells at budget {b}", scale.name);
    }
    let left: Vec<_> = cells
        .iter()
        .filter(|(s, b, a)| selected(*b) && !cell_file(&out, a, *b, *s).exists())
        .collect();
    let todo: Vec<_> = left
        .iter()
        .copied()
        .take(args.cells.unwrap_or(usize::MAX))
        .collect();
    if !todo.is_empty() {
        let drives = out.join("drives");
        let train = record_drives(&scale.train_seeds, scale.frames, false, &drives)?;
        let val = record_drives(&scale.val_seeds, scale.frames, false, &drives)?;
        let data = read_data(&scale, &train, &val)?;
        for &&(seed, budget, agent) in &todo {
            tracing::info!("== cell: {} at budget {budget}, seed {seed}", agent.name);
            let cell = run_cell(
                &scale,
                &agent,
                budget,
                seed,
                &data,
                &out,
                args.backend.name(),
            )?;
            let file = cell_file(&out, &agent, budget, seed);
            super::write_json(&file, &cell)?;
            tracing::info!("   {}", file.display());
        }
    }
    let done: Vec<BudgetCell> = super::load_json(&out.join("cells"))?;
    println!("{}", results::write(&out, &scale, &done)?);
    if left.len() > todo.len() {
        super::say_remaining(done.len(), cells.len());
    } else if !args.budgets.is_empty() && done.len() < cells.len() {
        println!(
            "{} of {} cells done; every cell at budgets {:?} is done",
            done.len(),
            cells.len(),
            args.budgets
        );
    }
    Ok(0)
}

/// What one training run of a cell is.
struct Training<'a> {
    agent: &'a Agent,
    budget: f64,
    seed: u64,
    epochs: usize,
    run_dir: PathBuf,
    /// A DAgger round starts from the round before.
    init: Option<PathBuf>,
    /// Examples of a DAgger agent's drives so far, beside its budget's subset.
    extra: &'a [Example],
}

/// Trains (or finishes training) one run; its report.
fn train(scale: &BudgetScale, t: &Training, data: &Data, backend: &str) -> Result<Report> {
    let spec = RunSpec {
        preset: scale.preset.into(),
        params: TrainParams {
            epochs: t.epochs,
            batch: scale.batch,
            seed: t.seed,
            ..TrainParams::default()
        },
        backend: backend.into(),
        resume: gazeflow_learn::run::RunFolder::new(&t.run_dir).can_resume(),
        stop_after: None,
        out: t.run_dir.clone(),
        output: Some(data.output),
        init: t.init.clone(),
    };
    let agent = t.agent;
    let mut cfg = config(&spec, agent.marks)?;
    if let (Some(r), false, None) = (agent.radius, spec.resume, &t.init) {
        cfg.mark_style.radius = r;
    }
    let subset = budget_subset(data.pool.len(), t.budget, t.seed);
    let seen = |e: &Example| {
        if agent.blank_frame {
            blank(e)
        } else {
            e.clone()
        }
    };
    let sets = Sets {
        train: subset
            .iter()
            .map(|&i| seen(&data.pool[i]))
            .chain(t.extra.iter().cloned())
            .collect(),
        available: data.pool.len(),
        val: data.val.iter().map(seen).collect(),
        predictor_hash: None,
        train_stats: Vec::new(),
        val_stats: Vec::new(),
    };
    let setup = Setup {
        preset: scale.preset.into(),
        marks: agent.marks.name().into(),
        budget: t.budget,
        examples: sets.train.len(),
        available: sets.available,
        recipe: Recipe {
            epochs: t.epochs,
            batch: scale.batch,
            lr: spec.params.lr,
            seed: t.seed,
            every: scale.every,
            parameters: 0,
            backend: backend.into(),
        },
        ..Setup::default()
    };
    run(&spec, cfg, &sets, setup)
}

/// The closed-loop drives of the weights in `checkpoint` on the scale's held-out tracks, summed.
fn drive(scale: &BudgetScale, checkpoint: &Path, backend: &str) -> Result<DriveResult> {
    let device = gazeflow_nn::backend::device(backend)?;
    let policy = Policy::load(checkpoint, &device)?;
    let drives = scale
        .drive_seeds
        .iter()
        .map(|&s| {
            Ok(drive_closed_loop(
                s,
                scale.drive_frames,
                DRIVE_DELAY,
                Some(&policy),
                None,
            )?)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(total(&drives))
}

fn run_dir(out: &Path, agent: &Agent, budget: f64, seed: u64) -> PathBuf {
    out.join("runs")
        .join(format!("{}-b{budget:.2}-seed{seed}", agent.id))
}

/// Trains (or finishes training) one cell's agent, then drives it.
fn run_cell(
    scale: &BudgetScale,
    agent: &Agent,
    budget: f64,
    seed: u64,
    data: &Data,
    out: &Path,
    backend: &str,
) -> Result<BudgetCell> {
    let started = std::time::Instant::now();
    let (epochs, last_k) = scale.epochs(budget);
    let base = Training {
        agent: &agent.base(),
        budget,
        seed,
        epochs,
        run_dir: run_dir(out, &agent.base(), budget, seed),
        init: None,
        extra: &[],
    };
    let mut report = train(scale, &base, data, backend)?;
    let mut last = gazeflow_learn::run::RunFolder::new(&base.run_dir).last();
    let mut last_k = last_k;
    if agent.dagger {
        let plan = scale
            .dagger
            .as_ref()
            .with_context(|| format!("scale {} has no DAgger rounds", scale.name))?;
        (report, last) = dagger_rounds(scale, plan, agent, &base, data, out, backend)?;
        last_k = (plan.round_epochs / 2).max(1);
    }
    // An agent trained on blank frames would see the camera's in closed loop: not driven.
    let drive = if agent.blank_frame {
        None
    } else {
        Some(drive(scale, &last, backend)?)
    };
    Ok(BudgetCell::new(
        (agent, budget, seed),
        scale,
        last_k,
        &report,
        drive,
        started.elapsed().as_secs_f64(),
    ))
}

/// The DAgger agent's rounds after its behaviour-cloning run `base`: each drives the round
/// before's last weights on the plan's training tracks (the expert labelling every frame),
/// adds those frames, and trains from those weights. The last round's report and weights.
fn dagger_rounds(
    scale: &BudgetScale,
    plan: &DaggerPlan,
    agent: &Agent,
    base: &Training,
    data: &Data,
    out: &Path,
    backend: &str,
) -> Result<(Report, PathBuf)> {
    let dir = run_dir(out, agent, base.budget, base.seed);
    let cfg = PolicyConfig::preset(scale.preset, MarkSource::Recorded)
        .with_context(|| format!("preset {}", scale.preset))?;
    let mut extra = Vec::new();
    let mut last = gazeflow_learn::run::RunFolder::new(&base.run_dir).last();
    let mut report = None;
    for r in 1..=plan.rounds {
        let round = crate::commands::policy::dagger::round_dir(&dir, r);
        let drives = RoundDrives {
            round: r,
            beta: crate::commands::policy::dagger::beta(plan.beta, r),
            seeds: &plan.drive_seeds,
            frames: plan.drive_frames,
            delay: DRIVE_DELAY,
            backend,
            attention_model: Path::new(""),
        };
        let (paths, _) = drive_round(&drives, &last, &round.join("drives"))?;
        extra.extend(read_all(&paths, &cfg, scale.every, None)?.0);
        let t = Training {
            agent,
            epochs: plan.round_epochs,
            run_dir: round.clone(),
            init: Some(last),
            extra: &extra,
            ..*base
        };
        report = Some(train(scale, &t, data, backend)?);
        last = gazeflow_learn::run::RunFolder::new(&round).last();
    }
    let report = report.with_context(|| "a DAgger plan needs at least one round")?;
    Ok((report, last))
}

/// The example with its frame a uniform grey and its marks kept.
fn blank(e: &Example) -> Example {
    Example {
        rgb: vec![128; e.rgb.len()],
        ..e.clone()
    }
}
