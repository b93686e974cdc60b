//! One function per subcommand; each returns the process exit code.

#[cfg(feature = "learn")]
mod attention_eval;
mod detector;
#[cfg(feature = "learn")]
mod experiment;
mod export;
mod gaze;
pub(crate) mod graph_file;
mod import;
mod inspect;
pub(crate) mod mcap;
mod metrics;
#[cfg(feature = "learn")]
mod observers;
#[cfg(feature = "learn")]
mod policy;
#[cfg(feature = "learn")]
mod recordings;
mod replay;
mod run;
#[cfg(feature = "learn")]
mod run_report;
#[cfg(feature = "learn")]
mod train_attention;

use crate::cli::{
    BenchCommand, Cli, Command, ExportCommand, GazeCommand, ImportCommand, McapCommand, SimCommand,
};
#[cfg(feature = "learn")]
use crate::cli::{EvalCommand, ExperimentCommand, TrainCommand};
use anyhow::Result;

/// Runs the chosen subcommand.
pub fn dispatch(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Run { graph, run } => run::run(&graph, &run),
        Command::Check { graph, machine } => graph_file::check_command(&graph, machine.as_deref()),
        Command::Graph { graph, format } => graph_file::graph_command(&graph, format),
        Command::Env {
            graph,
            node,
            machine,
        } => graph_file::env_command(&graph, &node, machine.as_deref()),
        Command::List { json } => inspect::list(json),
        Command::Logs {
            node,
            graph,
            follow,
        } => inspect::logs(&node, graph.as_deref(), follow),
        Command::Restart { node, path, graph } => inspect::restart(&node, path, graph.as_deref()),
        Command::Replay {
            recording,
            graph,
            speed,
            topics,
            run,
        } => replay::replay_command(&recording, &graph, &run, speed, &topics),
        Command::ReplayNode {
            recording,
            speed,
            topics,
        } => replay::replay_node(&recording, speed, &topics),
        Command::Import { which } => match which {
            ImportCommand::Run(args) => import::run(&args),
        },
        Command::Export { which } => export(which),
        Command::Mcap { which } => match which {
            McapCommand::Info { file, json } => mcap::info(&file, json),
            McapCommand::Recover { input, output } => mcap::recover(&input, &output),
        },
        #[cfg(feature = "learn")]
        Command::Train { which } => train(which),
        #[cfg(feature = "learn")]
        Command::Eval { which } => eval(which),
        #[cfg(feature = "learn")]
        Command::Experiment { which } => experiment(which),
        Command::Metrics {
            pred,
            gt,
            fixations,
            json,
        } => metrics::metrics(&pred, &gt, fixations.as_deref(), json),
        Command::Gaze { which } => match which {
            GazeCommand::Register { scene, car, json } => gaze::register(&scene, &car, json),
        },
        Command::Sim { which } => match which {
            SimCommand::Record(args) => crate::drive::record(&args),
        },
        Command::Bench { which } => bench(which),
    }
}

/// `gazeflow export WHAT`.
fn export(which: ExportCommand) -> Result<i32> {
    match which {
        ExportCommand::Paper {
            recording,
            out,
            frames,
            points,
            every,
            radius,
        } => export::paper(&export::PaperArgs {
            rec: &recording,
            out: &out,
            frames: frames.as_deref(),
            points: points.as_deref(),
            every,
            radius: radius.clamp(1, 100),
        }),
    }
}

#[cfg(feature = "learn")]
/// `gazeflow train MODEL`.
fn train(which: TrainCommand) -> Result<i32> {
    match which {
        TrainCommand::Attention(args) => train_attention::attention(&args),
        TrainCommand::Detector(args) => detector::train::main(&args),
        TrainCommand::Policy(args) => policy::train::main(&args),
    }
}

#[cfg(feature = "learn")]
/// `gazeflow eval MODEL`.
fn eval(which: EvalCommand) -> Result<i32> {
    match which {
        EvalCommand::Attention(args) => attention_eval::main(&args),
        EvalCommand::Detector(args) => detector::eval::main(&args),
        EvalCommand::Policy(args) => policy::eval::main(&args),
        EvalCommand::Observers(args) => observers::main(&args),
    }
}

#[cfg(feature = "learn")]
/// `gazeflow experiment NAME`.
fn experiment(which: ExperimentCommand) -> Result<i32> {
    match which {
        ExperimentCommand::Brightness(args) => experiment::brightness::main(&args),
        ExperimentCommand::Budget(args) => experiment::budget::budget(&args),
    }
}

/// `gazeflow bench NAME`.
fn bench(which: BenchCommand) -> Result<i32> {
    match which {
        #[cfg(feature = "learn")]
        BenchCommand::Attention(args) => gazeflow_bench::attention::main(&args.options()),
        #[cfg(feature = "learn")]
        BenchCommand::Detector(args) => {
            gazeflow_bench::detector::main(&gazeflow_bench::detector::DetectorBench {
                model: args.model.options(),
                presets: args.presets.clone(),
            })
        }
        #[cfg(feature = "learn")]
        BenchCommand::Policy(args) => gazeflow_bench::policy::main(&args.options()),
        BenchCommand::Graph {
            json,
            file,
            secs,
            no_policy,
            no_build,
        } => gazeflow_bench::graph::main(json, &file, secs, (!no_policy, !no_build)),
        BenchCommand::Foxglove { json, secs } => gazeflow_bench::foxglove::main(json, secs),
        BenchCommand::Heatmap { json, frames } => gazeflow_bench::heatmap::main(json, frames),
        BenchCommand::Sim { json, frames, seed } => gazeflow_bench::sim::main(json, frames, seed),
        BenchCommand::Projector {
            json,
            frames,
            seeds,
            smoothing,
            extrapolate_ms,
        } => gazeflow_bench::projector::main(json, frames, &seeds, &smoothing, &extrapolate_ms),
        BenchCommand::Logger {
            json,
            rounds,
            drive_frames,
            dir,
        } => gazeflow_bench::logger::main(json, rounds, drive_frames, dir.as_deref()),
        BenchCommand::Remote {
            json,
            frames,
            quality,
            rate_mbit,
            only,
            repeat,
        } => gazeflow_bench::remote::main(&gazeflow_bench::remote::RemoteBench {
            json,
            frames,
            quality,
            mbit: rate_mbit,
            only,
            repeat,
        }),
        BenchCommand::Transport {
            json,
            count,
            rate,
            sizes,
            placement,
            reader,
        } => gazeflow_bench::transport::main(
            json,
            count,
            rate,
            &sizes,
            &placement,
            reader.as_deref(),
        ),
    }
}
