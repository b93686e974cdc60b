//! Placing nodes on machines: which machine runs a node, which edges cross machines, and the
//! graph one machine's launcher runs — its own nodes plus one bridge node that carries every
//! crossing edge over zenoh. Readers of a remote output keep reading the writer's own service
//! name, which the bridge publishes on, so nodes never know where an input comes from.

use crate::manifest::Manifests;
use crate::remote::{key_expr, parse_endpoint, BridgeParams, EgressEdge, IngressEdge, Reliability};
use crate::runtime::{service_name, service_settings, NodeConfig};
use crate::spec::{Graph, InputSpec, NodeSpec, QueuePolicy, RestartMode, RestartPolicy, Source};
use std::collections::BTreeMap;

/// Workspace node that carries a machine's crossing edges.
pub const BRIDGE_PATH: &str = "remote-bridge";

/// Id of machine `machine`'s bridge (`.` never appears in user ids, so it cannot collide).
pub fn bridge_id(machine: &str) -> String {
    format!("remote.{machine}")
}

/// Whether `id` names a bridge the launcher added.
pub fn is_bridge(id: &str) -> bool {
    id.starts_with("remote.")
}

/// The machine a node runs on: its `machine:`, else the first machine declared; `None` when
/// the graph declares no machines.
pub fn machine_of<'a>(graph: &'a Graph, node: &'a NodeSpec) -> Option<&'a str> {
    node.machine.as_deref().or_else(|| {
        graph
            .machines
            .iter()
            .min_by_key(|(_, m)| m.order)
            .map(|(name, _)| name.as_str())
    })
}

/// Name of one machine's part of a graph: it namespaces shared memory and the run folder, so
/// two machines' launchers can share a host (network namespaces share `/dev/shm`). Graph and
/// machine names never hold `-`, so `a-b_c` and `a_b-c` cannot be mistaken for each other.
pub fn instance_name(graph: &str, machine: &str) -> String {
    format!("{graph}-{machine}")
}

/// How an input wants its stream carried: explicit, else from its queue policy.
pub fn reliability_of(input: &InputSpec) -> Reliability {
    input.remote.reliability.unwrap_or(match input.policy {
        QueuePolicy::Block => Reliability::Reliable,
        QueuePolicy::DropOldest => Reliability::Latest,
    })
}

/// One stream crossing machines: an output, a codec, and every reader elsewhere.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CrossingEdge {
    /// Writer node.
    pub node: String,
    /// Its output.
    pub output: String,
    /// Writer's machine.
    pub from: String,
    /// Readers as (machine, node, input).
    pub readers: Vec<(String, String, String)>,
    /// Codec every reader asked for.
    pub codec: crate::remote::Codec,
    /// Reliable if any reader asked for it.
    pub reliability: Reliability,
    /// Largest queue of the readers.
    pub queue_size: usize,
}

impl CrossingEdge {
    /// The key expression of this stream.
    pub fn key(&self, graph: &str) -> String {
        key_expr(graph, &self.node, &self.output, self.codec.name())
    }

    /// Name of the bridge port carrying it: `node.output` (+ `.codec` unless raw, on the
    /// sending side, where one output may leave in two codecs).
    pub fn port(&self) -> String {
        format!("{}.{}", self.node, self.output)
    }
}

/// Every stream that crosses machines, one per (output, codec).
pub fn crossing_edges(graph: &Graph) -> Vec<CrossingEdge> {
    let mut edges: Vec<CrossingEdge> = Vec::new();
    for reader in &graph.nodes {
        let Some(to) = machine_of(graph, reader) else {
            return Vec::new();
        };
        for (input_name, input) in &reader.inputs {
            let Source::Node { node, output } = &input.source else {
                continue;
            };
            let Some(writer) = graph.node(node) else {
                continue;
            };
            let Some(from) = machine_of(graph, writer) else {
                continue;
            };
            if from == to {
                continue;
            }
            let codec = input.remote.codec;
            let rel = reliability_of(input);
            let entry = (to.to_string(), reader.id.clone(), input_name.clone());
            match edges
                .iter_mut()
                .find(|e| &e.node == node && &e.output == output && e.codec == codec)
            {
                Some(e) => {
                    e.readers.push(entry);
                    e.queue_size = e.queue_size.max(input.queue_size);
                    if rel == Reliability::Reliable {
                        e.reliability = Reliability::Reliable;
                    }
                }
                None => edges.push(CrossingEdge {
                    node: node.clone(),
                    output: output.clone(),
                    from: from.to_string(),
                    readers: vec![entry],
                    codec,
                    reliability: rel,
                    queue_size: input.queue_size,
                }),
            }
        }
    }
    edges
}

