//! Options of `gazeflow train attention`.

use super::train::TrainArgs;
use super::values::AttentionPreset;

/// Options of `gazeflow train attention`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("recordings", |a| a.help("Recordings to train on (`gazeflow sim record`, or a logger's recording with `camera/frame` and gaze)")),
    mut_arg("val", |a| a.help("Held-out recordings for validation and the report; without them the last `--val-split` of each recording's time is held out (with a 1 s gap), never random frames")),
    mut_arg("every", |a| a.default_value("3").required(false)),
    mut_arg("epochs", |a| a.default_value("60").required(false)),
    mut_arg("batch", |a| a.default_value("16").required(false)),
    mut_arg("seed", |a| a.help("Seed of shuffling and augmentation (same seed and data: same run)")),
    mut_arg("out", |a| a.default_value("runs/attention").required(false)),
)]
pub struct TrainAttentionArgs {
    /// What every training run is told.
    #[command(flatten)]
    pub train: TrainArgs,
    /// Fraction of each recording's time held out when no `--val` is given.
    #[arg(long, default_value_t = 0.2)]
    pub val_split: f64,
    /// Model: small (CPU real time), resnet18, resnet34 (the paper's).
    #[arg(long, default_value = "small")]
    pub preset: AttentionPreset,
    /// Input size: the scale of the cropped frame fed to the model (default: the preset's;
    /// 1.0 = the paper's 848x320 crop, small uses 0.25).
    #[arg(long)]
    pub scale: Option<f32>,
    /// Leave out the learned centre prior (the small preset adds one, set to the training
    /// data's mean map before the first step; the paper's presets have none).
    #[arg(long)]
    pub no_prior: bool,
    /// Start from these weights (a .bpk checkpoint, or an smp .safetensors for `--preset`).
    #[arg(long)]
    pub init: Option<std::path::PathBuf>,
    /// Peak learning rate (AdamW).
    #[arg(long, default_value_t = 3e-4)]
    pub lr: f64,
    /// AdamW weight decay.
    #[arg(long, default_value_t = 5e-5)]
    pub weight_decay: f32,
    /// Steps of linear warm-up before the cosine decay.
    #[arg(long, default_value_t = 50)]
    pub warmup_steps: usize,
}
