//! The experiment's cells (one model, one seed: its scores at every brightness) and what is
//! made of them: `results.json` (mean, standard deviation and count per model and
//! brightness), `results.md` (the table) and `figure.png` (the paper's figure: models on the x
//! axis, mAP@.5:.95 on the y axis, one series per brightness, error bars of one standard
//! deviation over the seeds).

use super::scale::{Scale, BRIGHTNESS, VARIANTS};
use crate::commands::detector::eval::Scored;
use anyhow::{Context, Result};
use gazeflow_plot::{save_grouped_png, Grouped, GroupedSeries};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One trained and evaluated model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Cell {
    /// The variant's id.
    pub variant: String,
    /// Its training seed.
    pub seed: u64,
    /// The scale it ran at.
    pub scale: String,
    /// The attention model of predicted maps.
    pub attention_model: Option<String>,
    /// Its hash (`gazeflow_learn::attention_maps::model_hash`): a cell made with another
    /// attention model than the current one is set aside and run again.
    #[serde(default)]
    pub attention_hash: Option<String>,
    /// Seconds it took (training and evaluation).
    pub seconds: f64,
    /// Its score at each brightness.
    pub scores: Vec<Scored>,
}

/// Mean, standard deviation (over seeds, n - 1) and count.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one value).
    pub std: f64,
    /// Values.
    pub n: usize,
}

impl Stat {
    /// The statistics of `v`; none when it is empty.
    pub fn of(v: &[f64]) -> Option<Self> {
        if v.is_empty() {
            return None;
        }
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        Some(Self {
            mean,
            std: var.sqrt(),
            n,
        })
    }
}

/// One row of the results: a model at a brightness.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// The variant's name.
    pub model: String,
    /// The factor.
    pub brightness: f32,
    /// mAP@.5:.95 over the seeds.
    pub map50_95: Stat,
    /// mAP@.5 over the seeds.
    pub map50: Stat,
}

/// Every cell file in `dir`.
pub fn load_cells(dir: &Path) -> Result<Vec<Cell>> {
    load_json(dir)
}

/// Every `*.json` file in `dir`, in name order, as `T` (the cells of any experiment).
pub fn load_json<T: serde::de::DeserializeOwned>(dir: &Path) -> Result<Vec<T>> {
    let mut cells = Vec::new();
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
    let mut paths: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    for p in paths {
        let text = std::fs::read_to_string(&p)?;
        let cell: T =
            serde_json::from_str(&text).with_context(|| format!("{}: not a cell", p.display()))?;
        cells.push(cell);
    }
    Ok(cells)
}

fn rows(cells: &[Cell]) -> Vec<Row> {
    let mut rows = Vec::new();
    for v in VARIANTS {
        for b in BRIGHTNESS {
            let pick = |f: &dyn Fn(&Scored) -> f64| -> Vec<f64> {
                cells
                    .iter()
                    .filter(|c| c.variant == v.id)
                    .flat_map(|c| c.scores.iter().filter(|s| s.brightness == b).map(f))
                    .collect()
            };
            let (Some(map50_95), Some(map50)) = (
                Stat::of(&pick(&|s| s.map.map50_95)),
                Stat::of(&pick(&|s| s.map.map50)),
            ) else {
                continue;
            };
            rows.push(Row {
                model: v.name.into(),
                brightness: b,
                map50_95,
                map50,
            });
        }
    }
    rows
}

fn markdown(scale: &Scale, rows: &[Row], cells: usize) -> String {
    let mut t = format!(
        "Brightness experiment, scale `{}`: {} cells; mAP@.5:.95 (mean ± std over seeds, n = seeds)\n\n| model |",
        scale.name, cells
    );
    for b in BRIGHTNESS {
        t += &format!(" {:.0}% |", b * 100.0);
    }
    t += "\n|---|";
    t += &"---|".repeat(BRIGHTNESS.len());
    t += "\n";
    for v in VARIANTS {
        t += &format!("| {} |", v.name);
        for b in BRIGHTNESS {
            match rows.iter().find(|r| r.model == v.name && r.brightness == b) {
                Some(r) => {
                    t += &format!(
                        " {:.3} ± {:.3} (n={}) |",
                        r.map50_95.mean, r.map50_95.std, r.map50_95.n
                    )
                }
                None => t += " – |",
            }
        }
        t += "\n";
    }
    t
}

/// The attention models behind the cells' predicted maps, as a line under the table.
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

/// Writes `results.json`, `results.md` and `figure.png` into `out`; returns the table.
pub fn write(out: &Path, scale: &Scale, cells: &[Cell]) -> Result<String> {
    let rows = rows(cells);
    let json = serde_json::json!({
        "scale": scale.name,
        "cells": cells.len(),
        "rows": rows,
    });
    std::fs::write(
        out.join("results.json"),
        serde_json::to_string_pretty(&json)?,
    )
    .with_context(|| format!("cannot write {}", out.join("results.json").display()))?;
    let mut md = markdown(scale, &rows, cells.len());
    md += &attention_models(cells);
    std::fs::write(out.join("results.md"), &md)
        .with_context(|| format!("cannot write {}", out.join("results.md").display()))?;
    let fig = Grouped {
        title: format!("Detection under brightness changes (scale {})", scale.name),
        y_label: "mAP@.5:.95 (held-out drives)".into(),
        categories: VARIANTS.iter().map(|v| v.name.to_string()).collect(),
        series: BRIGHTNESS
            .iter()
            .map(|&b| GroupedSeries {
                name: format!("brightness {:.0}%", b * 100.0),
                values: VARIANTS
                    .iter()
                    .map(|v| {
                        rows.iter()
                            .find(|r| r.model == v.name && r.brightness == b)
                            .map(|r| (r.map50_95.mean, r.map50_95.std))
                    })
                    .collect(),
            })
            .collect(),
    };
    save_grouped_png(&fig, (960, 560), &out.join("figure.png"))?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_are_the_sample_mean_and_deviation() {
        let s = Stat::of(&[0.2, 0.4, 0.6]).expect("stat");
        assert!((s.mean - 0.4).abs() < 1e-12 && (s.std - 0.2).abs() < 1e-12 && s.n == 3);
        assert_eq!(Stat::of(&[0.5]).map(|s| s.std), Some(0.0));
        assert!(Stat::of(&[]).is_none());
    }
}
