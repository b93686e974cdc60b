//! The budget experiment's cells (one agent, one budget, one seed) and what is made of them:
//! `results.json` and `results.md` (each measure over the seeds with its 95 % t interval; the
//! steering and speed errors apart as well as combined; Agent+Att − Agent−Att paired by seed,
//! since both agents of a seed train on the same subset in the same order), `figure.png` (the
//! paper's figure: budget on the x axis, the held-out MSE of the last epochs on the y axis, one
//! series per agent), `figure-outputs.png` (the paired differences per output) and
//! `figure-drive.png` (metres driven in closed loop before the first off-track event).

use super::scale::{Agent, BudgetScale, BUDGETS, PAIRS};
use anyhow::{Context, Result};
use gazeflow_learn::policy_drive::DriveResult;
use gazeflow_learn::policy_report::{LastEpochs, Report};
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
    /// The closed-loop drives of the last epoch's weights, summed over the drive seeds (none
    /// for an agent that cannot drive: the marks-only control).
    pub drive: Option<DriveResult>,
    /// Seconds (training and drives).
    pub seconds: f64,
}

impl BudgetCell {
    /// The cell of a finished run.
    pub fn new(
        (agent, budget, seed): (&Agent, f64, u64),
        scale: &BudgetScale,
        last_k: usize,
        report: &Report,
        drive: Option<DriveResult>,
        seconds: f64,
    ) -> Self {
        let tail: Vec<_> = report.epochs.iter().rev().take(last_k).collect();
        let mean = |f: &dyn Fn(&gazeflow_learn::policy_report::EpochRow) -> f64| {
            tail.iter().map(|e| f(e)).sum::<f64>() / tail.len().max(1) as f64
        };
        let (mse, sd) = report.last_epochs_mse(last_k).unwrap_or_default();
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
    /// Closed loop: times the car left the track (these drives have no safety driver).
    OffTrackEvents,
}

impl Measure {
    /// Every measure, in the tables' order.
    pub const ALL: [Measure; 6] = [
        Self::Mse,
        Self::SteeringMse,
        Self::SpeedMse,
        Self::BeforeOffTrackM,
        Self::ProgressM,
        Self::OffTrackEvents,
    ];

    /// Its name in the tables.
    pub fn label(self) -> &'static str {
        match self {
            Self::Mse => "MSE (both outputs)",
            Self::SteeringMse => "steering MSE (rad²)",
            Self::SpeedMse => "speed MSE ((m/s)²)",
            Self::BeforeOffTrackM => "metres before off-track",
            Self::ProgressM => "metres along the centre line",
            Self::OffTrackEvents => "off-track events",
        }
    }

    fn of(self, c: &BudgetCell) -> Option<f64> {
        match self {
            Self::Mse => Some(c.mse_last_k),
            Self::SteeringMse => Some(c.steering_mse_last_k),
            Self::SpeedMse => Some(c.speed_mse_last_k),
            Self::BeforeOffTrackM => c.drive.as_ref().map(|d| d.progress_before_off_track_m),
            Self::ProgressM => c.drive.as_ref().map(|d| d.progress_m),
            Self::OffTrackEvents => c.drive.as_ref().map(|d| d.off_track_events as f64),
        }
    }

    /// Decimals in the tables.
    fn digits(self) -> usize {
        match self {
            Self::BeforeOffTrackM | Self::ProgressM | Self::OffTrackEvents => 1,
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

/// An agent minus its baseline at a budget, paired by seed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Diff {
    /// The agent's name.
    pub arm: String,
    /// The baseline's name.
    pub baseline: String,
    /// The budget.
    pub budget: f64,
    /// What is measured.
    pub measure: Measure,
    /// The seeds' differences.
    pub diff: Summary,
    /// The same relative to the baseline's value of each seed, in per cent; none where the
    /// baseline is not above 0 in every seed.
    pub relative_percent: Option<Summary>,
}

fn cells_of<'a>(cells: &'a [BudgetCell], agent: &Agent, b: f64) -> Vec<&'a BudgetCell> {
    let mut v: Vec<&BudgetCell> = cells
        .iter()
        .filter(|c| c.agent == agent.id && super::scale::same_budget(c.budget, b))
        .collect();
    v.sort_by_key(|c| c.seed);
    v
}

