//! Command-line syntax of `gazeflow`.

#[cfg(feature = "learn")]
mod attention;
mod bench;
#[cfg(feature = "learn")]
mod detector;
mod import;
#[cfg(feature = "learn")]
mod policy;
#[cfg(feature = "learn")]
mod train;
#[cfg(feature = "learn")]
pub use attention::TrainAttentionArgs;
pub use bench::BenchCommand;
use clap::{Args, Parser, Subcommand, ValueEnum};
#[cfg(feature = "learn")]
pub use detector::{EvalDetectorArgs, ExperimentBrightnessArgs, TrainDetectorArgs};
pub use import::{ImportCommand, ImportRunArgs};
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

/// A graph file plus the overlays and overrides applied to it.
#[derive(Debug, Args, Clone)]
pub struct GraphArgs {
    /// The graph file (dataflow.yaml).
    #[arg(value_name = "GRAPH")]
    pub file: PathBuf,
    /// Overlay files merged by node id, in order (swap a node by changing its `path`).
    #[arg(short = 'f', long = "overlay", value_name = "OVERLAY")]
    pub overlays: Vec<PathBuf>,
    /// Override one value: NODE.KEY=VALUE, e.g. camera.params.fps=15.
    #[arg(long = "set", value_name = "NODE.KEY=VALUE")]
    pub sets: Vec<String>,
}

/// Options of `gazeflow run`.
#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// Stop after this many seconds.
    #[arg(long = "for", value_name = "SECONDS")]
    pub duration: Option<f64>,
    /// Seconds between SIGTERM and SIGKILL when stopping.
    #[arg(long, default_value_t = 5.0)]
    pub grace: f64,
    /// Do not run cargo; start the binaries that are there.
    #[arg(long)]
    pub no_build: bool,
    /// Build and run workspace nodes in release mode.
    #[arg(long)]
    pub release: bool,
    /// Do not echo node output on the console (it still goes to the log files).
    #[arg(short, long)]
    pub quiet: bool,
    /// Do not start this node (repeatable): start it yourself, e.g. under a debugger, with the
    /// settings from `gazeflow env FILE --node NODE`.
    #[arg(long, value_name = "NODE")]
    pub skip: Vec<String>,
    /// Run only the nodes placed on this machine (see `machines:`), linked to the other
    /// machines over zenoh. Without it every node runs here.
    #[arg(long, value_name = "NAME")]
    pub machine: Option<String>,
    /// With --machine: seconds the start waits for the other machines before starting anyway
    /// (their edges start when they connect).
    #[arg(long, value_name = "SECONDS", default_value_t = 30.0)]
    pub remote_wait: f64,
}

/// Output format of `gazeflow graph`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum GraphFormat {
    /// Mermaid flowchart (renders on GitHub).
    Mermaid,
    /// Graphviz DOT.
    Dot,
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

/// Recording tools.
#[derive(Debug, Subcommand)]
pub enum McapCommand {
    /// Channels, schemas, message counts, rates, duration, drops and latency per topic: the last
    /// edge (log time − publish time) and the pipeline (publish time − capture time).
    Info {
        /// The recording.
        file: std::path::PathBuf,
        /// One JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Rewrite a file whose writer was killed (no summary, maybe a cut-off last chunk) with
    /// everything up to its last complete chunk, indexes and a summary.
    Recover {
        /// The damaged recording.
        input: std::path::PathBuf,
        /// Where to write the repaired one.
        output: std::path::PathBuf,
    },
}

/// Exports.
#[derive(Debug, Subcommand)]
pub enum ExportCommand {
    /// The paper pipeline's own outputs: `OUT/marked_frames/NNNNNN.png` (car frames with the
    /// gaze marked) and `OUT/transformed_coords.csv` (gaze in car pixels; columns in
    /// docs/recording.md).
    Paper {
        /// The recording (a simulated drive, a logged graph).
        recording: std::path::PathBuf,
        /// The output folder.
        out: std::path::PathBuf,
        /// Car frames' topic (default: the one ending in /frame).
        #[arg(long)]
        frames: Option<String>,
        /// Gaze topic in car pixels (default: */points, else */gaze_truth).
        #[arg(long)]
        points: Option<String>,
        /// Write every N-th marked frame (0 = none, only the CSV).
        #[arg(long, default_value_t = 1)]
        every: u64,
        /// Radius of a mark in pixels.
        #[arg(long, default_value_t = 5)]
        radius: i32,
    },
}

/// Gaze tools.
#[derive(Debug, Subcommand)]
pub enum GazeCommand {
    /// Print the homography from a scene-camera image to a car frame and its quality (matches,
    /// RANSAC inliers, RMS error), for checking a calibration by hand. With --json the output is
    /// a calibration file the gaze projector's fixed mode reads.
    Register {
        /// The eye tracker's scene-camera image (PNG or JPEG) showing the screen.
        scene: std::path::PathBuf,
        /// The car frame shown on that screen (PNG or JPEG).
        car: std::path::PathBuf,
        /// One JSON object (usable as `calibration` of the gaze-projector node).
        #[arg(long)]
        json: bool,
    },
}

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

#[cfg(feature = "learn")]
/// Models `gazeflow eval` evaluates.
#[derive(Debug, Subcommand)]
pub enum EvalCommand {
    /// COCO mAP@.5:.95 and mAP@.5, per class and overall, of a detector on recordings with
    /// the simulator's boxes, at one or more brightness factors (the paper's perturbation).
    Detector(EvalDetectorArgs),
    /// Closed-loop drives of a policy on held-out simulator tracks, in lockstep with an
    /// actuation delay: distance along the centre line (before the first off-track event and in
    /// all), laps, off-track events, obstacle contacts, mean distance from the centre line,
    /// stale-command stops and the offline error against the expert on the same frames, per
    /// drive and in total; the expert's own drives are the reference rows.
    Policy(EvalPolicyArgs),
}

/// Simulator tools.
#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Drive at full speed and write every stream (car frames, scene view, gaze in scene and car
    /// pixels, obstacle labels, expert commands) to an MCAP file under the camera-source's topic
    /// names (`camera/frame`, ...), for data sets and replay.
    Record(SimRecordArgs),
}

/// Options of `gazeflow sim record`.
#[derive(Debug, clap::Args)]
pub struct SimRecordArgs {
    /// The MCAP file to write.
    pub out: std::path::PathBuf,
    /// Car frames to record (30 per simulated second).
    #[arg(long, default_value_t = 1800)]
    pub frames: u64,
    /// Seed of the drive: track, obstacles, lighting, head motion, eyes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Chunk compression: zstd, lz4 or none.
    #[arg(long, default_value = "zstd")]
    pub compression: String,
    /// Leave out the glasses' scene view (the largest stream).
    #[arg(long)]
    pub no_scene: bool,
    /// Cardboard boxes on the track.
    #[arg(long, default_value_t = 5)]
    pub boxes: usize,
    /// Other cars on the track.
    #[arg(long, default_value_t = 2)]
    pub cars: usize,
    /// Time of the first frame, ns since the Unix epoch (default: now). Pin it to get a
    /// byte-identical file for a seed.
    #[arg(long)]
    pub epoch_ns: Option<u64>,
    /// Topic prefix (the node id the recording stands in for).
    #[arg(long, default_value = "camera")]
    pub node: String,
    /// One lighting for the drive: the simulator's per-drive exposure and tint variation
    /// (±15 %) off, so the frames are as painted.
    #[arg(long)]
    pub fixed_lighting: bool,
}
