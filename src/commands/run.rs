//! `gazeflow run`.

use super::graph_file::load_checked;
use crate::cli::GraphArgs;
use crate::launcher::state::NodeStatus;
use crate::launcher::{self, build::default_profile, RunOptions};
use anyhow::Result;
use std::time::Duration;

/// Runs the graph and prints a summary table; exit 1 if a node failed.
pub fn run(
    args: &GraphArgs,
    duration: Option<f64>,
    grace: f64,
    no_build: bool,
    release: bool,
    quiet: bool,
) -> Result<i32> {
    let Some((graph, manifests)) = load_checked(args) else {
        return Ok(1);
    };
    let opts = RunOptions {
        duration: duration.map(Duration::from_secs_f64),
        grace: Duration::from_secs_f64(grace.max(0.0)),
        no_build,
        profile: if release {
            "release".into()
        } else {
            default_profile().into()
        },
        echo: !quiet,
        workdir: std::env::current_dir()?,
    };
    let outcome = launcher::run(&graph, &manifests, &opts)?;
    eprintln!(
        "\n{:<16} {:<9} {:>8} {:<22} {:>10} {:>10} {:>8}",
        "node", "status", "restarts", "last exit", "sent", "received", "dropped"
    );
    for n in &outcome.nodes {
        let sent: u64 = n.outputs.values().map(|p| p.count).sum();
        let recv: u64 = n.inputs.values().map(|p| p.count).sum();
        let drop: u64 = n.inputs.values().map(|p| p.dropped).sum();
        let status = format!("{:?}", n.status).to_lowercase();
        eprintln!(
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
            eprintln!("logs: {}", dir.display());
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
