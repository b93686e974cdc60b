//! `gazeflow run`.

use crate::cli::{GraphArgs, RunArgs};
use crate::graph_load::load_checked;
use anyhow::{bail, Result};
use gazeflow_graph::check::Manifests;
use gazeflow_graph::Graph;
use gazeflow_launcher::{self as launcher, build::default_profile, RunOptions};
use gazeflow_node::view::NodeStatus;
use std::io::Write;
use std::time::Duration;

/// Runs the graph and prints a summary table; exit 1 if a node failed.
pub fn run(args: &GraphArgs, run: &RunArgs) -> Result<i32> {
    let Some((graph, manifests)) = load_checked(args) else {
        return Ok(1);
    };
    run_checked(&graph, &manifests, args, run)
}

/// Runs a loaded, checked graph (`run`, and `replay` after it swapped in its stand-ins).
pub fn run_checked(
    graph: &Graph,
    manifests: &Manifests,
    args: &GraphArgs,
    run: &RunArgs,
) -> Result<i32> {
    for id in &run.skip {
        if graph.node(id).is_none() {
            bail!("--skip {id}: no node `{id}` in {}", args.file.display());
        }
    }
    let opts = RunOptions {
        duration: run.duration.map(Duration::from_secs_f64),
        grace: Duration::from_secs_f64(run.grace.max(0.0)),
        no_build: run.no_build,
        profile: if run.release {
            "release".into()
        } else {
            default_profile().into()
        },
        echo: !run.quiet,
        workdir: std::env::current_dir()?,
        skip: run.skip.clone(),
        machine: run.machine.clone(),
        remote_wait: run.remote_wait,
        remote_give_up: run.remote_give_up,
    };
    match &run.machine {
        Some(m) => tracing::info!("running the nodes placed on machine {m}"),
        None if !graph.machines.is_empty() => tracing::info!(
            "running every node here (no --machine); the graph places nodes on {}",
            graph
                .machines
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        ),
        None => {}
    }
    let outcome = launcher::run(graph, manifests, &opts)?;
    // The summary table is the command's output, not a log line.
    let mut err = std::io::stderr().lock();
    let _ = writeln!(
        err,
        "\n{:<16} {:<9} {:>8} {:<22} {:>10} {:>10} {:>8}",
        "node", "status", "restarts", "last exit", "sent", "received", "dropped"
    );
    for n in &outcome.nodes {
        let sent: u64 = n.outputs.values().map(|p| p.count).sum();
        let recv: u64 = n.inputs.values().map(|p| p.count).sum();
        let drop: u64 = n.inputs.values().map(|p| p.dropped).sum();
        let status = format!("{:?}", n.status).to_lowercase();
        let _ = writeln!(
            err,
            "{:<16} {:<9} {:>8} {:<22} {:>10} {:>10} {:>8}",
            n.id,
            status,
            n.restarts,
            n.last_exit.clone().unwrap_or_default(),
            sent,
            recv,
            drop
        );
    }
    if let Some(n) = outcome.nodes.first() {
        if let Some(dir) = std::path::Path::new(&n.log).parent() {
            tracing::info!("logs: {}", dir.display());
        }
    }
    Ok(
        if outcome.failed || outcome.nodes.iter().any(|n| n.status == NodeStatus::Failed) {
            1
        } else {
            0
        },
    )
}
