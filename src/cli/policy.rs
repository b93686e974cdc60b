//! Options of `gazeflow train policy`.

use super::train::TrainArgs;
use super::values::{Backend, PolicyPreset, Scale};
use gazeflow_policy::MarkSource;
use std::path::PathBuf;

/// Options of `gazeflow train policy`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("recordings", |a| a.help("Recordings to train on, with the expert's commands (`camera/expert`)")),
    mut_arg("val", |a| a.help("Held-out recordings for the per-epoch validation error (split by recording, never by frame); without them the last training recording is held out")),
    mut_arg("every", |a| a.default_value("2").required(false)),
    mut_arg("epochs", |a| a.default_value("30").required(false)),
    mut_arg("batch", |a| a.default_value("32").required(false)),
    mut_arg("seed", |a| a.help("Seed of the initial weights, the budget subset, the order and the augmentation")),
    mut_arg("out", |a| a.default_value("runs/policy").required(false)),
)]
pub struct TrainPolicyArgs {
    /// What every training run is told.
    #[command(flatten)]
    pub train: TrainArgs,
    /// Model: small (CPU: ResNet18 at quarter width, 160x90) or paper (ResNet18, 320x180).
    #[arg(long, default_value = "small")]
    pub preset: PolicyPreset,
    /// Attention marks drawn into the frame: recorded (the frame's gaze points: the paper's
    /// Agent+Att), predicted (peaks of the attention model's map) or none (Agent−Att).
    #[arg(long, default_value = "recorded")]
    pub marks: MarkSource,
    /// The attention model for `--marks predicted` (its maps are cached beside each recording).
    #[arg(long, default_value = "models/attention-small.bpk")]
    pub attention_model: PathBuf,
    /// Train on this fraction of the training examples (a seeded subset; subsets of one seed
    /// are nested): the paper's training budget.
    #[arg(long, default_value_t = 1.0)]
    pub budget: f64,
    /// Peak learning rate (AdamW).
    #[arg(long, default_value_t = 1e-3)]
    pub lr: f64,
    /// AdamW weight decay.
    #[arg(long, default_value_t = 1e-4)]
    pub weight_decay: f32,
    /// Interactive imitation after behaviour cloning.
    #[command(flatten)]
    pub dagger: DaggerArgs,
}

/// Options of interactive imitation (DAgger) in `gazeflow train policy`.
#[derive(Debug, Clone, clap::Args)]
pub struct DaggerArgs {
    /// Rounds of interactive imitation (DAgger) after behaviour cloning: each drives the
    /// policy so far on --drive-seeds in closed loop while the expert labels every frame, adds
    /// those frames to the training set and trains again (0: behaviour cloning only).
    #[arg(long, default_value_t = 0)]
    pub dagger: usize,
    /// Tracks (simulator seeds) the rounds drive: training tracks, never those you evaluate on.
    #[arg(long, num_args = 1.., default_values_t = [601u64, 602, 603, 604])]
    pub drive_seeds: Vec<u64>,
    /// Tracks per round, taken in turn from --drive-seeds (round 1 the first K, round 2 the
    /// next K, wrapping round): every round then meets tracks the policy has not driven yet.
    /// Default: every round drives all of --drive-seeds.
    #[arg(long)]
    pub tracks_per_round: Option<usize>,
    /// Validation tracks that choose each round's policy by how it drives: `best.bpk` and
    /// `last.bpk` drive them in closed loop and the one with more clean tracks (then more
    /// distance before leaving) becomes `round-R/policy.bpk`. Default: `best.bpk`.
    #[arg(long, num_args = 1..)]
    pub select_seeds: Vec<u64>,
    /// Car frames per drive of a round (30 per simulated second).
    #[arg(long, default_value_t = 900)]
    pub drive_frames: u64,
    /// Epochs of each round after the first, from the weights of the round before.
    #[arg(long, default_value_t = 10)]
    pub round_epochs: usize,
    /// Peak learning rate of the rounds after the first (default: --lr): a round starts from
    /// trained weights, and the full peak can undo what the round before learnt.
    #[arg(long)]
    pub round_lr: Option<f64>,
    /// The expert's share of round 1's frames (β: each frame is the expert's with this
    /// probability); it halves every round.
    #[arg(long, default_value_t = 0.5)]
    pub beta: f32,
    /// Actuation delay of the rounds' drives: the command of frame N takes effect at N + this.
    #[arg(long, default_value_t = 2)]
    pub delay: u64,
}

/// Options of `gazeflow eval policy`.
#[derive(Debug, clap::Args)]
pub struct EvalPolicyArgs {
    /// The policy checkpoint (NAME.bpk with NAME.json beside it).
    #[arg(long)]
    pub model: PathBuf,
    /// Simulator seeds of the held-out tracks to drive (each its own track, obstacles and
    /// lighting).
    #[arg(long, num_args = 1.., default_values_t = [107u64, 108])]
    pub seeds: Vec<u64>,
    /// Car frames per drive (30 per simulated second).
    #[arg(long, default_value_t = 900)]
    pub frames: u64,
    /// Actuation delay: the command of frame N takes effect at frame N + this.
    #[arg(long, default_value_t = 2)]
    pub delay: u64,
    /// The attention model, for a policy with predicted marks.
    #[arg(long, default_value = "models/attention-small.bpk")]
    pub attention_model: PathBuf,
    /// Device: flex (CPU) or wgpu (GPU, needs the `wgpu` feature).
    #[arg(long, default_value = "flex")]
    pub backend: Backend,
    /// One JSON object per drive and one per total, one per line.
    #[arg(long)]
    pub json: bool,
}

/// Options of `gazeflow experiment budget`.
#[derive(Debug, clap::Args)]
pub struct ExperimentBudgetArgs {
    /// ci (minutes, every file, no result), cpu (the first 2-core scale: 12 epochs, three
    /// seeds), cpu2 (more epochs at small budgets, five seeds at 0.05-0.25, the marks-only and
    /// large-mark controls) or paper (16,000 samples, the paper preset, 100 epochs: a GPU).
    #[arg(long, default_value = "cpu2")]
    pub scale: Scale,
    /// The experiment folder (drives, runs, cells, results); default experiments/budget-SCALE.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run at most this many cells, then write the results of those done and stop.
    #[arg(long)]
    pub cells: Option<usize>,
    /// Run only the cells at these budgets (comma-separated, e.g. `0.25`), seed-major as
    /// always: one arm's reading complete before the rest. The results cover every cell done.
    #[arg(long, value_delimiter = ',')]
    pub budgets: Vec<f64>,
    /// Device: flex (CPU) or wgpu.
    #[arg(long, default_value = "flex")]
    pub backend: Backend,
}