fn rows(agents: &[Agent], cells: &[BudgetCell]) -> Vec<Row> {
    let mut rows = Vec::new();
    for a in agents {
        for b in BUDGETS {
            let mine = cells_of(cells, a, b);
            for m in Measure::ALL {
                let v: Vec<f64> = mine.iter().filter_map(|c| m.of(c)).collect();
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

/// `arm − baseline` in `m` at `b`, over the seeds both have.
fn diff(cells: &[BudgetCell], (arm, base): (Agent, Agent), b: f64, m: Measure) -> Option<Diff> {
    let with = cells_of(cells, &arm, b);
    let without = cells_of(cells, &base, b);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for c in &with {
        let Some(d) = without.iter().find(|d| d.seed == c.seed) else {
            continue;
        };
        if let (Some(p), Some(q)) = (m.of(c), m.of(d)) {
            x.push(p);
            y.push(q);
        }
    }
    let diff = paired(&x, &y)?;
    // A share of the baseline means something only where the baseline is above 0 in every
    // seed (distance along the centre line is negative for a car that drove backwards).
    let relative_percent = if y.iter().all(|&q| q > 0.0) {
        let rel: Vec<f64> = x.iter().zip(&y).map(|(p, q)| 100.0 * (p - q) / q).collect();
        Summary::of(&rel)
    } else {
        None
    };
    Some(Diff {
        arm: arm.name.into(),
        baseline: base.name.into(),
        budget: b,
        measure: m,
        diff,
        relative_percent,
    })
}

fn diffs(cells: &[BudgetCell]) -> Vec<Diff> {
    let mut out = Vec::new();
    for pair in PAIRS {
        for b in BUDGETS {
            out.extend(Measure::ALL.iter().filter_map(|&m| diff(cells, pair, b, m)));
        }
    }
    out
}

fn measure_header(first: &str) -> String {
    let mut t = format!("| {first} |");
    for m in Measure::ALL {
        t += &format!(" {} |", m.label());
    }
    t + &format!("\n|---|---|{}\n", "---|".repeat(Measure::ALL.len()))
}

fn value_text(s: &Summary, digits: usize) -> String {
    if s.ci95.is_some() {
        format!("{} n={}", s.text(digits), s.n)
    } else {
        s.text(digits)
    }
}

fn markdown(scale: &BudgetScale, rows: &[Row], diffs: &[Diff], cells: usize) -> String {
    let mut t = format!(
        "Budget experiment, scale `{}`: {cells} cells. Held-out errors are the mean of the last epochs ({}); closed-loop metres are summed over the drive tracks {:?}. Every value: mean over the seeds [95 % t interval] n = seeds.\n\n",
        scale.name,
        BUDGETS
            .iter()
            .map(|&b| {
                let (e, k) = scale.epochs(b);
                format!("{b}: last {k} of {e}")
            })
            .collect::<Vec<_>>()
            .join(", "),
        scale.drive_seeds
    );
    t += &measure_header("agent | budget");
    for a in scale.agents() {
        for b in BUDGETS {
            let line: Vec<String> = Measure::ALL
                .iter()
                .map(|&m| {
                    rows.iter()
                        .find(|r| r.agent == a.name && r.budget == b && r.measure == m)
                        .map_or("–".into(), |r| value_text(&r.value, m.digits()))
                })
                .collect();
            if line.iter().all(|c| c == "–") {
                continue;
            }
            t += &format!("| {} | {b} | {} |\n", a.name, line.join(" | "));
        }
    }
    t += "\nDifferences, paired by seed (`*`: the interval excludes 0; below it, the same relative to the baseline, where the baseline is above 0 in every seed):\n\n";
    t += &measure_header("agent − baseline | budget");
    for (arm, base) in PAIRS {
        for b in BUDGETS {
            let line: Vec<String> = Measure::ALL
                .iter()
                .map(|&m| {
                    diffs
                        .iter()
                        .find(|d| {
                            d.arm == arm.name
                                && d.baseline == base.name
                                && d.budget == b
                                && d.measure == m
                        })
                        .map_or("–".into(), |d| {
                            let star = if d.diff.sign() != 0 { " *" } else { "" };
                            let rel = d
                                .relative_percent
                                .map_or(String::new(), |r| format!("<br>{} %", r.text(1)));
                            format!("{}{star}{rel}", value_text(&d.diff, m.digits()))
                        })
                })
                .collect();
            if line.iter().any(|c| c != "–") {
                t += &format!(
                    "| {} − {} | {b} | {} |\n",
                    arm.name,
                    base.name,
                    line.join(" | ")
                );
            }
        }
    }
    t
}

/// Budgets on the x axis, one series per agent, `m` with its 95 % interval.
fn figure(agents: &[Agent], rows: &[Row], title: String, y: &str, m: Measure) -> Grouped {
    Grouped {
        title,
        y_label: y.into(),
        categories: BUDGETS.iter().map(|b| format!("{b}")).collect(),
        series: agents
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

/// Budgets on the x axis, Agent+Att's relative paired difference to Agent−Att in each error.
fn outputs_figure(diffs: &[Diff], scale: &BudgetScale) -> Grouped {
    let (arm, base) = PAIRS[0];
    Grouped {
        title: format!(
            "{} − {}, paired by seed (scale {})",
            arm.name, base.name, scale.name
        ),
        y_label: format!("difference relative to {} (%), 95 % interval", base.name),
        categories: BUDGETS.iter().map(|b| format!("{b}")).collect(),
        series: [Measure::Mse, Measure::SteeringMse, Measure::SpeedMse]
            .iter()
            .map(|&m| GroupedSeries {
                name: m.label().into(),
                values: BUDGETS
                    .iter()
                    .map(|&b| {
                        let d = diffs.iter().find(|d| {
                            d.arm == arm.name
                                && d.baseline == base.name
                                && d.budget == b
                                && d.measure == m
                        })?;
                        d.relative_percent.map(|r| (r.mean, r.half_width()))
                    })
                    .collect(),
            })
            .collect(),
    }
}

/// Writes `results.json`, `results.md` and the figures; the table.
pub fn write(out: &Path, scale: &BudgetScale, cells: &[BudgetCell]) -> Result<String> {
    let agents = scale.agents();
    let rows = rows(&agents, cells);
    let diffs = diffs(cells);
    let json = serde_json::json!({"scale": scale.name, "cells": cells.len(), "rows": rows, "diffs": diffs});
    crate::commands::experiment::write_json(&out.join("results.json"), &json)?;
    let md = markdown(scale, &rows, &diffs, cells.len());
    let path = out.join("results.md");
    std::fs::write(&path, &md).with_context(|| format!("cannot write {}", path.display()))?;
    let mse = figure(
        &agents,
        &rows,
        format!("Imitation error by training budget (scale {})", scale.name),
        "held-out MSE of the last epochs, 95 % interval",
        Measure::Mse,
    );
    save_grouped_png(&mse, (960, 560), &out.join("figure.png"))?;
    save_grouped_png(
        &outputs_figure(&diffs, scale),
        (960, 560),
        &out.join("figure-outputs.png"),
    )?;
    let drive = figure(
        &agents,
        &rows,
        format!("Closed loop by training budget (scale {})", scale.name),
        "metres before the first off-track event, 95 % interval",
        Measure::BeforeOffTrackM,
    );
    save_grouped_png(&drive, (960, 560), &out.join("figure-drive.png"))?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::commands::experiment::budget::scale::{ATT, NOATT};

    /// A committed cell with a drive, as each agent's at budget 0.25, seed 0.
    fn pair() -> (BudgetCell, BudgetCell) {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/budget-cpu2/cells");
        let cell = std::fs::read_dir(dir)
            .expect("committed cells")
            .filter_map(|f| std::fs::read_to_string(f.ok()?.path()).ok())
            .filter_map(|t| serde_json::from_str::<BudgetCell>(&t).ok())
            .find(|c| c.drive.is_some())
            .expect("a cell with a drive");
        let mut a = BudgetCell {
            agent: ATT.id.into(),
            budget: 0.25,
            seed: 0,
            ..cell
        };
        let mut b = BudgetCell {
            agent: NOATT.id.into(),
            ..a.clone()
        };
        a.drive.as_mut().expect("drive").progress_m = 30.0;
        b.drive.as_mut().expect("drive").progress_m = 20.0;
        (a, b)
    }

    #[test]
    fn a_share_of_the_baseline_only_where_the_baseline_is_above_zero() {
        let (a, mut b) = pair();
        let d = diff(
            &[a.clone(), b.clone()],
            (ATT, NOATT),
            0.25,
            Measure::ProgressM,
        );
        let d = d.expect("one seed");
        assert!((d.diff.mean - 10.0).abs() < 1e-9);
        let rel = d.relative_percent.expect("baseline above 0");
        assert!((rel.mean - 50.0).abs() < 1e-9);
        // The baseline drove backwards: the difference stays, the share is not given.
        b.drive.as_mut().expect("drive").progress_m = -20.0;
        let d = diff(&[a, b], (ATT, NOATT), 0.25, Measure::ProgressM).expect("one seed");
        assert!((d.diff.mean - 50.0).abs() < 1e-9);
        assert!(d.relative_percent.is_none());
    }

    #[test]
    fn off_track_events_are_read_from_the_drive_and_paired() {
        let (mut a, mut b) = pair();
        a.drive.as_mut().expect("drive").off_track_events = 1;
        b.drive.as_mut().expect("drive").off_track_events = 4;
        let cells = [a, b];
        let d = diff(&cells, (ATT, NOATT), 0.25, Measure::OffTrackEvents).expect("one seed");
        assert!((d.diff.mean + 3.0).abs() < 1e-9);
        let rel = d.relative_percent.expect("baseline above 0");
        assert!((rel.mean + 75.0).abs() < 1e-9);
        let t = measure_header("agent");
        assert!(
            t.ends_with(" off-track events |\n|---|---|---|---|---|---|---|---|\n"),
            "{t}"
        );
    }
}
