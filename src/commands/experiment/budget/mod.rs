//! `gazeflow experiment budget`: the paper's second experiment. The imitation policy with the
//! recorded attention marked into its frames (Agent+Att) and without (Agent−Att), trained on
//! nested seeded fractions of one training set, several seeds each; the mean held-out MSE of the
//! last epochs per budget, and what the paper could not measure: how each trained agent drives
//! the simulated car in closed loop. Every (agent, budget, seed) is a resumable cell.

mod results;
mod scale;

use super::record_drives;
use crate::cli::ExperimentBudgetArgs;
use crate::commands::policy::data::{read_all, speed_stats, Sets};
use crate::commands::policy::eval::total;
use crate::commands::policy::train::{config, run, RunSpec};
use anyhow::{Context, Result};
use gazeflow_learn::policy_drive::drive_closed_loop;
use gazeflow_learn::policy_report::Setup;
use gazeflow_policy::config::OutputScale;
use gazeflow_policy::examples::{budget_subset, Example};
use gazeflow_policy::train::TrainParams;
use gazeflow_policy::{MarkSource, Policy, PolicyConfig};
use results::BudgetCell;
use scale::{Agent, BudgetScale};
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
    let scale = BudgetScale::named(&args.scale)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("experiments/budget-{}", scale.name)));
    std::fs::create_dir_all(out.join("cells"))
        .with_context(|| format!("cannot create {}", out.display()))?;
    let cells = scale.cells();
    let todo: Vec<_> = cells
        .iter()
        .filter(|(s, b, a)| !cell_file(&out, a, *b, *s).exists())
        .take(args.cells.unwrap_or(usize::MAX))
        .collect();
    if !todo.is_empty() {
        let drives = out.join("drives");
        let train = record_drives(&scale.train_seeds, scale.frames, false, &drives)?;
        let val = record_drives(&scale.val_seeds, scale.frames, false, &drives)?;
        let data = read_data(&scale, &train, &val)?;
        for (seed, budget, agent) in todo {
            tracing::info!("== cell: {} at budget {budget}, seed {seed}", agent.name);
            let cell = run_cell(&scale, agent, *budget, *seed, &data, &out, &args.backend)?;
            let file = cell_file(&out, agent, *budget, *seed);
            super::write_json(&file, &cell)?;
            tracing::info!("   {}", file.display());
        }
    }
    let done: Vec<BudgetCell> = super::load_json(&out.join("cells"))?;
    println!("{}", results::write(&out, &scale, &done)?);
    super::say_remaining(done.len(), cells.len());
    Ok(0)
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
    let run_dir = out
        .join("runs")
        .join(format!("{}-b{budget:.2}-seed{seed}", agent.id));
    let spec = RunSpec {
        preset: scale.preset.into(),
        params: TrainParams {
            epochs,
            batch: scale.batch,
            seed,
            ..TrainParams::default()
        },
        backend: backend.into(),
        resume: gazeflow_learn::run::RunFolder::new(&run_dir).can_resume(),
        stop_after: None,
        out: run_dir.clone(),
        output: Some(data.output),
        init: None,
    };
    let mut cfg = config(&spec, agent.marks)?;
    if let (Some(r), false) = (agent.radius, spec.resume) {
        cfg.mark_style.radius = r;
    }
    let subset = budget_subset(data.pool.len(), budget, seed);
    let seen = |e: &Example| {
        if agent.blank_frame {
            blank(e)
        } else {
            e.clone()
        }
    };
    let sets = Sets {
        train: subset.iter().map(|&i| seen(&data.pool[i])).collect(),
        available: data.pool.len(),
        val: data.val.iter().map(seen).collect(),
        predictor_hash: None,
        train_stats: Vec::new(),
        val_stats: Vec::new(),
    };
    let setup = Setup {
        preset: scale.preset.into(),
        marks: agent.marks.name().into(),
        budget,
        examples: sets.train.len(),
        available: sets.available,
        epochs,
        batch: scale.batch,
        lr: spec.params.lr,
        seed,
        every: scale.every,
        backend: backend.into(),
        ..Setup::default()
    };
    let report = run(&spec, cfg, &sets, setup)?;
    // An agent trained on blank frames would see the camera's in closed loop: not driven.
    let drive = if agent.blank_frame {
        None
    } else {
        let device = gazeflow_nn::backend::device(backend)?;
        let policy = Policy::load(
            &gazeflow_learn::run::RunFolder::new(&run_dir).last(),
            &device,
        )?;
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
        Some(total(&drives))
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

/// The example with its frame a uniform grey and its marks kept.
fn blank(e: &Example) -> Example {
    Example {
        rgb: vec![128; e.rgb.len()],
        ..e.clone()
    }
}
