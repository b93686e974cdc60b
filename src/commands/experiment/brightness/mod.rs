//! `gazeflow experiment brightness`: the paper's first experiment on our own data. Detectors
//! (YOLOv7 and Att-YOLOv7, with and without Mosaic, and an oracle on the recorded gaze's maps)
//! train on the same drives with the same recipe, for several seeds and in up to two regimes
//! (the paper's augmentation, and one where every tested brightness lies outside training);
//! each is scored on test drives at six brightness factors. Every (regime, arm, seed) is a cell
//! of its own: its run folder resumes, and its result file is written when it is done, so a
//! restarted command goes on where it stopped and a cell's result can be committed as soon as
//! it exists. The tables and figures are made from whatever cells are done.

mod attention;
pub(super) mod cell;
mod curve;
mod results;
mod scale;
mod table;

use super::{load_json, record_drives, write_json};
use crate::cli::ExperimentBrightnessArgs;
use anyhow::{Context, Result};
use cell::Cell;
use gazeflow_learn::attention_maps::AttentionChannel;
use scale::{Regime, Scale};
use std::path::{Path, PathBuf};

/// One regime's drives.
pub struct Drives {
    /// Training drives.
    pub train: Vec<PathBuf>,
    /// Scored after every epoch.
    pub val: Vec<PathBuf>,
    /// Scored at each brightness.
    pub test: Vec<PathBuf>,
}

/// What every cell of one command shares.
pub struct Plan<'a> {
    scale: &'a Scale,
    out: &'a Path,
    args: &'a ExperimentBrightnessArgs,
    attention_hash: &'a str,
    drives: Vec<(Regime, Drives)>,
}

impl Plan<'_> {
    /// `regime`'s drives (every regime of the scale has them).
    fn drives(&self, regime: Regime) -> &Drives {
        &self
            .drives
            .iter()
            .find(|(r, _)| *r == regime)
            .unwrap_or(&self.drives[0])
            .1
    }
}

/// The drives of `regime`, recorded into `OUT/drives` (`OUT/drives-ood` with one lighting)
/// unless already there.
fn drives(scale: &Scale, out: &Path, regime: Regime) -> Result<Drives> {
    let dir = match regime {
        Regime::Paper => out.join("drives"),
        Regime::Ood => out.join("drives-ood"),
    };
    let rec = |seeds: &[u64]| record_drives(seeds, scale.frames, regime.fixed_lighting(), &dir);
    Ok(Drives {
        train: rec(&scale.train_seeds)?,
        val: rec(&scale.val_seeds)?,
        test: rec(&scale.test_seeds)?,
    })
}

