//! The budget experiment's sizes, budgets and agents.

use anyhow::{bail, Result};
use gazeflow_policy::MarkSource;

/// The paper's budgets: fractions of the training set.
pub const BUDGETS: [f64; 5] = [0.05, 0.1, 0.25, 0.5, 1.0];

/// One agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agent {
    /// File-name id.
    pub id: &'static str,
    /// Name in the tables and figures.
    pub name: &'static str,
    /// Its marks.
    pub marks: MarkSource,
    /// The marks' disc radius in input pixels (none: the preset's).
    pub radius: Option<f32>,
    /// The frames blanked to a uniform grey, so only the marks carry information (a control:
    /// how much the marks alone predict). Such an agent cannot drive the car.
    pub blank_frame: bool,
    /// Interactive imitation after behaviour cloning: the agent's own behaviour-cloning cell
    /// (same marks, budget and seed) is round 0, and the scale's [`DaggerPlan`] adds rounds of
    /// closed-loop drives labelled by the expert. An extension beyond the paper.
    pub dagger: bool,
}

impl Agent {
    /// The behaviour-cloning agent a DAgger agent starts from (itself for the others).
    pub fn base(&self) -> Agent {
        match (self.dagger, self.marks) {
            (false, _) => *self,
            (true, MarkSource::None) => NOATT,
            (true, _) => ATT,
        }
    }
}

/// The rounds of the DAgger agents.
#[derive(Debug, Clone)]
pub struct DaggerPlan {
    /// Rounds after behaviour cloning.
    pub rounds: usize,
    /// Epochs of each round, from the weights of the round before.
    pub round_epochs: usize,
    /// The expert's share of round 1's frames (halved every round).
    pub beta: f32,
    /// Training tracks the rounds drive (never the closed-loop evaluation's).
    pub drive_seeds: Vec<u64>,
    /// Frames per drive.
    pub drive_frames: u64,
}

/// Agent+Att: the recorded attention points marked into the frame (the paper's).
pub const ATT: Agent = Agent {
    id: "agent-att",
    name: "Agent+Att",
    marks: MarkSource::Recorded,
    radius: None,
    blank_frame: false,
    dagger: false,
};
/// Agent−Att: the plain frame.
pub const NOATT: Agent = Agent {
    id: "agent-noatt",
    name: "Agent-Att",
    marks: MarkSource::None,
    radius: None,
    blank_frame: false,
    dagger: false,
};
/// The marks on a blank frame.
pub const MARKS_ONLY: Agent = Agent {
    id: "agent-marks-only",
    name: "Marks only",
    marks: MarkSource::Recorded,
    radius: None,
    blank_frame: true,
    dagger: false,
};
/// Agent+Att with larger marks (radius 8 instead of the small preset's 3).
pub const ATT_LARGE: Agent = Agent {
    id: "agent-att-r8",
    name: "Agent+Att (r=8)",
    marks: MarkSource::Recorded,
    radius: Some(8.0),
    blank_frame: false,
    dagger: false,
};

/// Agent+Att, then interactive imitation (DAgger) on its own drives.
pub const ATT_DAGGER: Agent = Agent {
    id: "agent-att-dagger",
    name: "Agent+Att DAgger",
    dagger: true,
    ..ATT
};
/// Agent−Att, then interactive imitation (DAgger) on its own drives.
pub const NOATT_DAGGER: Agent = Agent {
    id: "agent-noatt-dagger",
    name: "Agent-Att DAgger",
    dagger: true,
    ..NOATT
};

/// The comparisons the results make, `(arm, baseline)`, paired by seed.
pub const PAIRS: [(Agent, Agent); 7] = [
    (ATT, NOATT),
    (MARKS_ONLY, NOATT),
    (ATT_LARGE, NOATT),
    (ATT_LARGE, ATT),
    (ATT_DAGGER, NOATT_DAGGER),
    (ATT_DAGGER, ATT),
    (NOATT_DAGGER, NOATT),
];

/// An agent at some budgets, for some seeds.
#[derive(Debug, Clone)]
pub struct Arm {
    /// The agent.
    pub agent: Agent,
    /// Its budgets.
    pub budgets: Vec<f64>,
    /// Its training seeds.
    pub seeds: Vec<u64>,
}