/// What one machine's launcher runs.
#[derive(Debug, Clone)]
pub struct MachinePlan {
    /// This machine's nodes, plus its bridge when any edge crosses; named by
    /// [`instance_name`].
    pub local: Graph,
    /// The bridge's settings, when it has one.
    pub bridge: Option<BridgeParams>,
}

/// Why a machine's part of a graph cannot be planned.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// `--machine` on a graph without `machines:`.
    #[error("`--machine {0}`: the graph declares no `machines:`")]
    NoMachines(String),
    /// `--machine` names a machine the graph does not declare.
    #[error("no machine `{machine}` in the graph (it declares {known})")]
    UnknownMachine {
        /// The name given.
        machine: String,
        /// The machines there are.
        known: String,
    },
    /// One output read on one machine with two codecs (one ingress stream each is not built).
    #[error("`{output}` is read on machine `{machine}` with two codecs; give its readers there the same `codec`")]
    TwoCodecs {
        /// `node/output`.
        output: String,
        /// The reading machine.
        machine: String,
    },
    /// The launcher's settings have no entry for this machine's bridge (a bug).
    #[error("internal: no settings for the bridge of machine `{0}`")]
    NoBridgeSettings(String),
    /// The bridge's parameters could not be serialised (a bug).
    #[error("internal: bridge parameters: {0}")]
    BridgeParams(#[source] serde_json::Error),
}

/// Plans machine `machine`'s part of `graph` (checked already).
pub fn plan_machine(
    graph: &Graph,
    machine: &str,
    start_wait_s: f64,
) -> Result<MachinePlan, PlanError> {
    known_machine(graph, machine)?;
    let mut local = graph.clone();
    local.name = instance_name(&graph.name, machine);
    local
        .nodes
        .retain(|n| machine_of(graph, n) == Some(machine));
    block_reliable_readers(graph, machine, &mut local);
    let edges = crossing_edges(graph);
    let mut bridge = bridge_node(machine);
    let mut egress = Vec::new();
    let mut ingress = Vec::new();
    let mut peers: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for e in &edges {
        if e.from == machine {
            let input = format!("{}.{}", e.port(), e.codec.name());
            bridge.inputs.insert(input.clone(), egress_input(e));
            let mut to: Vec<String> = e.readers.iter().map(|r| r.0.clone()).collect();
            to.sort();
            to.dedup();
            for m in &to {
                peers.entry(m.clone()).or_default();
            }
            egress.push(EgressEdge {
                input,
                key: e.key(&graph.name),
                codec: e.codec,
                reliability: e.reliability,
                kind: String::new(),
                to,
            });
        }
        if e.readers.iter().any(|r| r.0 == machine) {
            if ingress.iter().any(|i: &IngressEdge| i.output == e.port()) {
                return Err(PlanError::TwoCodecs {
                    output: format!("{}/{}", e.node, e.output),
                    machine: machine.to_string(),
                });
            }
            peers.entry(e.from.clone()).or_default();
            bridge.outputs.push(e.port());
            ingress.push(IngressEdge {
                output: e.port(),
                key: e.key(&graph.name),
                codec: e.codec,
                reliability: e.reliability,
                from: e.from.clone(),
            });
        }
    }
    for (peer, dials) in peers.iter_mut() {
        *dials = dial_endpoints(graph, machine, peer);
    }
    if egress.is_empty() && ingress.is_empty() {
        return Ok(MachinePlan {
            local,
            bridge: None,
        });
    }
    let params = BridgeParams {
        graph: graph.name.clone(),
        machine: machine.to_string(),
        zenoh: crate::zenoh_config::zenoh_config(graph, machine),
        egress,
        ingress,
        peers,
        start_wait_s,
        give_up_s: crate::remote::DEFAULT_GIVE_UP_S,
    };
    local.nodes.insert(0, bridge);
    Ok(MachinePlan {
        local,
        bridge: Some(params),
    })
}

/// `machine` is one of the graph's, or the error names those it has.
fn known_machine(graph: &Graph, machine: &str) -> Result<(), PlanError> {
    if graph.machines.contains_key(machine) {
        return Ok(());
    }
    let names: Vec<&str> = graph.machines.keys().map(String::as_str).collect();
    Err(if names.is_empty() {
        PlanError::NoMachines(machine.to_string())
    } else {
        PlanError::UnknownMachine {
            machine: machine.to_string(),
            known: names.join(", "),
        }
    })
}

