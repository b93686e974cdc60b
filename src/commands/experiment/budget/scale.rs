//! The budget experiment's sizes, budgets and its two agents.

use anyhow::{bail, Result};
use gazeflow_policy::MarkSource;

/// The paper's budgets: fractions of the training set.
pub const BUDGETS: [f64; 5] = [0.05, 0.1, 0.25, 0.5, 1.0];

/// One of the two agents.
#[derive(Debug, Clone, Copy)]
pub struct Agent {
    /// File-name id.
    pub id: &'static str,
    /// Name in the table and figures.
    pub name: &'static str,
    /// Its marks.
    pub marks: MarkSource,
}

/// Agent+Att (the recorded attention points marked into the frame) and Agent−Att.
pub const AGENTS: [Agent; 2] = [
    Agent {
        id: "agent-att",
        name: "Agent+Att",
        marks: MarkSource::Recorded,
    },
    Agent {
        id: "agent-noatt",
        name: "Agent-Att",
        marks: MarkSource::None,
    },
];

/// How big the experiment is.
#[derive(Debug, Clone)]
pub struct BudgetScale {
    /// `ci`, `cpu` or `paper`.
    pub name: &'static str,
    /// Simulator seeds of the training drives.
    pub train_seeds: Vec<u64>,
    /// Seeds of the held-out drives (validation MSE).
    pub val_seeds: Vec<u64>,
    /// Frames per recorded drive.
    pub frames: u64,
    /// One frame in this many.
    pub every: usize,
    /// At most this many training examples: budget 1.0.
    pub pool: usize,
    /// Policy preset.
    pub preset: &'static str,
    /// Epochs per cell.
    pub epochs: usize,
    /// The validation MSE is averaged over this many last epochs (the paper: 50).
    pub last_k: usize,
    /// Examples per step.
    pub batch: usize,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// Tracks of the closed-loop drives of every trained agent.
    pub drive_seeds: Vec<u64>,
    /// Frames of each closed-loop drive.
    pub drive_frames: u64,
}

impl BudgetScale {
    /// A scale by name.
    pub fn named(name: &str) -> Result<Self> {
        Ok(match name {
            // Every file, in minutes: not a result.
            "ci" => Self {
                name: "ci",
                train_seeds: vec![411],
                val_seeds: vec![412],
                frames: 40,
                every: 1,
                pool: 40,
                preset: "small",
                epochs: 2,
                last_k: 2,
                batch: 8,
                seeds: vec![0],
                drive_seeds: vec![413],
                drive_frames: 30,
            },
            // A 2-core machine over a few sessions: a quarter of the paper's 16,000 frames.
            "cpu" => Self {
                name: "cpu",
                train_seeds: (501..=509).collect(),
                val_seeds: vec![510],
                frames: 1800,
                every: 4,
                pool: 4_000,
                preset: "small",
                epochs: 12,
                last_k: 5,
                batch: 32,
                seeds: vec![0, 1, 2],
                drive_seeds: vec![511, 512],
                drive_frames: 900,
            },
            // The paper's protocol, for a GPU: 16,000 samples, 100 epochs, the last 50.
            "paper" => Self {
                name: "paper",
                train_seeds: (501..=509).collect(),
                val_seeds: vec![510, 513],
                frames: 1800,
                every: 1,
                pool: 16_000,
                preset: "paper",
                epochs: 100,
                last_k: 50,
                batch: 32,
                seeds: vec![0, 1, 2],
                drive_seeds: vec![511, 512],
                drive_frames: 1800,
            },
            other => bail!("unknown scale `{other}` (ci, cpu, paper)"),
        })
    }
}
