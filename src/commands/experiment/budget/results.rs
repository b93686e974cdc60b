//! The budget experiment's cells (one agent, one budget, one seed) and what is made of them:
//! `results.json` and `results.md` (each measure over the seeds with its 95 % t interval; the
//! steering and speed errors apart as well as combined; Agent+Att − Agent−Att paired by seed,
//! since both agents of a seed train on the same subset in the same order), `figure.png` (the
//! paper's figure: budget on the x axis, the held-out MSE of the last epochs on the y axis, one
//! series per agent), `figure-outputs.png` (the paired differences per output) and
//! `figure-drive.png` (metres driven in closed loop before the first off-track event).

use super::scale::{Agent, BudgetScale, AGENTS, BUDGETS};
use crate::commands::policy::report::Report;
use anyhow::{Context, Result};
use gazeflow_learn::policy_drive::DriveResult;
use gazeflow_plot::{save_grouped_png, Grouped, GroupedSeries};
use gazeflow_stats::{paired, Summary};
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

/// A number a cell gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// Held-out MSE of the last epochs, both outputs in training units (the paper's).
    Mse,
    /// Its steering part, rad².
    SteeringMse,
    /// Its speed part, (m/s)².
    SpeedMse,
    /// Closed loop: metres before the first off-track event.
    BeforeOffTrackM,
    /// Closed loop: metres along the centre line.
    ProgressM,
}

impl Measure {
    /// Every measure, in the tables' order.
    pub const ALL: [Measure; 5] = [
        Self::Mse,
        Self::SteeringMse,
        Self::SpeedMse,
        Self::BeforeOffTrackM,
        Self::ProgressM,
    ];

    /// Its name in the tables.
    pub fn label(self) -> &'static str {
        match self {
            Self::Mse => "MSE (both outputs)",
            Self::SteeringMse => "steering MSE (rad²)",
            Self::SpeedMse => "speed MSE ((m/s)²)",
            Self::BeforeOffTrackM => "metres before off-track",
            Self::ProgressM => "metres along the centre line",
        }
    }

    fn of(self, c: &BudgetCell) -> f64 {
        match self {
            Self::Mse => c.mse_last_k,
            Self::SteeringMse => c.steering_mse_last_k,
            Self::SpeedMse => c.speed_mse_last_k,
            Self::BeforeOffTrackM => c.drive.progress_before_off_track_m,
            Self::ProgressM => c.drive.progress_m,
        }
    }

    /// Decimals in the tables.
    fn digits(self) -> usize {
        match self {
            Self::BeforeOffTrackM | Self::ProgressM => 1,
            _ => 4,
        }
    }
}

/// One measure of an agent at a budget, over the seeds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// The agent's name.
    pub agent: String,
    /// The budget.
    pub budget: f64,
    /// What is measured.
    pub measure: Measure,
    /// Over the seeds.
    pub value: Summary,
}

/// Agent+Att − Agent−Att at a budget, paired by seed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Diff {
    /// The budget.
    pub budget: f64,
    /// What is measured.
    pub measure: Measure,
    /// The seeds' differences.
    pub diff: Summary,
    /// The same relative to Agent−Att's value of each seed, in per cent.
    pub relative_percent: Option<Summary>,
}

fn cells_of<'a>(cells: &'a [BudgetCell], agent: &Agent, b: f64) -> Vec<&'a BudgetCell> {
    let mut v: Vec<&BudgetCell> = cells
        .iter()
        .filter(|c| c.agent == agent.id && (c.budget - b).abs() < 1e-9)
        .collect();
    v.sort_by_key(|c| c.seed);
    v
}

fn rows(cells: &[BudgetCell]) -> Vec<Row> {
    let mut rows = Vec::new();
    for a in AGENTS {
        for b in BUDGETS {
            let mine = cells_of(cells, &a, b);
            for m in Measure::ALL {
                let v: Vec<f64> = mine.iter().map(|c| m.of(c)).collect();
                if let Some(value) = Summary::of(&v) {
                    rows.push(Row {
                        agent: a.name.into(),
                        budget: b,
                        measure: m,
                        value,
                    });
                }
            }
        }
    }
    rows
}

fn diffs(cells: &[BudgetCell]) -> Vec<Diff> {
    let [att, noatt] = AGENTS;
    let mut out = Vec::new();
    for b in BUDGETS {
        let with = cells_of(cells, &att, b);
        let without = cells_of(cells, &noatt, b);
        for m in Measure::ALL {
            let (mut x, mut y) = (Vec::new(), Vec::new());
            for c in &with {
                if let Some(d) = without.iter().find(|d| d.seed == c.seed) {
                    x.push(m.of(c));
                    y.push(m.of(d));
                }
            }
            let Some(diff) = paired(&x, &y) else {
                continue;
            };
            let rel: Vec<f64> = x.iter().zip(&y).map(|(p, q)| 100.0 * (p - q) / q).collect();
            out.push(Diff {
                budget: b,
                measure: m,
                diff,
                relative_percent: Summary::of(&rel),
            });
        }
    }
    out
}

