//! The budget experiment's cells (one agent, one budget, one seed) and what is made of them:
//! `results.json`, `results.md` (mean ± standard deviation over seeds), `figure.png` (the
//! paper's figure: budget on the x axis, the held-out MSE of the last epochs on the y axis, one
//! series per agent) and `figure-drive.png` (metres driven in closed loop before the first
//! off-track event).

use super::scale::{Agent, BudgetScale, AGENTS, BUDGETS};
use crate::commands::experiment::results::Stat;
use crate::commands::policy::report::Report;
use anyhow::{Context, Result};
use gazeflow_learn::policy_drive::DriveResult;
use gazeflow_plot::{save_grouped_png, Grouped, GroupedSeries};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One trained and driven agent.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BudgetCell {
    /// The agent's id.
    pub agent: String,
    /// Fraction of the training set.
    pub budget: f64,
    /// Training seed.
    pub seed: u64,
    /// The scale it ran at.
    pub scale: String,
    /// Training examples it saw.
    pub examples: usize,
    /// Epochs trained.
    pub epochs: usize,
    /// Epochs the MSE is averaged over.
    pub last_k: usize,
    /// Mean held-out MSE (training units, both outputs) of the last `last_k` epochs.
    pub mse_last_k: f64,
    /// Its standard deviation over those epochs.
    pub mse_last_k_sd: f64,
    /// Mean held-out steering MSE of the last epochs, rad².
    pub steering_mse_last_k: f64,
    /// Mean held-out speed MSE of the last epochs, (m/s)².
    pub speed_mse_last_k: f64,
    /// The closed-loop drives of the last epoch's weights, summed over the drive seeds.
    pub drive: DriveResult,
    /// Seconds (training and drives).
    pub seconds: f64,
}

impl BudgetCell {
    /// The cell of a finished run.
    pub fn new(
        agent: &Agent,
        budget: f64,
        seed: u64,
        scale: &BudgetScale,
        report: &Report,
        drive: DriveResult,
        seconds: f64,
    ) -> Self {
        let tail: Vec<_> = report.epochs.iter().rev().take(scale.last_k).collect();
        let mean = |f: &dyn Fn(&crate::commands::policy::report::EpochRow) -> f64| {
            tail.iter().map(|e| f(e)).sum::<f64>() / tail.len().max(1) as f64
        };
        let (mse, sd) = report.last_epochs_mse(scale.last_k).unwrap_or_default();
        Self {
            agent: agent.id.into(),
            budget,
            seed,
            scale: scale.name.into(),
            examples: report.setup.examples,
            epochs: report.epochs.len(),
            last_k: tail.len(),
            mse_last_k: mse,
            mse_last_k_sd: sd,
            steering_mse_last_k: mean(&|e| e.val.steering_mse),
            speed_mse_last_k: mean(&|e| e.val.speed_mse),
            drive,
            seconds,
        }
    }
}

/// One row: an agent at a budget, over the seeds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// The agent's name.
    pub agent: String,
    /// The budget.
    pub budget: f64,
    /// Held-out MSE of the last epochs.
    pub mse: Stat,
    /// Closed loop: metres before the first off-track event.
    pub before_off_track_m: Stat,
    /// Closed loop: metres along the centre line.
    pub progress_m: Stat,
    /// Closed loop: off-track events, summed over seeds and drives.
    pub off_track_events: u32,
}

fn rows(cells: &[BudgetCell]) -> Vec<Row> {
    let mut rows = Vec::new();
    for a in AGENTS {
        for b in BUDGETS {
            let mine: Vec<&BudgetCell> = cells
                .iter()
                .filter(|c| c.agent == a.id && (c.budget - b).abs() < 1e-9)
                .collect();
            let pick = |f: &dyn Fn(&BudgetCell) -> f64| -> Vec<f64> {
                mine.iter().map(|c| f(c)).collect()
            };
            let (Some(mse), Some(before), Some(progress)) = (
                Stat::of(&pick(&|c| c.mse_last_k)),
                Stat::of(&pick(&|c| c.drive.progress_before_off_track_m)),
                Stat::of(&pick(&|c| c.drive.progress_m)),
            ) else {
                continue;
            };
            rows.push(Row {
                agent: a.name.into(),
                budget: b,
                mse,
                before_off_track_m: before,
                progress_m: progress,
                off_track_events: mine.iter().map(|c| c.drive.off_track_events).sum(),
            });
        }
    }
    rows
}

fn markdown(scale: &BudgetScale, rows: &[Row], cells: usize) -> String {
    let mut t = format!(
        "Budget experiment, scale `{}`: {cells} cells; held-out MSE of the last {} epochs and closed-loop metres before the first off-track event (mean ± std over seeds, n = seeds)\n\n| agent | budget | MSE | before off-track (m) | along centre line (m) | off-track events |\n|---|---|---|---|---|---|\n",
        scale.name, scale.last_k
    );
    for r in rows {
        t += &format!(
            "| {} | {} | {:.4} ± {:.4} (n={}) | {:.1} ± {:.1} | {:.1} ± {:.1} | {} |\n",
            r.agent,
            r.budget,
            r.mse.mean,
            r.mse.std,
            r.mse.n,
            r.before_off_track_m.mean,
            r.before_off_track_m.std,
            r.progress_m.mean,
            r.progress_m.std,
            r.off_track_events
        );
    }
    t
}

fn figure(rows: &[Row], title: String, y: &str, f: &dyn Fn(&Row) -> Stat) -> Grouped {
    Grouped {
        title,
        y_label: y.into(),
        categories: BUDGETS.iter().map(|b| format!("{b}")).collect(),
        series: AGENTS
            .iter()
            .map(|a| GroupedSeries {
                name: a.name.into(),
                values: BUDGETS
                    .iter()
                    .map(|&b| {
                        rows.iter()
                            .find(|r| r.agent == a.name && r.budget == b)
                            .map(|r| (f(r).mean, f(r).std))
                    })
                    .collect(),
            })
            .collect(),
    }
}

/// Writes `results.json`, `results.md`, `figure.png` and `figure-drive.png`; the table.
pub fn write(out: &Path, scale: &BudgetScale, cells: &[BudgetCell]) -> Result<String> {
    let rows = rows(cells);
    let json = serde_json::json!({"scale": scale.name, "cells": cells.len(), "rows": rows});
    let path = out.join("results.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    let md = markdown(scale, &rows, cells.len());
    let path = out.join("results.md");
    std::fs::write(&path, &md).with_context(|| format!("cannot write {}", path.display()))?;
    let mse = figure(
        &rows,
        format!("Imitation error by training budget (scale {})", scale.name),
        &format!("held-out MSE, last {} epochs", scale.last_k),
        &|r| r.mse,
    );
    save_grouped_png(&mse, (960, 560), &out.join("figure.png"))?;
    let drive = figure(
        &rows,
        format!("Closed loop by training budget (scale {})", scale.name),
        "metres before the first off-track event",
        &|r| r.before_off_track_m,
    );
    save_grouped_png(&drive, (960, 560), &out.join("figure-drive.png"))?;
    Ok(md)
}
