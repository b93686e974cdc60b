//! Options of `gazeflow train detector` and `gazeflow eval detector`.

use super::train::TrainArgs;
use super::values::{Backend, DetectorPreset, Regime, Scale};
use gazeflow_learn::attention_maps::AttentionChannel;
use std::path::PathBuf;

/// Options of `gazeflow train detector`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("recordings", |a| a.help("Recordings to train on, with the simulator's boxes (`camera/labels`)")),
    mut_arg("val", |a| a.help("Held-out recordings for the per-epoch validation mAP (split by recording, never by frame); without them the last training recording is held out")),
    mut_arg("every", |a| a.default_value("3").required(false)),
    mut_arg("epochs", |a| a.default_value("100").required(false)),
    mut_arg("batch", |a| a.default_value("16").required(false)),
    mut_arg("out", |a| a.default_value("runs/detector").required(false)),
)]
pub struct TrainDetectorArgs {
    /// What every training run is told.
    #[command(flatten)]
    pub train: TrainArgs,
    /// Model: small (CPU, 320x192) or tiny (YOLOv7-tiny at 640x384, the paper-scale model).
    #[arg(long, default_value = "small")]
    pub preset: DetectorPreset,
    /// The 4th input channel: predicted (the attention model run over each frame, the
    /// paper's Att-YOLOv7), recorded (the heatmap aggregator's map from the recorded gaze) or
    /// none (the 3-channel YOLOv7 baseline).
    #[arg(long, default_value = "predicted")]
    pub attention: AttentionChannel,
    /// The attention model for `--attention predicted` (its maps are cached beside each
    /// recording, keyed by the model file's hash).
    #[arg(long, default_value = "models/attention-small.bpk")]
    pub attention_model: PathBuf,
    /// Turn Mosaic off (the paper's ablation).
    #[arg(long)]
    pub no_mosaic: bool,
    /// Magnitude of the HSV value (brightness) gain of the augmentation: each sample's
    /// brightness times 1 ± this (YOLOv7's 0.4); 0 turns it off, so the detector sees only the
    /// recordings' own lighting.
    #[arg(long, default_value_t = 0.4)]
    pub hsv_value: f32,
    /// Peak learning rate (SGD, Nesterov 0.937).
    #[arg(long, default_value_t = 1e-2)]
    pub lr: f64,
    /// Weight decay of the convolution weights.
    #[arg(long, default_value_t = 5e-4)]
    pub weight_decay: f64,
    /// Warm-up epochs (linear) before the cosine.
    #[arg(long, default_value_t = 3.0)]
    pub warmup_epochs: f64,
}

/// Options of `gazeflow eval detector`.
#[derive(Debug, clap::Args)]
pub struct EvalDetectorArgs {
    /// The detector checkpoint (`.bpk` with its `.json`).
    #[arg(long)]
    pub model: PathBuf,
    /// Recordings to evaluate on, with the simulator's boxes.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Brightness factors, comma separated (the paper's perturbation: pixel values times the
    /// factor, clipped).
    #[arg(long, value_delimiter = ',', default_value = "1")]
    pub brightness: Vec<f32>,
    /// The attention channel of a 4-channel model: predicted (the default) or recorded.
    #[arg(long)]
    pub attention: Option<AttentionChannel>,
    /// The attention model for predicted maps (default: models/attention-small.bpk).
    #[arg(long)]
    pub attention_model: Option<PathBuf>,
    /// Use one frame in N.
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Device: flex (CPU) or wgpu.
    #[arg(long, default_value = "flex")]
    pub backend: Backend,
    /// One JSON object per brightness instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Options of `gazeflow experiment brightness`.
#[derive(Debug, clap::Args)]
pub struct ExperimentBrightnessArgs {
    /// ci (minutes, every file, no result), cpu (the first 2-core scale: 10 epochs, three
    /// seeds, the paper's regime), cpu2 (epochs from a validation curve, five seeds, the
    /// oracle arm and both regimes, four test drives) or paper (YOLOv7-tiny at 640x384, 300
    /// epochs: a GPU).
    #[arg(long, default_value = "cpu2")]
    pub scale: Scale,
    /// Run only this regime's cells: paper (YOLOv7's HSV value gain and the simulator's
    /// per-drive lighting, as the paper trained) or ood (both off, so every brightness but
    /// 100 % lies outside training); default: every regime of the scale.
    #[arg(long)]
    pub regime: Option<Regime>,
    /// The experiment folder (drives, runs, cells, results); default
    /// experiments/brightness-SCALE.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run at most this many cells, then write the results of those done and stop.
    #[arg(long)]
    pub cells: Option<usize>,
    /// The attention model of Att-YOLOv7's predicted maps.
    #[arg(long, default_value = "models/attention-small.bpk")]
    pub attention_model: PathBuf,
    /// Device: flex (CPU) or wgpu.
    #[arg(long, default_value = "flex")]
    pub backend: Backend,
}