fn markdown(scale: &BudgetScale, rows: &[Row], diffs: &[Diff], cells: usize) -> String {
    let mut t = format!(
        "Budget experiment, scale `{}`: {cells} cells. Held-out errors are the mean of the last {} epochs; closed-loop metres are summed over the drive tracks. Every value: mean over the seeds [95 % t interval] n = seeds.\n\n| agent | budget |",
        scale.name, scale.last_k
    );
    for m in Measure::ALL {
        t += &format!(" {} |", m.label());
    }
    t += &format!("\n|---|---|{}\n", "---|".repeat(Measure::ALL.len()));
    for a in AGENTS {
        for b in BUDGETS {
            let line: Vec<String> = Measure::ALL
                .iter()
                .map(|&m| {
                    rows.iter()
                        .find(|r| r.agent == a.name && r.budget == b && r.measure == m)
                        .map_or("–".into(), |r| {
                            format!("{} n={}", r.value.text(m.digits()), r.value.n)
                        })
                })
                .collect();
            if line.iter().all(|c| c == "–") {
                continue;
            }
            t += &format!("| {} | {b} | {} |\n", a.name, line.join(" | "));
        }
    }
    t += "\nAgent+Att − Agent−Att, paired by seed (`*`: the interval excludes 0; below it, the same relative to Agent−Att):\n\n| budget |";
    for m in Measure::ALL {
        t += &format!(" {} |", m.label());
    }
    t += &format!("\n|---|{}\n", "---|".repeat(Measure::ALL.len()));
    for b in BUDGETS {
        let line: Vec<String> = Measure::ALL
            .iter()
            .map(|&m| {
                diffs
                    .iter()
                    .find(|d| d.budget == b && d.measure == m)
                    .map_or("–".into(), |d| {
                        let star = if d.diff.sign() != 0 { " *" } else { "" };
                        let rel = d
                            .relative_percent
                            .map_or(String::new(), |r| format!("<br>{} %", r.text(1)));
                        format!("{} n={}{star}{rel}", d.diff.text(m.digits()), d.diff.n)
                    })
            })
            .collect();
        if line.iter().any(|c| c != "–") {
            t += &format!("| {b} | {} |\n", line.join(" | "));
        }
    }
    t
}

/// Budgets on the x axis, one series per agent, `m` with its 95 % interval.
fn figure(rows: &[Row], title: String, y: &str, m: Measure) -> Grouped {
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
                            .find(|r| r.agent == a.name && r.budget == b && r.measure == m)
                            .map(|r| (r.value.mean, r.value.half_width()))
                    })
                    .collect(),
            })
            .collect(),
    }
}

/// Budgets on the x axis, the relative paired difference of each error, with its interval.
fn outputs_figure(diffs: &[Diff], scale: &BudgetScale) -> Grouped {
    Grouped {
        title: format!(
            "Agent+Att − Agent−Att, paired by seed (scale {})",
            scale.name
        ),
        y_label: "difference relative to Agent−Att (%), 95 % interval".into(),
        categories: BUDGETS.iter().map(|b| format!("{b}")).collect(),
        series: [Measure::Mse, Measure::SteeringMse, Measure::SpeedMse]
            .iter()
            .map(|&m| GroupedSeries {
                name: m.label().into(),
                values: BUDGETS
                    .iter()
                    .map(|&b| {
                        let d = diffs.iter().find(|d| d.budget == b && d.measure == m)?;
                        d.relative_percent.map(|r| (r.mean, r.half_width()))
                    })
                    .collect(),
            })
            .collect(),
    }
}

/// Writes `results.json`, `results.md` and the figures; the table.
pub fn write(out: &Path, scale: &BudgetScale, cells: &[BudgetCell]) -> Result<String> {
    let rows = rows(cells);
    let diffs = diffs(cells);
    let json = serde_json::json!({"scale": scale.name, "cells": cells.len(), "rows": rows, "diffs": diffs});
    let path = out.join("results.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    let md = markdown(scale, &rows, &diffs, cells.len());
    let path = out.join("results.md");
    std::fs::write(&path, &md).with_context(|| format!("cannot write {}", path.display()))?;
    let mse = figure(
        &rows,
        format!("Imitation error by training budget (scale {})", scale.name),
        &format!("held-out MSE, last {} epochs, 95 % interval", scale.last_k),
        Measure::Mse,
    );
    save_grouped_png(&mse, (960, 560), &out.join("figure.png"))?;
    save_grouped_png(
        &outputs_figure(&diffs, scale),
        (960, 560),
        &out.join("figure-outputs.png"),
    )?;
    let drive = figure(
        &rows,
        format!("Closed loop by training budget (scale {})", scale.name),
        "metres before the first off-track event, 95 % interval",
        Measure::BeforeOffTrackM,
    );
    save_grouped_png(&drive, (960, 560), &out.join("figure-drive.png"))?;
    Ok(md)
}
