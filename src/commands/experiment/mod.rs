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
    // Seed-major, so that a partly run experiment already compares every model.
    let cells: Vec<(Variant, u64)> = scale
        .seeds
        .iter()
        .flat_map(|&s| VARIANTS.iter().map(move |v| (*v, s)))
        .collect();
    let mut ran = 0usize;
    for (i, (variant, seed)) in cells.iter().enumerate() {
        let file = out
            .join("cells")
            .join(format!("{}-seed{seed}.json", variant.id));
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
        let cell = run_cell(&scale, variant, *seed, &train, &val, &out, args)?;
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

/// Trains (or finishes training) one cell's model and evaluates it at every brightness.
fn run_cell(
    scale: &Scale,
    variant: &Variant,
    seed: u64,
    train: &[PathBuf],
    val: &[PathBuf],
    out: &Path,
    args: &ExperimentBrightnessArgs,
) -> Result<Cell> {
    let run = out.join("runs").join(format!("{}-seed{seed}", variant.id));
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
        attention_model: variant
            .attention
            .eq("predicted")
            .then(|| args.attention_model.display().to_string()),
        seconds: started.elapsed().as_secs_f64(),
        scores,
    })
}