/// The bridge node of `machine`, without ports yet: always restarted, quickly.
fn bridge_node(machine: &str) -> NodeSpec {
    NodeSpec {
        id: bridge_id(machine),
        path: BRIDGE_PATH.into(),
        args: Vec::new(),
        env: BTreeMap::new(),
        params: serde_json::Map::new(),
        inputs: BTreeMap::new(),
        outputs: Vec::new(),
        restart: RestartPolicy {
            mode: RestartMode::Always,
            max_restarts: 1000,
            backoff_ms: 200,
            max_backoff_ms: 2000,
        },
        machine: Some(machine.to_string()),
        cpus: Vec::new(),
        locs: Default::default(),
    }
}

/// Readers here of a `reliable` stream written on another machine block their local writer
/// (this machine's bridge) instead of dropping the oldest, so "no loss while linked" holds up
/// to the node itself and not only across the wire; the bridge's input on the writer's
/// machine blocks the same way ([`egress_input`]).
fn block_reliable_readers(graph: &Graph, machine: &str, local: &mut Graph) {
    for reader in &mut local.nodes {
        for input in reader.inputs.values_mut() {
            let Source::Node { node, .. } = &input.source else {
                continue;
            };
            let remote = graph
                .node(node)
                .and_then(|w| machine_of(graph, w))
                .is_some_and(|m| m != machine);
            if remote && reliability_of(input) == Reliability::Reliable {
                input.policy = QueuePolicy::Block;
            }
        }
    }
}

/// The bridge's input reading an edge that leaves: reliable edges keep their queue and block,
/// latest ones hold two and drop the oldest.
fn egress_input(e: &CrossingEdge) -> InputSpec {
    let (queue_size, policy) = match e.reliability {
        Reliability::Reliable => (e.queue_size.max(2), QueuePolicy::Block),
        Reliability::Latest => (2, QueuePolicy::DropOldest),
    };
    InputSpec {
        source: Source::Node {
            node: e.node.clone(),
            output: e.output.clone(),
        },
        queue_size,
        queue_set: true,
        policy,
        remote: Default::default(),
    }
}

/// The endpoints `machine` dials that reach `peer`: those whose port matches one `peer`
/// listens on (with its host, or any host when `peer` listens on every address).
fn dial_endpoints(graph: &Graph, machine: &str, peer: &str) -> Vec<String> {
    let (Some(me), Some(them)) = (graph.machines.get(machine), graph.machines.get(peer)) else {
        return Vec::new();
    };
    me.connect
        .iter()
        .filter(|c| {
            let Ok(c) = parse_endpoint(c) else {
                return false;
            };
            them.listen
                .iter()
                .filter_map(|l| parse_endpoint(l).ok())
                .any(|l| {
                    l.port == c.port && (l.host == c.host || l.host == "0.0.0.0" || l.host == "::")
                })
        })
        .cloned()
        .collect()
}

/// Completes the bridge's settings after [`crate::runtime::plan`] ran on the local graph:
/// each ingress output takes the remote writer's service name, type and the local readers'
/// service settings; each egress edge learns its message type.
pub fn finish_bridge_config(
    plan: &MachinePlan,
    graph: &Graph,
    manifests: &Manifests,
    configs: &mut BTreeMap<String, NodeConfig>,
) -> Result<(), PlanError> {
    let Some(params) = &plan.bridge else {
        return Ok(());
    };
    let Some(cfg) = configs.get_mut(&bridge_id(&params.machine)) else {
        return Err(PlanError::NoBridgeSettings(params.machine.clone()));
    };
    let kind_of = |node: &str, output: &str| {
        manifests
            .get(node)
            .and_then(|m| m.outputs.get(output))
            .map(|p| p.kind.clone())
            .unwrap_or_else(|| "bytes".into())
    };
    let mut params = params.clone();
    for e in &mut params.egress {
        if let Some(input) = cfg.inputs.get(&e.input) {
            e.kind = input.kind.clone();
        }
    }
    for edge in crossing_edges(graph) {
        let Some(out) = cfg.outputs.get_mut(&edge.port()) else {
            continue;
        };
        out.service = service_name(&edge.node, &edge.output);
        out.kind = kind_of(&edge.node, &edge.output);
        out.service_settings = service_settings(&plan.local, &edge.node, &edge.output);
    }
    let value = serde_json::to_value(&params).map_err(PlanError::BridgeParams)?;
    if let serde_json::Value::Object(map) = value {
        cfg.params = map;
    }
    Ok(())
}
