//! Options of the commands that read a graph file: `run`, `check`, `graph`, `env`.

use clap::{Args, ValueEnum};
use std::path::PathBuf;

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
    /// With --machine: seconds a machine that was linked may stay unlinked before the
    /// streams from it end here (an end lost with the link never holds this graph forever).
    #[arg(long, value_name = "SECONDS", default_value_t = gazeflow_graph::remote::DEFAULT_GIVE_UP_S)]
    pub remote_give_up: f64,
}

/// Output format of `gazeflow graph`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum GraphFormat {
    /// Mermaid flowchart (renders on GitHub).
    Mermaid,
    /// Graphviz DOT.
    Dot,
}
