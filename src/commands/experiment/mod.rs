//! `gazeflow experiment brightness`: the paper's first experiment on our own data. Four
//! detectors (YOLOv7 and Att-YOLOv7, each with and without Mosaic) train on the same drives
//! with the same recipe, for several seeds; each is evaluated on held-out drives at six
//! brightness factors. Every (model, seed) is a cell of its own: its run folder resumes, and
//! its result file is written when it is done, so a restarted command goes on where it stopped
//! and a cell's result can be committed as soon as it exists. The table and the figure are
//! made from whatever cells are done.

pub mod budget;
mod results;
mod scale;

use crate::cli::{ExperimentBrightnessArgs, SimRecordArgs, TrainDetectorArgs};
use crate::commands::detector::eval::{evaluate, Evaluation, Scored};
use anyhow::{Context, Result};
use results::Cell;
use scale::{Scale, Variant, BRIGHTNESS, VARIANTS};
use std::path::{Path, PathBuf};

/// Runs the command; exit code 0 when every cell is done.
pub fn brightness(args: &ExperimentBrightnessArgs) -> Result<i32> {
    let scale = Scale::named(&args.scale)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("experiments/brightness-{}", scale.name)));
    std::fs::create_dir_all(out.join("cells"))
        .with_context(|| format!("cannot create {}", out.display()))?;
    let (train, val) = drives(&scale, &out.join("drives"))?;
    let attention_hash = gazeflow_learn::attention_maps::model_hash(&args.attention_model)
        .with_context(|| format!("the attention model {}", args.attention_model.display()))?;
    // Seed-major, so that a partly run experiment already compares every model.
    let cells: Vec<(Variant, u64)> = scale
        .seeds
        .iter()
        .flat_map(|&s| VARIANTS.iter().map(move |v| (*v, s)))
        .collect();
    let cell_file = |variant: &Variant, seed: u64| {
        out.join("cells")
            .join(format!("{}-seed{seed}.json", variant.id))
    };
    // Every stale cell first, so that no table mixes two attention models.
    for (variant, seed) in &cells {
        let file = cell_file(variant, *seed);
        if !file.exists() || variant.attention != "predicted" {
            continue;
        }
        let cell = read_cell(&file)?;
        if cell.attention_hash.as_deref() != Some(attention_hash.as_str()) {
            set_aside(&out, &file, &cell)?;
        }
    }
    let plan = Plan {
        scale: &scale,
        train: &train,
        val: &val,
        out: &out,
        args,
        attention_hash: &attention_hash,
    };
    let mut ran = 0usize;
    for (i, (variant, seed)) in cells.iter().enumerate() {
        let file = cell_file(variant, *seed);
        if file.exists() {
            continue;
        }
        if args.cells.is_some_and(|n| ran >= n) {
            break;
        }
        tracing::info!(
            "== cell {}/{}: {} (attention {}, Mosaic {}), seed {seed}",
            i + 1,
            cells.len(),
            variant.name,
            variant.attention,
            if variant.mosaic { "on" } else { "off" }
        );
        let cell = run_cell(&plan, variant, *seed)?;
        let text = serde_json::to_string_pretty(&cell)?;
        std::fs::write(&file, text).with_context(|| format!("cannot write {}", file.display()))?;
        tracing::info!("   {}", file.display());
        ran += 1;
    }
    let done = results::load_cells(&out.join("cells"))?;
    let summary = results::write(&out, &scale, &done)?;
    println!("{summary}");
    let all_done = done.len() == cells.len();
    if !all_done {
        println!(
            "{} of {} cells done; run the same command again to go on",
            done.len(),
            cells.len()
        );
    }
    Ok(0)
}

/// A done cell's result file.
fn read_cell(file: &Path) -> Result<Cell> {
    serde_json::from_str(&std::fs::read_to_string(file)?)
        .with_context(|| format!("{}: not a cell", file.display()))
}

/// Moves a stale cell (its predicted maps came from another attention model than the current
/// one) to `OUT/superseded/attention-HASH/cells/`, kept with a table of its own so the earlier
/// model's results stay comparable, to be run again with the current model.
fn set_aside(out: &Path, file: &Path, cell: &Cell) -> Result<()> {
    let old = cell.attention_hash.as_deref().unwrap_or("unknown");
    let dir = out.join("superseded").join(format!("attention-{old}"));
    let cells = dir.join("cells");
    std::fs::create_dir_all(&cells)
        .with_context(|| format!("cannot create {}", cells.display()))?;
    let name = file.file_name().context("a cell file has a name")?;
    std::fs::rename(file, cells.join(name))
        .with_context(|| format!("cannot move {} to {}", file.display(), cells.display()))?;
    tracing::warn!(
        "{}: made with another attention model ({old}); set aside in {}, running it again",
        file.display(),
        dir.display()
    );
    let scale = Scale::named(&cell.scale)?;
    results::write(&dir, &scale, &results::load_cells(&cells)?)?;
    Ok(())
}

