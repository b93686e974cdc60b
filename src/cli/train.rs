//! The options every `gazeflow train` command shares, flattened into each command's own
//! (`#[command(flatten)]`); each command sets its defaults and the recordings it wants.

use super::values::Backend;
use std::path::PathBuf;

/// Recordings, held-out recordings, sampling, epochs, batch, seed, device, run folder and
/// resume: what a training run of any model is told.
#[derive(Debug, Clone, clap::Args)]
pub struct TrainArgs {
    /// Recordings to train on.
    #[arg(required = true)]
    pub recordings: Vec<PathBuf>,
    /// Held-out recordings for the per-epoch validation (split by recording, never by frame).
    #[arg(long, num_args = 1..)]
    pub val: Vec<PathBuf>,
    /// Use one frame in N (neighbouring frames are near copies).
    #[arg(long)]
    pub every: usize,
    /// Passes over the training examples.
    #[arg(long)]
    pub epochs: usize,
    /// Examples per optimiser step.
    #[arg(long)]
    pub batch: usize,
    /// Seed of the initial weights, the order and the augmentation (same seed and data: the
    /// same run).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Device: flex (CPU) or wgpu (GPU, needs the `wgpu` feature).
    #[arg(long, default_value = "flex")]
    pub backend: Backend,
    /// The run folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue the run in `--out` from its last epoch (same data and options).
    #[arg(long)]
    pub resume: bool,
    /// Stop after this many epochs of this invocation; the schedule still spans `--epochs`,
    /// and `--resume` goes on where it stopped (a long run in pieces, exactly as in one).
    #[arg(long)]
    pub stop_after: Option<usize>,
}

#[cfg(all(test, feature = "learn"))]
mod tests {
    use crate::cli::{Cli, Command, TrainCommand};
    use clap::{CommandFactory, Parser};

    fn train(args: &[&str]) -> TrainCommand {
        let cli = Cli::try_parse_from(["gazeflow", "train"].iter().chain(args)).expect("parses");
        match cli.command {
            Command::Train { which } => which,
            other => panic!("not a train command: {other:?}"),
        }
    }

    #[test]
    fn each_command_keeps_its_defaults_through_the_shared_options() {
        Cli::command().debug_assert();
        let TrainCommand::Detector(d) = train(&["detector", "a.mcap"]) else {
            panic!("detector")
        };
        let t = &d.train;
        assert_eq!((t.every, t.epochs, t.batch, t.seed), (3, 100, 16, 0));
        assert_eq!(
            (t.out.to_str(), t.backend.name(), t.resume),
            (Some("runs/detector"), "flex", false)
        );
        let TrainCommand::Policy(p) = train(&["policy", "a.mcap", "--epochs", "2", "--resume"])
        else {
            panic!("policy")
        };
        let t = &p.train;
        assert_eq!((t.every, t.epochs, t.batch, t.resume), (2, 2, 32, true));
        assert_eq!(t.out.to_str(), Some("runs/policy"));
        let TrainCommand::Attention(a) = train(&["attention", "a.mcap", "--val", "b.mcap"]) else {
            panic!("attention")
        };
        let t = &a.train;
        assert_eq!((t.every, t.epochs, t.batch), (3, 60, 16));
        assert_eq!((t.out.to_str(), t.val.len()), (Some("runs/attention"), 1));
        // The recordings stay required.
        assert!(Cli::try_parse_from(["gazeflow", "train", "policy"]).is_err());
    }
}