/// Runs the command; exit code 0 (also while cells remain: the output says how many).
pub fn main(args: &ExperimentBrightnessArgs) -> Result<i32> {
    let scale = Scale::named(args.scale.name())?;
    let only = args.regime;
    if let Some(r) = only.filter(|r| !scale.regimes.contains(r)) {
        anyhow::bail!("the {} scale has no {} regime", scale.name, r.name());
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("experiments/brightness-{}", scale.name)));
    std::fs::create_dir_all(out.join("cells"))
        .with_context(|| format!("cannot create {}", out.display()))?;
    let attention_hash = gazeflow_learn::attention_maps::model_hash(&args.attention_model)
        .with_context(|| format!("the attention model {}", args.attention_model.display()))?;
    let cells = scale.cells();
    let cell_file =
        |r: Regime, v: &scale::Variant, seed: u64| out.join("cells").join(r.cell_name(v, seed));
    // Every stale cell first, so that no table mixes two attention models.
    for (regime, variant, seed) in &cells {
        let file = cell_file(*regime, variant, *seed);
        if !file.exists() || variant.attention != AttentionChannel::Predicted {
            continue;
        }
        let cell = read_cell(&file)?;
        if cell.attention_hash.as_deref() != Some(attention_hash.as_str()) {
            set_aside(&out, &file, &cell)?;
        }
    }
    let drives = scale
        .regimes
        .iter()
        .map(|&r| Ok((r, drives(&scale, &out, r)?)))
        .collect::<Result<Vec<_>>>()?;
    let plan = Plan {
        scale: &scale,
        out: &out,
        args,
        attention_hash: &attention_hash,
        drives,
    };
    let mut ran = 0usize;
    for (i, (regime, variant, seed)) in cells.iter().enumerate() {
        let file = cell_file(*regime, variant, *seed);
        if file.exists() || only.is_some_and(|r| r != *regime) {
            continue;
        }
        if args.cells.is_some_and(|n| ran >= n) {
            break;
        }
        // A curve run is as long as a cell: it counts as one, so `--cells 1` ends (and
        // `scripts/run-cells.sh` commits) once it is done.
        let had_curve = curve::done(&plan, *regime);
        let (epochs, _) = curve::epochs(&plan, *regime)?;
        if !had_curve {
            ran += 1;
            if args.cells.is_some_and(|n| ran >= n) {
                break;
            }
        }
        tracing::info!(
            "== cell {}/{}: {} (attention {}, Mosaic {}), regime {}, seed {seed}, {epochs} epochs",
            i + 1,
            cells.len(),
            variant.name,
            variant.attention.name(),
            if variant.mosaic { "on" } else { "off" },
            regime.name()
        );
        let cell = cell::run(&plan, *regime, variant, *seed, epochs)?;
        write_json(&file, &cell)?;
        tracing::info!("   {}", file.display());
        ran += 1;
    }
    let done: Vec<Cell> = load_json(&out.join("cells"))?;
    println!("{}", write(&plan, &done)?);
    super::say_remaining(done.len(), cells.len());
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
    let done: Vec<Cell> = load_json(&cells)?;
    let (rows, diffs) = (results::rows(&scale, &done), results::diffs(&scale, &done));
    let md = table::markdown(&scale, &rows, &diffs, done.len(), &[]);
    std::fs::write(dir.join("results.md"), md)
        .with_context(|| format!("cannot write {}", dir.join("results.md").display()))
}

/// Writes `results.json`, `results.md` and the figures into the experiment folder; returns
/// the table.
fn write(plan: &Plan, cells: &[Cell]) -> Result<String> {
    let scale = plan.scale;
    let (rows, diffs) = (results::rows(scale, cells), results::diffs(scale, cells));
    let mut curves = Vec::new();
    let mut maps = Vec::new();
    for &r in &scale.regimes {
        let curve_file = plan.out.join(format!("curve-{}.json", r.name()));
        let curve: Option<curve::Curve> = std::fs::read_to_string(&curve_file)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        curves.push(curve);
        // The maps are scored once the regime has a cell, so an empty experiment stays quick.
        let any = cells.iter().any(|c| c.regime == r.name());
        maps.push(if any {
            Some(attention::scores(plan, r)?)
        } else {
            None
        });
    }
    let sections: Vec<table::Section> = scale
        .regimes
        .iter()
        .zip(curves.iter().zip(&maps))
        .map(|(&regime, (c, a))| table::Section {
            regime,
            curve: c.as_ref(),
            attention: a.as_ref(),
        })
        .collect();
    let json = serde_json::json!({
        "scale": scale.name,
        "cells": cells.len(),
        "test_seeds": scale.test_seeds,
        "rows": rows,
        "diffs": diffs,
        "curves": curves,
        "attention": maps,
    });
    write_json(&plan.out.join("results.json"), &json)?;
    let mut md = table::markdown(scale, &rows, &diffs, cells.len(), &sections);
    md += &attention_models(cells);
    std::fs::write(plan.out.join("results.md"), &md)
        .with_context(|| format!("cannot write {}", plan.out.join("results.md").display()))?;
    table::figures(plan.out, scale, &rows, &diffs)?;
    Ok(md)
}

/// The attention models behind the cells' predicted maps, as a line under the tables.
fn attention_models(cells: &[Cell]) -> String {
    let mut models: Vec<String> = cells
        .iter()
        .filter_map(|c| {
            let path = c.attention_model.as_deref()?;
            let hash = c.attention_hash.as_deref().unwrap_or("hash not recorded");
            Some(format!("`{path}` ({hash})"))
        })
        .collect();
    models.sort();
    models.dedup();
    if models.is_empty() {
        String::new()
    } else {
        format!("\nPredicted maps by {}.\n", models.join(", "))
    }
}
