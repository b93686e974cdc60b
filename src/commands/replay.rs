//! `gazeflow replay REC GRAPH`: a graph run with recorded nodes replaced by their recordings,
//! so downstream nodes (or a swapped one, via an overlay) run again on identical input.

use super::run::run_checked;
use crate::cli::{GraphArgs, RunArgs};
use crate::graph_load::load_checked;
use anyhow::{bail, Context, Result};
use gazeflow_node::Node;
use gazeflow_record::Recording;
use gazeflow_replay::{replay, take_outputs, ReplayOptions};
use std::collections::BTreeSet;
use std::path::Path;

/// Which graph nodes to replace: those owning `topics` when given, else every source node
/// (no inputs, not a recorder) that the recording has topics of.
fn chosen_nodes(
    graph: &gazeflow_graph::Graph,
    manifests: &gazeflow_graph::check::Manifests,
    recorded: &[String],
    topics: &[String],
) -> Result<BTreeSet<String>> {
    let owner = |t: &str| t.split_once('/').map(|(n, _)| n.to_string());
    if !topics.is_empty() {
        let mut nodes = BTreeSet::new();
        for t in topics {
            if !recorded.iter().any(|r| r == t) {
                bail!(
                    "--topics {t}: not in the recording (it has {})",
                    recorded.join(", ")
                );
            }
            let node = owner(t).with_context(|| format!("--topics {t}: not NODE/OUTPUT"))?;
            if graph.node(&node).is_none() {
                bail!("--topics {t}: the graph has no node `{node}` to stand in for");
            }
            nodes.insert(node);
        }
        return Ok(nodes);
    }
    let nodes: BTreeSet<String> = graph
        .nodes
        .iter()
        .filter(|n| n.inputs.is_empty())
        .filter(|n| !manifests.get(&n.id).is_some_and(|m| m.recorder))
        .filter(|n| {
            recorded
                .iter()
                .any(|t| owner(t).as_deref() == Some(n.id.as_str()))
        })
        .map(|n| n.id.clone())
        .collect();
    if nodes.is_empty() {
        bail!(
            "no source node of the graph has recorded topics (the recording has {}); name them with --topics",
            recorded.join(", ")
        );
    }
    Ok(nodes)
}

/// Entry point of `gazeflow replay`.
pub fn replay_command(
    recording: &Path,
    graph_args: &GraphArgs,
    run: &RunArgs,
    speed: f64,
    topics: &[String],
) -> Result<i32> {
    if !(speed >= 0.0 && speed.is_finite()) {
        bail!("--speed must be 0 (as fast as readers accept) or positive, got {speed}");
    }
    let rec = Recording::open(recording)?;
    let recorded: Vec<String> = rec.topics()?.into_iter().map(|t| t.name).collect();
    let Some((mut graph, manifests)) = load_checked(graph_args) else {
        return Ok(1);
    };
    let nodes = chosen_nodes(&graph, &manifests, &recorded, topics)?;
    let exe = std::env::current_exe()?;
    let file = std::fs::canonicalize(recording)?;
    for node in graph.nodes.iter_mut().filter(|n| nodes.contains(&n.id)) {
        tracing::info!("{} replays from {}", node.id, recording.display());
        node.path = exe.display().to_string();
        node.args = vec![
            "replay-node".into(),
            file.display().to_string(),
            "--speed".into(),
            speed.to_string(),
        ];
        if !topics.is_empty() {
            node.args.push("--topics".into());
            node.args.push(topics.join(","));
        }
        // Replaying again from the start after a crash would send duplicates: never restart.
        node.restart.mode = gazeflow_graph::RestartMode::Never;
    }
    run_checked(&graph, &manifests, graph_args, run)
}

/// The stand-in process: sends the recorded topics of the node its settings name.
pub fn replay_node(recording: &Path, speed: f64, topics: &[String]) -> Result<i32> {
    let mut node = Node::stand_in()?;
    let id = node.id().to_string();
    let rec = Recording::open(recording)?;
    let recorded = rec.topics()?;
    let outputs: Vec<String> = node.config().outputs.keys().cloned().collect();
    let mut streams = Vec::new();
    for out in outputs {
        let topic = format!("{id}/{out}");
        let selected = topics.is_empty() || topics.contains(&topic);
        if selected && recorded.iter().any(|t| t.name == topic) {
            streams.push((topic, out));
        } else if selected {
            tracing::info!("replay: {topic} is not in the recording; output `{out}` stays silent");
        }
    }
    let outputs = take_outputs(&mut node, &rec, &streams)?;
    let stats = replay(
        &mut node,
        &rec,
        outputs,
        &ReplayOptions { speed, limit: None },
    )?;
    let list: Vec<String> = stats.sent.iter().map(|(t, n)| format!("{t} {n}")).collect();
    tracing::info!(
        "replay: sent {} messages as {id} ({})",
        stats.total(),
        list.join(", ")
    );
    Ok(0)
}
