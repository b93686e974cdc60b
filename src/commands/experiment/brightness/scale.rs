//! The experiment's sizes, its arms and its training regimes.

use crate::cli::values::DetectorPreset;
use anyhow::{bail, Result};
use gazeflow_learn::attention_maps::AttentionChannel;

/// The paper's brightness factors (75% to 185%).
pub const BRIGHTNESS: [f32; 6] = [0.75, 0.85, 1.0, 1.25, 1.5, 1.85];

/// One detector arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variant {
    /// File-name id.
    pub id: &'static str,
    /// Name in the tables and figures.
    pub name: &'static str,
    /// Its 4th input channel (none for the 3-channel arms).
    pub attention: AttentionChannel,
    /// Mosaic on.
    pub mosaic: bool,
    /// The 3-channel arm this one is compared to (same Mosaic setting), for a 4-channel arm.
    pub baseline: Option<&'static str>,
}

/// YOLOv7 with Mosaic.
pub const YOLOV7: Variant = Variant {
    id: "yolov7",
    name: "YOLOv7",
    attention: AttentionChannel::None,
    mosaic: true,
    baseline: None,
};
/// YOLOv7 without Mosaic: the paper's baseline for the attention channel.
pub const YOLOV7_NO_MOSAIC: Variant = Variant {
    id: "yolov7-no-mosaic",
    name: "YOLOv7 w/o Mosaic",
    attention: AttentionChannel::None,
    mosaic: false,
    baseline: None,
};
/// Att-YOLOv7 with Mosaic.
pub const ATT: Variant = Variant {
    id: "att-yolov7",
    name: "Att-YOLOv7",
    attention: AttentionChannel::Predicted,
    mosaic: true,
    baseline: Some("yolov7"),
};
/// Att-YOLOv7 without Mosaic: the paper's claim.
pub const ATT_NO_MOSAIC: Variant = Variant {
    id: "att-yolov7-no-mosaic",
    name: "Att-YOLOv7 w/o Mosaic",
    attention: AttentionChannel::Predicted,
    mosaic: false,
    baseline: Some("yolov7-no-mosaic"),
};
/// The oracle: Att-YOLOv7 without Mosaic on the driver's recorded gaze maps, which do not
/// change with the frame's brightness; it bounds what any attention model could add.
pub const ORACLE_NO_MOSAIC: Variant = Variant {
    id: "oracle-yolov7-no-mosaic",
    name: "Oracle-Att w/o Mosaic",
    attention: AttentionChannel::Recorded,
    mosaic: false,
    baseline: Some("yolov7-no-mosaic"),
};

/// What the detectors see in training (the command line's closed set; what each means for
/// training is here).
pub use crate::cli::values::Regime;

impl Regime {
    /// The augmentation's HSV value gain.
    pub fn hsv_value(self) -> f32 {
        match self {
            Self::Paper => 0.4,
            Self::Ood => 0.0,
        }
    }

    /// Whether every drive is recorded with one lighting.
    pub fn fixed_lighting(self) -> bool {
        self == Self::Ood
    }

    /// A cell file's name in this regime (the paper's keeps the names of the first cells).
    pub fn cell_name(self, variant: &Variant, seed: u64) -> String {
        match self {
            Self::Paper => format!("{}-seed{seed}.json", variant.id),
            Self::Ood => format!("ood-{}-seed{seed}.json", variant.id),
        }
    }
}

/// How many epochs each cell trains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Epochs {
    /// A fixed number (the first `cpu` scale).
    Fixed(usize),
    /// Chosen per regime from the held-out curve of one long run (`curve.rs`).
    Curve {
        /// Epochs of the curve run.
        max: usize,
        /// Its training seed (none of the cells').
        seed: u64,
    },
}

/// How big the experiment is.
#[derive(Debug, Clone)]
pub struct Scale {
    /// `ci`, `cpu`, `cpu2` or `paper`.
    pub name: &'static str,
    /// Simulator seeds of the training drives.
    pub train_seeds: Vec<u64>,
    /// Seeds of the drives scored after every epoch (the curve, the best epoch).
    pub val_seeds: Vec<u64>,
    /// Seeds of the drives the cells are scored on at each brightness.
    pub test_seeds: Vec<u64>,
    /// Frames per drive.
    pub frames: u64,
    /// One training (and per-epoch validation) frame in this many.
    pub every: usize,
    /// One test frame in this many.
    pub test_every: usize,
    /// Detector preset.
    pub preset: DetectorPreset,
    /// Epochs per model.
    pub epochs: Epochs,
    /// Warm-up epochs.
    pub warmup_epochs: f64,
    /// Samples per step.
    pub batch: usize,
    /// Training seeds (each arm once per seed).
    pub seeds: Vec<u64>,
    /// The arms, in the tables' order; the no-Mosaic ones run first.
    pub variants: Vec<Variant>,
    /// The regimes.
    pub regimes: Vec<Regime>,
}

