//! The typed graph: what a `dataflow.yaml` means once it is parsed and merged.

use crate::diag::Loc;
use crate::remote::{RemoteOpts, TlsFiles};
use gazeflow_msg::MessageKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A whole dataflow graph.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Graph {
    /// Graph name; namespaces its shared memory and its run directory.
    pub name: String,
    /// Directory the base graph file lives in; relative node paths resolve against it.
    pub base_dir: PathBuf,
    /// Machines nodes can be placed on.
    pub machines: BTreeMap<String, Machine>,
    /// Nodes in file order.
    pub nodes: Vec<NodeSpec>,
}

/// A machine and how its launcher reaches the others.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Machine {
    /// zenoh endpoints this machine listens on, e.g. `tcp/0.0.0.0:7447`.
    pub listen: Vec<String>,
    /// zenoh endpoints this machine connects to.
    pub connect: Vec<String>,
    /// Certificates for `tls/` endpoints.
    #[serde(default)]
    pub tls: Option<TlsFiles>,
    /// Position under `machines:` (the first one is home to nodes without `machine:`).
    #[serde(default)]
    pub order: usize,
    /// Where the machine was declared.
    #[serde(skip)]
    pub loc: Loc,
}

/// One node of the graph.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NodeSpec {
    /// Unique id; no `/`.
    pub id: String,
    /// Workspace node name, relative or absolute path, or a program on `PATH`.
    pub path: String,
    /// Arguments, one per list entry (never a shell string).
    pub args: Vec<String>,
    /// Extra environment variables.
    pub env: BTreeMap<String, String>,
    /// Typed node settings.
    pub params: serde_json::Map<String, serde_json::Value>,
    /// Inputs by name.
    pub inputs: BTreeMap<String, InputSpec>,
    /// Outputs the graph file lists (checked against the node's manifest).
    pub outputs: Vec<String>,
    /// What to do when the node exits.
    pub restart: RestartPolicy,
    /// Placement; `None` means the machine the launcher runs on.
    pub machine: Option<String>,
    /// CPUs the node may run on (empty = any). Putting a reader on its writer's CPU saves the
    /// cross-CPU wake-up (see BENCHMARKS.md).
    #[serde(default)]
    pub cpus: Vec<usize>,
    /// Where things were written, for diagnostics.
    #[serde(skip)]
    pub locs: NodeLocs,
}

/// Source positions inside a node entry.
#[derive(Debug, Clone, Default)]
pub struct NodeLocs {
    /// The `id` value.
    pub id: Loc,
    /// The `path` value.
    pub path: Loc,
    /// The `machine` value.
    pub machine: Loc,
    /// Each input's source value.
    pub inputs: BTreeMap<String, Loc>,
    /// Each listed output.
    pub outputs: BTreeMap<String, Loc>,
    /// Each param key.
    pub params: BTreeMap<String, Loc>,
}

/// Where an input reads from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Output `output` of node `node`.
    Node {
        /// Producing node id.
        node: String,
        /// Output name.
        output: String,
    },
    /// A built-in timer firing every `period_ns`.
    Timer {
        /// Period in nanoseconds.
        period_ns: u64,
    },
}

impl Source {
    /// The message kind a timer produces, or `None` for node outputs (known from manifests).
    pub fn timer_kind(&self) -> Option<MessageKind> {
        matches!(self, Source::Timer { .. }).then_some(MessageKind::Tick)
    }
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::Node { node, output } => write!(f, "{node}/{output}"),
            Source::Timer { period_ns } => write!(f, "gazeflow/timer/nanos/{period_ns}"),
        }
    }
}

/// What an input does when its queue is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum QueuePolicy {
    /// Replace the oldest queued message (counted as a drop).
    #[default]
    DropOldest,
    /// Make the writer wait (no loss; can slow the writer).
    Block,
}

/// One input of a node.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputSpec {
    /// Where it reads from.
    pub source: Source,
    /// Messages queued before the policy applies.
    pub queue_size: usize,
    /// Whether the graph file set `queue_size`; if not, it is sized by the message kind's
    /// bytes once the kinds are known ([`crate::check::size_queues`]).
    #[serde(default)]
    pub queue_set: bool,
    /// Overflow policy.
    pub policy: QueuePolicy,
    /// Codec and reliability when the writer runs on another machine.
    #[serde(default)]
    pub remote: RemoteOpts,
}

/// Default queue size of an input.
pub const DEFAULT_QUEUE_SIZE: usize = 4;
/// Largest queue an input may ask for: iceoryx2 reserves every slot up front, per reader.
pub const MAX_QUEUE_SIZE: usize = 1024;
/// Shortest timer period (10 us): below that a node does nothing but wake.
pub const MIN_TIMER_NS: u64 = 10_000;
/// Longest timer period (24 h).
pub const MAX_TIMER_NS: u64 = 24 * 3_600_000_000_000;
/// Most restarts a policy may allow.
pub const MAX_RESTARTS: u64 = 1_000_000;
/// Longest restart back-off (an hour).
pub const MAX_BACKOFF_MS: u64 = 3_600_000;

/// When the launcher restarts a node that exited.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RestartMode {
    /// Never restart.
    #[default]
    Never,
    /// Restart after a non-zero exit or a signal.
    OnFailure,
    /// Restart whenever it exits, unless the graph is stopping.
    Always,
}

/// Restart policy with bounded retries and exponential back-off, so a crash loop never hangs
/// the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RestartPolicy {
    /// When to restart.
    pub mode: RestartMode,
    /// Restarts allowed before the node is given up (the rest of the graph keeps running).
    pub max_restarts: u32,
    /// First back-off delay.
    pub backoff_ms: u64,
    /// Back-off cap (delay doubles per restart).
    pub max_backoff_ms: u64,
}

impl Default for RestartPolicy {
    fn default() -> Self {
        Self {
            mode: RestartMode::Never,
            max_restarts: 5,
            backoff_ms: 200,
            max_backoff_ms: 5000,
        }
    }
}

impl RestartPolicy {
    /// Delay before restart number `n` (0-based).
    pub fn backoff(&self, n: u32) -> std::time::Duration {
        let ms = self
            .backoff_ms
            .saturating_mul(1u64 << n.min(20))
            .min(self.max_backoff_ms.max(self.backoff_ms));
        std::time::Duration::from_millis(ms)
    }
}

impl Graph {
    /// The node with id `id`.
    pub fn node(&self, id: &str) -> Option<&NodeSpec> {
        self.nodes.iter().find(|n| n.id == id)
    }

    /// Every `(reader node, input name, input)` reading from `node`'s `output`.
    pub fn readers_of<'a>(
        &'a self,
        node: &'a str,
        output: &'a str,
    ) -> impl Iterator<Item = (&'a NodeSpec, &'a str, &'a InputSpec)> + 'a {
        self.nodes.iter().flat_map(move |n| {
            n.inputs
                .iter()
                .filter_map(move |(name, input)| match &input.source {
                    Source::Node {
                        node: src,
                        output: out,
                    } if src == node && out == output => Some((n, name.as_str(), input)),
                    _ => None,
                })
        })
    }
}
