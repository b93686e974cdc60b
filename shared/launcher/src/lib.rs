//! `gazeflow run`: start every node of a graph as its own process, hold them at a start-up
//! barrier until all ports exist, supervise them with their restart policies, and stop them in
//! order on Ctrl-C, SIGTERM, `--for`, or when every source has finished. The CLI's `run`,
//! `list`, `restart` and the benchmarks that start graphs of their own all go through here.

pub mod build;
mod error;
pub mod rundir;
pub mod server;
pub mod spawn;
mod supervisor;

use gazeflow_graph::check::Manifests;
use gazeflow_graph::resolve::{find_workspace, resolve, NodeProgram};
use gazeflow_graph::Graph;
use std::path::{Path, PathBuf};
use std::time::Duration;

pub use error::LaunchError;
pub use supervisor::Outcome;

type Result<T> = std::result::Result<T, LaunchError>;

/// Options of one run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Stop after this long.
    pub duration: Option<Duration>,
    /// Grace period between SIGTERM and SIGKILL at stop.
    pub grace: Duration,
    /// Skip `cargo build`.
    pub no_build: bool,
    /// Cargo profile of workspace nodes.
    pub profile: String,
    /// Echo node output on the console.
    pub echo: bool,
    /// Folder for `.gazeflow/logs`.
    pub workdir: PathBuf,
    /// Nodes the launcher does not start (started by hand).
    pub skip: Vec<String>,
    /// Run only this machine's part of the graph (`None`: every node here).
    pub machine: Option<String>,
    /// Seconds a machine's bridge waits for its peers at start.
    pub remote_wait: f64,
    /// Seconds a peer machine may stay unlinked before the streams from it end here.
    pub remote_give_up: f64,
}

impl RunOptions {
    /// What a benchmark runs its graph with: every node on this machine, built in the default
    /// profile, quiet, logs under `workdir`, stopped after `duration` if it has not ended.
    pub fn quiet(workdir: PathBuf, duration: Option<Duration>) -> Self {
        Self {
            duration,
            grace: Duration::from_secs(5),
            no_build: false,
            profile: build::default_profile().into(),
            echo: false,
            workdir,
            skip: Vec::new(),
            machine: None,
            remote_wait: 0.0,
            remote_give_up: gazeflow_graph::remote::DEFAULT_GIVE_UP_S,
        }
    }
}

/// Everything needed to (re)start one node.
pub(crate) fn node_command(
    graph: &Graph,
    workspace: Option<&Path>,
    profile: &str,
    path: &str,
    args: &[String],
) -> (PathBuf, Vec<String>, Option<String>) {
    let program = resolve(&graph.base_dir, workspace, path);
    let (prog, mut all_args) = program.command(workspace, profile);
    all_args.extend(args.iter().cloned());
    let crate_name = match program {
        NodeProgram::Workspace { name, .. } => Some(name),
        _ => None,
    };
    (prog, all_args, crate_name)
}

/// Runs a checked graph until it ends; returns how it went. With a machine, only the nodes
/// placed there run, plus the bridge that links them to the other machines.
pub fn run(full: &Graph, manifests: &Manifests, opts: &RunOptions) -> Result<Outcome> {
    let mut plan = match &opts.machine {
        Some(m) => Some(gazeflow_graph::placement::plan_machine(
            full,
            m,
            opts.remote_wait,
        )?),
        None => None,
    };
    if let Some(bridge) = plan.as_mut().and_then(|p| p.bridge.as_mut()) {
        bridge.give_up_s = opts.remote_give_up;
    }
    let graph = plan.as_ref().map(|p| &p.local).unwrap_or(full);
    let workspace = find_workspace(&graph.base_dir);
    let crates: Vec<String> = graph
        .nodes
        .iter()
        .filter_map(|n| {
            node_command(graph, workspace.as_deref(), &opts.profile, &n.path, &n.args).2
        })
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    if !opts.no_build && !crates.is_empty() {
        let ws = workspace.as_deref().ok_or(LaunchError::NoWorkspace)?;
        tracing::info!("building {} ({})", crates.join(", "), opts.profile);
        build::build(ws, &crates, &opts.profile)?;
    }
    if let Some(pid) = rundir::live_launcher(&graph.name) {
        return Err(LaunchError::AlreadyRunning {
            graph: graph.name.clone(),
            pid,
        });
    }
    let cleaned = gazeflow_transport::cleanup_stale(&graph.name).unwrap_or(0);
    if cleaned > 0 {
        tracing::info!(
            "removed shared memory of {cleaned} dead process(es) from an earlier run of `{}`",
            graph.name
        );
    }
    let remote = plan.as_ref().map(|p| (p, full));
    supervisor::Supervisor::start(graph, manifests, workspace, opts, remote)?.run()
}
