//! What a running launcher knows about its nodes, and the requests tools send it
//! (`gazeflow list`, `gazeflow restart`).

use gazeflow_node::{InputStats, OutputStats};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Life state of a node process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NodeStatus {
    /// Started, not yet past the barrier.
    Starting,
    /// Running.
    Running,
    /// Waiting to be restarted.
    Restarting,
    /// Exited successfully, not restarted.
    Finished,
    /// Exited with failure and not restarted (policy or limit).
    Failed,
    /// Stopped by the launcher.
    Stopped,
}

/// Per-port counters with rates.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PortView {
    /// Messages so far.
    pub count: u64,
    /// Messages per second over the last report interval.
    pub rate_hz: f64,
    /// Lost messages (inputs).
    pub dropped: u64,
    /// Rejected malformed messages (inputs).
    pub malformed: u64,
    /// One past the newest sequence received (inputs).
    #[serde(default)]
    pub next_sequence: u64,
}

/// One node as `gazeflow list` shows it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NodeView {
    /// Node id.
    pub id: String,
    /// Current process id.
    pub pid: Option<u32>,
    /// State.
    pub status: NodeStatus,
    /// Restarts so far.
    pub restarts: u32,
    /// Last exit, as text.
    pub last_exit: Option<String>,
    /// Outputs.
    pub outputs: BTreeMap<String, PortView>,
    /// Inputs.
    pub inputs: BTreeMap<String, PortView>,
    /// Log file.
    pub log: String,
}

/// A running graph as `gazeflow list` shows it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GraphView {
    /// Graph name.
    pub graph: String,
    /// Launcher pid.
    pub pid: u32,
    /// Seconds since start.
    pub uptime_s: f64,
    /// Nodes in file order.
    pub nodes: Vec<NodeView>,
}

/// A request from a tool on the control socket.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "t", rename_all = "snake_case")]
pub enum ToolRequest {
    /// Send a [`GraphView`].
    List,
    /// Replace one node's process, optionally with another program.
    Restart {
        /// Node id.
        node: String,
        /// New `path`, if swapping the node.
        path: Option<String>,
    },
}

/// Answer to a [`ToolRequest`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "t", rename_all = "snake_case")]
pub enum ToolReply {
    /// The graph.
    Graph(GraphView),
    /// Request accepted.
    Ok {
        /// What happened.
        message: String,
    },
    /// Request refused.
    Error {
        /// Why.
        message: String,
    },
}

/// Updates port views from a node's stats report received `dt_s` after the previous one.
pub fn apply_stats(
    view: &mut NodeView,
    outputs: &BTreeMap<String, OutputStats>,
    inputs: &BTreeMap<String, InputStats>,
    dt_s: f64,
) {
    let rate = |new: u64, old: u64| {
        if dt_s > 0.0 {
            new.saturating_sub(old) as f64 / dt_s
        } else {
            0.0
        }
    };
    for (name, s) in outputs {
        let v = view.outputs.entry(name.clone()).or_default();
        v.rate_hz = rate(s.sent, v.count);
        v.count = s.sent;
    }
    for (name, s) in inputs {
        let v = view.inputs.entry(name.clone()).or_default();
        v.rate_hz = rate(s.received, v.count);
        v.count = s.received;
        v.dropped = s.dropped;
        v.malformed = s.malformed;
        v.next_sequence = s.next_sequence;
    }
}