/// How long a cell trains, and which epochs its MSE is averaged over.
#[derive(Debug, Clone, Copy)]
pub enum EpochRule {
    /// The same for every budget: `(epochs, last)`.
    Fixed(usize, usize),
    /// More epochs at smaller budgets (every step of a small budget is a pass over few
    /// examples), the MSE averaged over the second half, as the paper's last 50 of 100.
    PerBudget(&'static [(f64, usize)]),
}

/// Whether two budgets are the same one (they are written as decimals in files and flags).
pub fn same_budget(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// How big the experiment is.
#[derive(Debug, Clone)]
pub struct BudgetScale {
    /// `ci`, `cpu`, `cpu2` or `paper`.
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
    pub epochs: EpochRule,
    /// Examples per step.
    pub batch: usize,
    /// The agents, budgets and seeds.
    pub arms: Vec<Arm>,
    /// Tracks of the closed-loop drives of every trained agent.
    pub drive_seeds: Vec<u64>,
    /// Frames of each closed-loop drive.
    pub drive_frames: u64,
    /// The DAgger agents' rounds (none: the scale has no DAgger agents).
    pub dagger: Option<DaggerPlan>,
}

fn both(budgets: &[f64], seeds: &[u64]) -> Vec<Arm> {
    pair([ATT, NOATT], budgets, seeds)
}

fn pair(agents: [Agent; 2], budgets: &[f64], seeds: &[u64]) -> Vec<Arm> {
    agents
        .iter()
        .map(|&agent| Arm {
            agent,
            budgets: budgets.to_vec(),
            seeds: seeds.to_vec(),
        })
        .collect()
}

/// The cpu2 scale's arms: five seeds where the paper's effect would show (small budgets), the
/// controls at 0.05 and 0.1, three seeds at the large budgets.
fn cpu2_arms() -> Vec<Arm> {
    let five: Vec<u64> = (0..5).collect();
    let mut arms = both(&[0.05, 0.1, 0.25], &five);
    arms.extend(both(&[0.5, 1.0], &[0, 1, 2]));
    for agent in [MARKS_ONLY, ATT_LARGE] {
        arms.push(Arm {
            agent,
            budgets: vec![0.05, 0.1],
            seeds: five.clone(),
        });
    }
    arms.extend(pair([ATT_DAGGER, NOATT_DAGGER], &[0.25], &five));
    arms
}

/// The cpu2 scale's DAgger rounds: two rounds of four 900-frame drives on training tracks.
fn cpu2_dagger() -> DaggerPlan {
    DaggerPlan {
        rounds: 2,
        round_epochs: 10,
        beta: 0.5,
        drive_seeds: vec![501, 502, 503, 504],
        drive_frames: 900,
    }
}

impl BudgetScale {
    /// A scale by name.
    pub fn named(name: &str) -> Result<Self> {
        Ok(match name {
            // Every file and agent, in minutes: not a result.
            "ci" => Self {
                name: "ci",
                train_seeds: vec![411],
                val_seeds: vec![412],
                frames: 40,
                every: 1,
                pool: 40,
                preset: "small",
                epochs: EpochRule::Fixed(2, 2),
                batch: 8,
                arms: {
                    let mut a = both(&BUDGETS, &[0]);
                    a.push(Arm {
                        agent: MARKS_ONLY,
                        budgets: vec![0.5],
                        seeds: vec![0],
                    });
                    a.push(Arm {
                        agent: ATT_LARGE,
                        budgets: vec![0.5],
                        seeds: vec![0],
                    });
                    a.extend(pair([ATT_DAGGER, NOATT_DAGGER], &[0.5], &[0]));
                    a
                },
                drive_seeds: vec![413],
                drive_frames: 30,
                dagger: Some(DaggerPlan {
                    rounds: 1,
                    round_epochs: 1,
                    beta: 0.5,
                    drive_seeds: vec![411],
                    drive_frames: 20,
                }),
            },
            // The first 2-core scale: a quarter of the paper's 16,000 frames, 12 epochs.
            "cpu" => Self {
                name: "cpu",
                train_seeds: (501..=509).collect(),
                val_seeds: vec![510],
                frames: 1800,
                every: 4,
                pool: 4_000,
                preset: "small",
                epochs: EpochRule::Fixed(12, 5),
                batch: 32,
                arms: both(&BUDGETS, &[0, 1, 2]),
                drive_seeds: vec![511, 512],
                drive_frames: 900,
                dagger: None,
            },
            // The second: the same pool, more epochs at small budgets (the MSE of the last
            // half), five seeds at 0.05-0.25, the marks-only and large-mark controls.
            "cpu2" => Self {
                name: "cpu2",
                epochs: EpochRule::PerBudget(&[
                    (0.05, 100),
                    (0.1, 60),
                    (0.25, 30),
                    (0.5, 20),
                    (1.0, 12),
                ]),
                arms: cpu2_arms(),
                dagger: Some(cpu2_dagger()),
                ..Self::named("cpu")?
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
                epochs: EpochRule::Fixed(100, 50),
                batch: 32,
                arms: {
                    let mut a = both(&BUDGETS, &[0, 1, 2, 3, 4]);
                    a.extend(cpu2_arms().into_iter().skip(4));
                    a
                },
                drive_seeds: vec![511, 512],
                drive_frames: 1800,
                dagger: Some(DaggerPlan {
                    drive_frames: 1800,
                    ..cpu2_dagger()
                }),
            },
            other => bail!("unknown scale `{other}` (ci, cpu, cpu2, paper)"),
        })
    }

    /// `(epochs, last)` of a cell at `budget`: it trains `epochs` and its MSE is the mean of
    /// the `last` epochs.
    pub fn epochs(&self, budget: f64) -> (usize, usize) {
        match self.epochs {
            EpochRule::Fixed(e, k) => (e, k),
            EpochRule::PerBudget(table) => {
                let e = table
                    .iter()
                    .find(|(b, _)| same_budget(*b, budget))
                    .map_or(12, |&(_, e)| e);
                (e, (e / 2).max(1))
            }
        }
    }

    /// Every cell, seed-major, then budget, then agent: a partly run experiment already
    /// compares the agents of the seeds done.
    pub fn cells(&self) -> Vec<(u64, f64, Agent)> {
        let mut seeds: Vec<u64> = self.arms.iter().flat_map(|a| a.seeds.clone()).collect();
        seeds.sort_unstable();
        seeds.dedup();
        let mut cells = Vec::new();
        for s in seeds {
            for b in BUDGETS {
                for arm in &self.arms {
                    if arm.seeds.contains(&s) && arm.budgets.iter().any(|&x| same_budget(x, b)) {
                        cells.push((s, b, arm.agent));
                    }
                }
            }
        }
        cells
    }

    /// The agents of the scale, in the tables' order.
    pub fn agents(&self) -> Vec<Agent> {
        let mut v: Vec<Agent> = Vec::new();
        for a in &self.arms {
            if !v.contains(&a.agent) {
                v.push(a.agent);
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu2_has_five_seeds_where_it_matters_and_longer_small_budgets() {
        let s = BudgetScale::named("cpu2").expect("cpu2");
        let cells = s.cells();
        let count = |a: &Agent, b: f64| cells.iter().filter(|c| c.2 == *a && c.1 == b).count();
        for b in [0.05, 0.1, 0.25] {
            assert_eq!((count(&ATT, b), count(&NOATT, b)), (5, 5));
        }
        assert_eq!((count(&MARKS_ONLY, 0.05), count(&ATT_LARGE, 0.1)), (5, 5));
        assert_eq!((count(&MARKS_ONLY, 0.25), count(&ATT, 1.0)), (0, 3));
        assert_eq!(s.epochs(0.05), (100, 50));
        assert_eq!(s.epochs(1.0), (12, 6));
        assert_eq!(
            BudgetScale::named("cpu").expect("cpu").epochs(0.05),
            (12, 5)
        );
        assert_eq!(
            (count(&ATT_DAGGER, 0.25), count(&NOATT_DAGGER, 0.25)),
            (5, 5)
        );
        assert_eq!(cells.len(), 30 + 12 + 20 + 10);
        assert_eq!(s.agents().len(), 6);
        // A DAgger cell comes after the behaviour-cloning cell it starts from.
        let at = |a: &Agent| {
            cells
                .iter()
                .position(|c| c.0 == 0 && c.1 == 0.25 && c.2 == *a)
        };
        assert!(at(&ATT) < at(&ATT_DAGGER) && at(&NOATT) < at(&NOATT_DAGGER));
        assert_eq!(ATT_DAGGER.base(), ATT);
        assert_eq!(NOATT_DAGGER.base(), NOATT);
    }
}