impl Scale {
    /// A scale by name.
    pub fn named(name: &str) -> Result<Self> {
        let first = vec![YOLOV7, YOLOV7_NO_MOSAIC, ATT, ATT_NO_MOSAIC];
        let every_arm = vec![
            YOLOV7_NO_MOSAIC,
            ATT_NO_MOSAIC,
            ORACLE_NO_MOSAIC,
            YOLOV7,
            ATT,
        ];
        Ok(match name {
            // Every file and path, in minutes: not a result.
            "ci" => Self {
                name: "ci",
                train_seeds: vec![401],
                val_seeds: vec![402],
                test_seeds: vec![403],
                frames: 36,
                every: 6,
                test_every: 6,
                preset: DetectorPreset::Small,
                epochs: Epochs::Curve { max: 2, seed: 100 },
                warmup_epochs: 1.0,
                batch: 4,
                seeds: vec![0],
                variants: every_arm,
                regimes: vec![Regime::Paper, Regime::Ood],
            },
            // The first 2-core scale: 10 epochs, three seeds, the held-out drives both the
            // per-epoch validation and the test (kept as it was run).
            "cpu" => Self {
                name: "cpu",
                train_seeds: (301..=306).collect(),
                val_seeds: vec![307, 308],
                test_seeds: vec![307, 308],
                frames: 1800,
                every: 12,
                test_every: 12,
                preset: DetectorPreset::Small,
                epochs: Epochs::Fixed(10),
                warmup_epochs: 3.0,
                batch: 16,
                seeds: vec![0, 1, 2],
                variants: first,
                regimes: vec![Regime::Paper],
            },
            // The second: epochs from the curve, five seeds, the oracle and the `ood` regime,
            // two validation drives and four test drives used by nothing else (1,200 frames).
            "cpu2" => Self {
                name: "cpu2",
                train_seeds: (301..=306).collect(),
                val_seeds: vec![309, 310],
                test_seeds: (311..=314).collect(),
                frames: 1800,
                every: 12,
                test_every: 6,
                preset: DetectorPreset::Small,
                epochs: Epochs::Curve { max: 30, seed: 100 },
                warmup_epochs: 3.0,
                batch: 16,
                seeds: (0..5).collect(),
                variants: every_arm,
                regimes: vec![Regime::Paper, Regime::Ood],
            },
            // The paper-sized protocol, for a GPU: YOLOv7-tiny at 640x384, 300 epochs.
            "paper" => Self {
                name: "paper",
                train_seeds: (301..=320).collect(),
                val_seeds: (321..=322).collect(),
                test_seeds: (323..=326).collect(),
                frames: 1800,
                every: 3,
                test_every: 3,
                preset: DetectorPreset::Tiny,
                epochs: Epochs::Fixed(300),
                warmup_epochs: 3.0,
                batch: 16,
                seeds: (0..5).collect(),
                variants: every_arm,
                regimes: vec![Regime::Paper, Regime::Ood],
            },
            other => bail!("unknown scale `{other}` (ci, cpu, cpu2, paper)"),
        })
    }

    /// The cells in the order they run: the no-Mosaic arms (the paper's claim) for every seed
    /// first, then the Mosaic arms; seed-major inside each group, so a partly run experiment
    /// already compares every arm of both regimes.
    pub fn cells(&self) -> Vec<(Regime, Variant, u64)> {
        let mut cells = Vec::new();
        for mosaic in [false, true] {
            for &seed in &self.seeds {
                for &regime in &self.regimes {
                    for v in self.variants.iter().filter(|v| v.mosaic == mosaic) {
                        cells.push((regime, *v, seed));
                    }
                }
            }
        }
        cells
    }

    /// The arm with `id` in this scale.
    pub fn variant(&self, id: &str) -> Option<&Variant> {
        self.variants.iter().find(|v| v.id == id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_mosaic_arms_run_first_and_every_cell_once() {
        let s = Scale::named("cpu2").expect("cpu2");
        let cells = s.cells();
        assert_eq!(cells.len(), 5 * 2 * 5);
        let first_mosaic = cells.iter().position(|c| c.1.mosaic).expect("mosaic");
        assert_eq!(first_mosaic, 3 * 2 * 5);
        let mut names: Vec<_> = cells.iter().map(|(r, v, s)| r.cell_name(v, *s)).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), cells.len());
        // Every 4-channel arm has its baseline in the scale, with the same Mosaic setting.
        for v in &s.variants {
            if let Some(b) = v.baseline {
                let b = s.variant(b).expect("baseline");
                assert!(
                    b.attention == AttentionChannel::None && b.mosaic == v.mosaic,
                    "{v:?}"
                );
            }
        }
        assert!(s
            .test_seeds
            .iter()
            .all(|t| !s.train_seeds.contains(t) && !s.val_seeds.contains(t)));
        assert_eq!(Regime::Paper.cell_name(&YOLOV7, 2), "yolov7-seed2.json");
        assert!(Scale::named("gpu").is_err());
    }
}
