//! Command-line syntax of `gazeflow`.

#[cfg(feature = "learn")]
mod attention;
mod bench;
mod data;
#[cfg(feature = "learn")]
mod detector;
mod graph;
mod import;
#[cfg(feature = "learn")]
mod learn;
#[cfg(feature = "learn")]
mod model_bench;
#[cfg(feature = "learn")]
mod policy;
#[cfg(feature = "learn")]
mod train;
#[cfg(feature = "learn")]
pub mod values;
#[cfg(feature = "learn")]
pub use attention::TrainAttentionArgs;
pub use bench::BenchCommand;
use clap::{Parser, Subcommand};
pub use data::{ExportCommand, GazeCommand, McapCommand, SimCommand, SimRecordArgs};
#[cfg(feature = "learn")]
pub use detector::{EvalDetectorArgs, ExperimentBrightnessArgs, TrainDetectorArgs};
pub use graph::{GraphArgs, GraphFormat, RunArgs};
pub use import::{ImportCommand, ImportRunArgs};
#[cfg(feature = "learn")]
pub use learn::{
    EvalAttentionArgs, EvalCommand, EvalObserversArgs, ExperimentCommand, TrainCommand,
};
#[cfg(feature = "learn")]
pub use policy::{EvalPolicyArgs, ExperimentBudgetArgs, TrainPolicyArgs};
use std::path::PathBuf;
#[cfg(feature = "learn")]
pub use train::TrainArgs;

