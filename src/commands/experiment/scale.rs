//! The experiment's sizes and its four models.

use anyhow::{bail, Result};

/// The paper's brightness factors (75% to 185%).
pub const BRIGHTNESS: [f32; 6] = [0.75, 0.85, 1.0, 1.25, 1.5, 1.85];

/// One of the four detectors.
#[derive(Debug, Clone, Copy)]
pub struct Variant {
    /// File-name id.
    pub id: &'static str,
    /// Name in the table and figure.
    pub name: &'static str,
    /// Attention channel.
    pub attention: &'static str,
    /// Mosaic on.
    pub mosaic: bool,
}

/// The paper's models and ablations, in the figure's order.
pub const VARIANTS: [Variant; 4] = [
    Variant {
        id: "yolov7",
        name: "YOLOv7",
        attention: "none",
        mosaic: true,
    },
    Variant {
        id: "yolov7-no-mosaic",
        name: "YOLOv7 w/o Mosaic",
        attention: "none",
        mosaic: false,
    },
    Variant {
        id: "att-yolov7",
        name: "Att-YOLOv7",
        attention: "predicted",
        mosaic: true,
    },
    Variant {
        id: "att-yolov7-no-mosaic",
        name: "Att-YOLOv7 w/o Mosaic",
        attention: "predicted",
        mosaic: false,
    },
];

/// How big the experiment is.
#[derive(Debug, Clone)]
pub struct Scale {
    /// `ci`, `cpu` or `paper`.
    pub name: &'static str,
    /// Simulator seeds of the training drives.
    pub train_seeds: Vec<u64>,
    /// Seeds of the held-out drives.
    pub val_seeds: Vec<u64>,
    /// Frames per drive.
    pub frames: u64,
    /// One frame in this many.
    pub every: usize,
    /// Detector preset.
    pub preset: &'static str,
    /// Epochs per model.
    pub epochs: usize,
    /// Warm-up epochs.
    pub warmup_epochs: f64,
    /// Samples per step.
    pub batch: usize,
    /// Training seeds (each model once per seed).
    pub seeds: Vec<u64>,
}

impl Scale {
    /// A scale by name.
    pub fn named(name: &str) -> Result<Self> {
        Ok(match name {
            // Every file, in minutes: not a result.
            "ci" => Self {
                name: "ci",
                train_seeds: vec![401],
                val_seeds: vec![402],
                frames: 36,
                every: 6,
                preset: "small",
                epochs: 1,
                warmup_epochs: 1.0,
                batch: 4,
                seeds: vec![0],
            },
            // A 2-core machine, cell by cell over a few sessions.
            "cpu" => Self {
                name: "cpu",
                train_seeds: (301..=306).collect(),
                val_seeds: vec![307, 308],
                frames: 1800,
                every: 12,
                preset: "small",
                epochs: 10,
                warmup_epochs: 3.0,
                batch: 16,
                seeds: vec![0, 1, 2],
            },
            // The paper-sized protocol, for a GPU: YOLOv7-tiny at 640x384, 300 epochs.
            "paper" => Self {
                name: "paper",
                train_seeds: (301..=320).collect(),
                val_seeds: (321..=324).collect(),
                frames: 1800,
                every: 3,
                preset: "tiny",
                epochs: 300,
                warmup_epochs: 3.0,
                batch: 16,
                seeds: vec![0, 1, 2],
            },
            other => bail!("unknown scale `{other}` (ci, cpu, paper)"),
        })
    }
}
