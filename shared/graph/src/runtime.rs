//! The contract between the launcher and a node process: the settings a node receives in
//! `GAZEFLOW_NODE_CONFIG` (JSON), computed from the whole graph so that every participant of a
//! shared-memory service agrees on its settings.

use crate::manifest::{Manifest, Manifests};
use crate::spec::{Graph, InputSpec, NodeSpec, QueuePolicy, Source};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Environment variable that carries a node's [`NodeConfig`] (JSON, or `@FILE` to read it).
pub const CONFIG_ENV: &str = "GAZEFLOW_NODE_CONFIG";

/// Readers a service admits beyond the graph's own (tools, a node replaced while running).
pub const SPARE_READERS: usize = 2;

/// Settings every participant of one output's service must share.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ServiceSettings {
    /// Largest queue of any reader.
    pub max_queue: usize,
    /// Readers admitted.
    pub max_readers: usize,
    /// Whether any reader asked for back-pressure.
    pub block: bool,
}

/// One input as the node sees it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputConfig {
    /// Where it reads from.
    pub source: Source,
    /// Shared-memory service (node sources only).
    pub service: Option<String>,
    /// Message type name.
    pub kind: String,
    /// Queue length.
    pub queue_size: usize,
    /// Overflow policy.
    pub policy: QueuePolicy,
    /// Settings of the service read from.
    pub service_settings: ServiceSettings,
}

/// One output as the node sees it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutputConfig {
    /// Shared-memory service written to.
    pub service: String,
    /// Message type name.
    pub kind: String,
    /// Settings of that service.
    pub service_settings: ServiceSettings,
}

/// Everything a node process needs to join its graph.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NodeConfig {
    /// Graph name (shared-memory namespace).
    pub graph: String,
    /// This node's id.
    pub node_id: String,
    /// Params with manifest defaults applied.
    pub params: serde_json::Map<String, serde_json::Value>,
    /// Inputs by name.
    pub inputs: BTreeMap<String, InputConfig>,
    /// Outputs by name.
    pub outputs: BTreeMap<String, OutputConfig>,
    /// Launcher control socket; `None` when started by hand.
    pub control: Option<PathBuf>,
}

/// Service name of `node`'s `output` (the one place it is made; see `docs/wire.md`).
pub fn service_name(node: &str, output: &str) -> String {
    format!("gazeflow/{node}/{output}")
}

/// Settings of the service behind `node`'s `output`, from all its readers.
pub fn service_settings(graph: &Graph, node: &str, output: &str) -> ServiceSettings {
    let mut s = ServiceSettings {
        max_queue: 1,
        max_readers: SPARE_READERS,
        block: false,
    };
    for (_, _, input) in graph.readers_of(node, output) {
        s.max_queue = s.max_queue.max(input.queue_size);
        s.max_readers += 1;
        s.block |= input.policy == QueuePolicy::Block;
    }
    s
}

/// The outputs of `node`: those its manifest declares and those the graph wires.
fn outputs_of(
    graph: &Graph,
    node: &NodeSpec,
    manifest: Option<&Manifest>,
) -> BTreeMap<String, OutputConfig> {
    let mut names: Vec<String> = manifest
        .map(|m| m.outputs.keys().cloned().collect())
        .unwrap_or_default();
    names.extend(node.outputs.iter().cloned());
    names.sort();
    names.dedup();
    names
        .into_iter()
        .map(|name| {
            let kind = manifest
                .and_then(|m| m.outputs.get(&name))
                .map(|p| p.kind.clone())
                .unwrap_or_else(|| "bytes".into());
            let cfg = OutputConfig {
                service: service_name(&node.id, &name),
                kind,
                service_settings: service_settings(graph, &node.id, &name),
            };
            (name, cfg)
        })
        .collect()
}

/// One input's settings. An input the node does not declare (a recorder's) takes the kind its
/// source sends, so the node learns what it records.
fn input_config(
    graph: &Graph,
    manifests: &Manifests,
    manifest: Option<&Manifest>,
    name: &str,
    input: &InputSpec,
) -> InputConfig {
    let source_kind = || match &input.source {
        Source::Node { node: src, output } => manifests
            .get(src)
            .and_then(|m| m.outputs.get(output))
            .map(|p| p.kind.clone()),
        Source::Timer { .. } => Some("tick".into()),
    };
    let kind = manifest
        .and_then(|m| m.inputs.get(name))
        .map(|p| p.kind.clone())
        .or_else(source_kind)
        .unwrap_or_else(|| "bytes".into());
    let (service, settings) = match &input.source {
        Source::Node { node: src, output } => (
            Some(service_name(src, output)),
            service_settings(graph, src, output),
        ),
        Source::Timer { .. } => (
            None,
            ServiceSettings {
                max_queue: 1,
                max_readers: 1,
                block: false,
            },
        ),
    };
    InputConfig {
        source: input.source.clone(),
        service,
        kind,
        queue_size: input.queue_size,
        policy: input.policy,
        service_settings: settings,
    }
}

/// Computes every node's config. Nodes missing from `manifests` get only what the graph says.
pub fn plan(
    graph: &Graph,
    manifests: &Manifests,
    control: Option<PathBuf>,
) -> BTreeMap<String, NodeConfig> {
    let mut out = BTreeMap::new();
    for node in &graph.nodes {
        let manifest = manifests.get(&node.id);
        let inputs = node
            .inputs
            .iter()
            .map(|(name, input)| {
                let cfg = input_config(graph, manifests, manifest, name, input);
                (name.clone(), cfg)
            })
            .collect();
        let params = match manifest {
            Some(m) => m.resolve_params(&node.params),
            None => node.params.clone(),
        };
        out.insert(
            node.id.clone(),
            NodeConfig {
                graph: graph.name.clone(),
                node_id: node.id.clone(),
                params,
                inputs,
                outputs: outputs_of(graph, node, manifest),
                control: control.clone(),
            },
        );
    }
    out
}