/// gazeflow: a dataflow runtime for robot perception and learning.
///
/// Nodes run as separate processes and pass frames zero-copy through shared memory. A graph
/// file (dataflow.yaml) wires them; `gazeflow run dataflow.yaml` starts it.
#[derive(Debug, Parser)]
#[command(name = "gazeflow", version, about, long_about)]
pub struct Cli {
    /// Debug lines too (RUST_LOG, when set, decides instead).
    #[arg(short, long, global = true)]
    pub verbose: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a graph: build its workspace nodes, start every node, supervise, stop on Ctrl-C.
    Run {
        /// The graph.
        #[command(flatten)]
        graph: GraphArgs,
        /// How to run it.
        #[command(flatten)]
        run: RunArgs,
    },
    /// Check a graph without running it; exit 1 on any error. With --machine, also try that
    /// machine's zenoh endpoints (listen here, reach the others).
    Check {
        /// The graph.
        #[command(flatten)]
        graph: GraphArgs,
        /// Also check that this machine can listen on its endpoints and reach its peers.
        #[arg(long, value_name = "NAME")]
        machine: Option<String>,
    },
    /// Print the graph as Mermaid or DOT (machines as clusters).
    Graph {
        /// The graph.
        #[command(flatten)]
        graph: GraphArgs,
        /// Output format.
        #[arg(long, value_enum, default_value_t = GraphFormat::Mermaid)]
        format: GraphFormat,
    },
    /// Print the settings a node is started with, to run it by hand (GAZEFLOW_NODE_CONFIG).
    Env {
        /// The graph.
        #[command(flatten)]
        graph: GraphArgs,
        /// Node id.
        #[arg(long)]
        node: String,
        /// The machine's part of a split graph (as `run --machine`), for a node started by
        /// hand beside `gazeflow run FILE --machine NAME --skip NODE`.
        #[arg(long, value_name = "NAME")]
        machine: Option<String>,
    },
    /// List running graphs: nodes, PIDs, restarts, message rates and drops.
    List {
        /// One JSON object per graph.
        #[arg(long)]
        json: bool,
    },
    /// Show a node's log file.
    Logs {
        /// Node id.
        node: String,
        /// Graph name, when several are running or for a finished run.
        #[arg(long)]
        graph: Option<String>,
        /// Keep printing new lines.
        #[arg(short, long)]
        follow: bool,
    },
    /// Restart one node of a running graph, optionally with another program.
    Restart {
        /// Node id.
        node: String,
        /// New `path` for the node (a workspace node, file or program).
        #[arg(long)]
        path: Option<String>,
        /// Graph name, when several are running.
        #[arg(long)]
        graph: Option<String>,
    },
    #[cfg(feature = "learn")]
    /// Train a model on recordings (the attention model, the detector, the policy).
    Train {
        /// What to train.
        #[command(subcommand)]
        which: TrainCommand,
    },
    #[cfg(feature = "learn")]
    /// Evaluate a trained model on held-out recordings.
    Eval {
        /// What to evaluate.
        #[command(subcommand)]
        which: EvalCommand,
    },
    #[cfg(feature = "learn")]
    /// Reproduce one of the paper's experiments on our own data.
    Experiment {
        /// Which.
        #[command(subcommand)]
        which: ExperimentCommand,
    },
    /// Saliency metrics of a predicted attention map against a recorded one (image files):
    /// KLD, CC, SIM, and NSS at fixations; the prediction is resized to the recording first.
    Metrics {
        /// The predicted map (PNG/JPEG, gray or color: luma is used).
        #[arg(long)]
        pred: std::path::PathBuf,
        /// The recorded (ground-truth) map.
        #[arg(long)]
        gt: std::path::PathBuf,
        /// Fixations for NSS: an image whose nonzero pixels are fixations, or a CSV of `x,y`
        /// pixel lines (gt's pixels).
        #[arg(long)]
        fixations: Option<std::path::PathBuf>,
        /// One JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Gaze tools: `register` finds where a car frame appears in a scene-camera image.
    Gaze {
        /// What to do.
        #[command(subcommand)]
        which: GazeCommand,
    },
    /// The built-in simulator: `record` writes a labelled drive to an MCAP file for training.
    Sim {
        /// What to do.
        #[command(subcommand)]
        which: SimCommand,
    },
    /// Run a graph with recorded nodes replaced by their recordings.
    ///
    /// Every source node (no inputs) that the recording has topics of, or the owners of
    /// --topics, is replaced by a process that sends the recorded streams, so the rest of the
    /// graph runs again on identical input. Combine with -f to compare a swapped node against
    /// the original.
    Replay {
        /// The recording (.mcap, from the logger or `gazeflow sim record`).
        #[arg(value_name = "RECORDING")]
        recording: PathBuf,
        /// The graph.
        #[command(flatten)]
        graph: GraphArgs,
        /// Playback speed (1 = as recorded; 0 = as fast as readers accept).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Only these recorded topics (NODE/OUTPUT, comma-separated); their nodes are replaced.
        #[arg(long, value_delimiter = ',')]
        topics: Vec<String>,
        /// How to run it.
        #[command(flatten)]
        run: RunArgs,
    },
    /// Internal: the process `replay` starts in place of a recorded node.
    #[command(hide = true)]
    ReplayNode {
        /// The recording.
        recording: PathBuf,
        /// Playback speed.
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Only these topics.
        #[arg(long, value_delimiter = ',')]
        topics: Vec<String>,
    },
    /// Recordings: `info` (topics, rates, drops, latency), `recover` (rescue a killed writer's file).
    Mcap {
        /// What to do.
        #[command(subcommand)]
        which: McapCommand,
    },
    /// Import recordings made elsewhere: `run` (a run folder in the paper's layout: videos, VPS 19
    /// gaze, a ROS 1 bag).
    Import {
        /// What to import.
        #[command(subcommand)]
        which: ImportCommand,
    },
    /// Export a recording for other tools: `paper` (the paper pipeline's marked frames and
    /// gaze coordinates CSV).
    Export {
        /// What to export.
        #[command(subcommand)]
        which: ExportCommand,
    },
    /// Measure: `transport` (node-to-node latency), `remote` (across machines), `graph` (glass
    /// to command), `foxglove` (the live view), `logger` (recording MB/s and drops), `sim`
    /// (simulator FPS), `heatmap` (attention maps), `projector` (gaze projection accuracy,
    /// FPS), and with the `learn` feature `attention`, `detector` and `policy` (model speed).
    Bench {
        /// Which benchmark.
        #[command(subcommand)]
        which: BenchCommand,
    },
}
