//! Options of the model benchmarks (`gazeflow bench attention|detector|policy`): one set every
//! model benchmark shares, flattened into each with its own defaults.

use super::values::{AttentionPreset, Backend, PolicyPreset};

/// What every model benchmark is told (each sets its own counts' defaults).
#[derive(Debug, Clone, clap::Args)]
pub struct ModelBenchArgs {
    /// One JSON object per case.
    #[arg(long)]
    pub json: bool,
    /// Device: flex (CPU) or wgpu (GPU, needs the `wgpu` feature).
    #[arg(long, default_value = "flex")]
    pub backend: Backend,
    /// Timed frames per configuration (after one warm-up frame).
    #[arg(long)]
    pub frames: usize,
    /// Timed training steps (after one warm-up step).
    #[arg(long, default_value_t = 3)]
    pub steps: usize,
    /// Examples per training step.
    #[arg(long)]
    pub batch: usize,
}

impl ModelBenchArgs {
    /// The benchmark's options.
    pub fn options(&self) -> gazeflow_bench::ModelBench {
        gazeflow_bench::ModelBench {
            json: self.json,
            backend: self.backend.name().into(),
            frames: self.frames,
            steps: self.steps,
            batch: self.batch,
        }
    }
}

impl AttentionBenchArgs {
    /// The benchmark's options.
    pub fn options(&self) -> gazeflow_bench::attention::AttentionBench {
        gazeflow_bench::attention::AttentionBench {
            model: self.model.options(),
            presets: self.presets.iter().map(|p| p.name().into()).collect(),
            train: self.train.iter().map(|p| p.name().into()).collect(),
        }
    }
}

impl PolicyBenchArgs {
    /// The benchmark's options.
    pub fn options(&self) -> gazeflow_bench::policy::PolicyBench {
        gazeflow_bench::policy::PolicyBench {
            model: self.model.options(),
            presets: self.presets.iter().map(|p| p.name().into()).collect(),
            loop_frames: self.loop_frames,
        }
    }
}

/// Options of `gazeflow bench attention`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    mut_arg("frames", |a| a.default_value("10").required(false)),
    mut_arg("batch", |a| a.default_value("16").required(false).help("Examples per training step (the paper's 16)")),
)]
pub struct AttentionBenchArgs {
    /// What every model benchmark is told.
    #[command(flatten)]
    pub model: ModelBenchArgs,
    /// Configurations to time for inference.
    #[arg(long, value_delimiter = ',', default_value = "small,resnet18,resnet34")]
    pub presets: Vec<AttentionPreset>,
    /// Configurations to time one training step of.
    #[arg(long, value_delimiter = ',', default_value = "small")]
    pub train: Vec<AttentionPreset>,
}

/// Options of `gazeflow bench detector`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    mut_arg("frames", |a| a.default_value("20").required(false)),
    mut_arg("batch", |a| a.default_value("16").required(false).help("Samples per training step (the paper's 16)")),
)]
pub struct DetectorBenchArgs {
    /// What every model benchmark is told.
    #[command(flatten)]
    pub model: ModelBenchArgs,
    /// Configurations to time for inference.
    #[arg(long, value_delimiter = ',', default_value = "small,tiny", value_parser = ["small", "tiny"])]
    pub presets: Vec<String>,
}

/// Options of `gazeflow bench policy`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    mut_arg("frames", |a| a.default_value("30").required(false)),
    mut_arg("batch", |a| a.default_value("32").required(false)),
)]
pub struct PolicyBenchArgs {
    /// What every model benchmark is told.
    #[command(flatten)]
    pub model: ModelBenchArgs,
    /// Configurations to time for inference.
    #[arg(long, value_delimiter = ',', default_value = "small,paper")]
    pub presets: Vec<PolicyPreset>,
    /// Frames of the closed-loop drive.
    #[arg(long, default_value_t = 300)]
    pub loop_frames: u64,
}

#[cfg(test)]
mod tests {
    use crate::cli::{BenchCommand, Cli, Command};
    use clap::Parser;

    fn bench(args: &[&str]) -> BenchCommand {
        let cli = Cli::try_parse_from(["gazeflow", "bench"].iter().chain(args)).expect("parses");
        match cli.command {
            Command::Bench { which } => which,
            other => panic!("not a benchmark: {other:?}"),
        }
    }

    #[test]
    fn each_model_benchmark_keeps_its_own_defaults() {
        let BenchCommand::Attention(a) = bench(&["attention"]) else {
            panic!("attention")
        };
        assert_eq!((a.model.frames, a.model.steps, a.model.batch), (10, 3, 16));
        let BenchCommand::Detector(d) = bench(&["detector", "--json"]) else {
            panic!("detector")
        };
        assert_eq!(
            (d.model.frames, d.model.batch, d.model.json),
            (20, 16, true)
        );
        let BenchCommand::Policy(p) = bench(&["policy", "--frames", "5"]) else {
            panic!("policy")
        };
        assert_eq!((p.model.frames, p.model.batch, p.loop_frames), (5, 32, 300));
        assert!(p.model.options().check().is_ok());
        let BenchCommand::Policy(p) = bench(&["policy", "--steps", "0"]) else {
            panic!("policy")
        };
        assert!(p.model.options().check().is_err());
    }
}