/// The scale's training and held-out drives, recorded into `dir` unless already there.
fn drives(scale: &Scale, dir: &Path) -> Result<(Vec<PathBuf>, Vec<PathBuf>)> {
    record_drives(&scale.train_seeds, &scale.val_seeds, scale.frames, dir)
}

/// Simulated drives of `frames` frames for the training and held-out seeds, recorded into
/// `dir` unless already there (every machine records the same files from the same seeds).
pub fn record_drives(
    train_seeds: &[u64],
    val_seeds: &[u64],
    frames: u64,
    dir: &Path,
) -> Result<(Vec<PathBuf>, Vec<PathBuf>)> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let record = |seed: u64| -> Result<PathBuf> {
        let path = dir.join(format!("drive-{seed}.mcap"));
        if path.exists() {
            return Ok(path);
        }
        let tmp = dir.join(format!("drive-{seed}.mcap.partial"));
        let args = SimRecordArgs {
            out: tmp.clone(),
            frames,
            seed,
            compression: "zstd".into(),
            no_scene: true,
            boxes: 5,
            cars: 2,
            // A fixed clock: the same seed gives the same file on every machine.
            epoch_ns: Some(1_700_000_000_000_000_000),
            node: "camera".into(),
        };
        tracing::info!("recording {} ({frames} frames)", path.display());
        crate::drive::write_drive(&args)?;
        std::fs::rename(&tmp, &path).with_context(|| format!("cannot rename {}", tmp.display()))?;
        Ok(path)
    };
    let train = train_seeds
        .iter()
        .map(|&s| record(s))
        .collect::<Result<_>>()?;
    let val = val_seeds
        .iter()
        .map(|&s| record(s))
        .collect::<Result<_>>()?;
    Ok((train, val))
}

/// What every cell of one command shares.
struct Plan<'a> {
    scale: &'a Scale,
    train: &'a [PathBuf],
    val: &'a [PathBuf],
    out: &'a Path,
    args: &'a ExperimentBrightnessArgs,
    attention_hash: &'a str,
}

/// Trains (or finishes training) one cell's model and evaluates it at every brightness.
fn run_cell(plan: &Plan, variant: &Variant, seed: u64) -> Result<Cell> {
    let Plan {
        scale,
        train,
        val,
        out,
        args,
        attention_hash,
    } = plan;
    let predicted = variant.attention == "predicted";
    // A run with predicted maps resumes only with the same attention model's maps.
    let run = out.join("runs").join(if predicted {
        format!("{}-seed{seed}-attention-{attention_hash}", variant.id)
    } else {
        format!("{}-seed{seed}", variant.id)
    });
    let started = std::time::Instant::now();
    let t = TrainDetectorArgs {
        recordings: train.to_vec(),
        val: val.to_vec(),
        every: scale.every,
        preset: scale.preset.into(),
        attention: variant.attention.into(),
        attention_model: args.attention_model.clone(),
        no_mosaic: !variant.mosaic,
        epochs: scale.epochs,
        batch: scale.batch,
        lr: 1e-2,
        weight_decay: 5e-4,
        warmup_epochs: scale.warmup_epochs,
        seed,
        backend: args.backend.clone(),
        out: run.clone(),
        resume: run.join("progress.json").exists(),
    };
    crate::commands::detector::train::main(&t)?;
    // The last epoch's averaged weights: choosing an epoch on the held-out drives would tune
    // the model to the very frames it is scored on.
    let model = run.join("last.bpk");
    let e = Evaluation {
        model: &model,
        data: val,
        brightness: &BRIGHTNESS,
        attention: None,
        attention_model: &args.attention_model,
        every: scale.every,
        backend: &args.backend,
    };
    let scores: Vec<Scored> = evaluate(&e, |s| {
        tracing::info!(
            "   brightness {:>4.0}%: mAP@.5:.95 {:.3}, mAP@.5 {:.3}",
            s.brightness * 100.0,
            s.map.map50_95,
            s.map.map50
        )
    })?;
    Ok(Cell {
        variant: variant.id.into(),
        seed,
        scale: scale.name.into(),
        attention_model: predicted.then(|| args.attention_model.display().to_string()),
        attention_hash: predicted.then(|| attention_hash.to_string()),
        seconds: started.elapsed().as_secs_f64(),
        scores,
    })
}
