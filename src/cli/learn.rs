//! The learning commands: `train`, `eval`, `experiment` (the `learn` feature).

use super::values::Backend;
use super::{
    EvalDetectorArgs, EvalPolicyArgs, ExperimentBrightnessArgs, ExperimentBudgetArgs,
    TrainAttentionArgs, TrainDetectorArgs, TrainPolicyArgs,
};
use clap::Subcommand;

#[cfg(feature = "learn")]
/// Models `gazeflow train` trains.
#[derive(Debug, Subcommand)]
pub enum TrainCommand {
    /// The attention model (U-Net++ with scSE) on MCAP recordings with frames and gaze, with
    /// the paper's recipe: Smooth L1, AdamW 3e-4 / 5e-5, warm-up + cosine, batch 16, flip and
    /// HSV jitter. Writes RUN/last.bpk, RUN/best.bpk (best validation CC), RUN/report.json and
    /// RUN/curves.png; `--resume` continues RUN where it stopped.
    Attention(TrainAttentionArgs),
    /// The obstacle detector (YOLOv7-tiny; with the attention map as a 4th channel:
    /// Att-YOLOv7) on MCAP recordings with the simulator's boxes, with the paper's recipe: SGD
    /// 1e-2 Nesterov 0.937, weight decay 5e-4, 3 warm-up epochs, cosine, EMA; CIoU + BCE;
    /// Mosaic, affine, flip, HSV. Writes RUN/last.bpk, RUN/best.bpk (best validation
    /// mAP@.5:.95), RUN/report.json and RUN/curves.png; `--resume` continues RUN.
    Detector(TrainDetectorArgs),
    /// The imitation policy (ResNet18, an embedding, fully connected layers; with the
    /// frame's attention points marked into the image: Agent+Att) on MCAP recordings with the
    /// expert's commands: MSE, AdamW 1e-3 / 1e-4, warm-up + cosine, batch 32, flip (steering
    /// negated, marks mirrored) and HSV jitter; `--budget` trains on a seeded fraction. Writes
    /// RUN/last.bpk, RUN/best.bpk (lowest held-out MSE), RUN/report.json and RUN/curves.png;
    /// `--resume` continues RUN.
    Policy(TrainPolicyArgs),
}

#[cfg(feature = "learn")]
/// The paper's experiments.
#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// Detection under brightness changes (the paper's first experiment): YOLOv7 and
    /// Att-YOLOv7, each with and without Mosaic, over several seeds, evaluated on held-out
    /// drives at 75%, 85%, 100%, 125%, 150% and 185% brightness. Resumable cell by cell;
    /// writes cells/*.json, results.json, results.md and figure.png.
    Brightness(ExperimentBrightnessArgs),
    /// Imitation under training budgets (the paper's second experiment): Agent+Att (the
    /// recorded attention marked into the frames) and Agent-Att, trained on nested seeded
    /// fractions 0.05, 0.1, 0.25, 0.5 and 1.0 of one training set over several seeds; the mean
    /// held-out MSE of the last epochs and each agent's closed-loop drives. Resumable cell by
    /// cell; writes cells/*.json, results.json, results.md, figure.png and figure-drive.png.
    Budget(ExperimentBudgetArgs),
}

/// Options of `gazeflow eval attention`.
#[cfg(feature = "learn")]
#[derive(Debug, clap::Args)]
pub struct EvalAttentionArgs {
    /// The attention model (NAME.bpk with NAME.json beside it).
    #[arg(long, default_value = "models/attention-small.bpk")]
    pub model: std::path::PathBuf,
    /// Recordings with the driver's gaze (`gazeflow sim record`, or a logger's recording).
    #[arg(long, num_args = 1.., required = true)]
    pub data: Vec<std::path::PathBuf>,
    /// Use one frame in N.
    #[arg(long, default_value_t = 3)]
    pub every: usize,
    /// Brightness factors, comma separated (pixel values times the factor, clipped).
    #[arg(long, value_delimiter = ',', default_values_t = vec![1.0f32])]
    pub brightness: Vec<f32>,
    /// Device: flex (CPU) or wgpu.
    #[arg(long, default_value = "flex")]
    pub backend: Backend,
    /// One JSON object per recording and brightness, and one per brightness over them all.
    #[arg(long)]
    pub json: bool,
}

/// Options of `gazeflow eval observers`.
#[cfg(feature = "learn")]
#[derive(Debug, clap::Args)]
pub struct EvalObserversArgs {
    /// Recordings of the same drives by different drivers (`gazeflow sim record --seed S
    /// --gaze-seed G`): files whose frames are the same are one drive's drivers, at least two
    /// a drive.
    #[arg(long, num_args = 2.., required = true)]
    pub data: Vec<std::path::PathBuf>,
    /// Use one frame in N.
    #[arg(long, default_value_t = 3)]
    pub every: usize,
    /// One JSON object per drive and number of other drivers, and one per number over all
    /// drives.
    #[arg(long)]
    pub json: bool,
}

#[cfg(feature = "learn")]
/// Models `gazeflow eval` evaluates.
#[derive(Debug, Subcommand)]
pub enum EvalCommand {
    /// CC and NSS of an attention model's maps against the driver's recorded gaze, per
    /// recording and over them (mean and 95 % interval), at one or more brightness factors.
    Attention(EvalAttentionArgs),
    /// COCO mAP@.5:.95 and mAP@.5, per class and overall, of a detector on recordings with
    /// the simulator's boxes, at one or more brightness factors (the paper's perturbation).
    Detector(EvalDetectorArgs),
    /// Closed-loop drives of a policy on held-out simulator tracks, in lockstep with an
    /// actuation delay: distance along the centre line (before the first off-track event and in
    /// all), laps, off-track events, obstacle contacts, mean distance from the centre line,
    /// stale-command stops and the offline error against the expert on the same frames, per
    /// drive and in total; the expert's own drives are the reference rows.
    Policy(EvalPolicyArgs),
    /// The ceiling of any attention model: how well other drivers' gaze on the same drive
    /// predicts one driver's (CC and NSS against the mean map of 1, 2, ... other drivers, and
    /// the split-half estimate for infinitely many), per drive and over them.
    Observers(EvalObserversArgs),
}
