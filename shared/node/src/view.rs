//! The graph as a running launcher knows it, and its answers to tools (`gazeflow list`,
//! `gazeflow restart`, a node that shows the graph's health): the replies of the control
//! protocol, typed on both sides, beside its requests ([`crate::proto::ToolRequest`]).

use crate::{InputStats, OutputStats};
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
    /// Messages so far in this run (all processes of the node, across restarts).
    pub count: u64,
    /// Messages per second over the last report interval.
    pub rate_hz: f64,
    /// Lost messages (inputs), across restarts.
    pub dropped: u64,
    /// Rejected malformed messages (inputs), across restarts.
    pub malformed: u64,
    /// Rejected messages written by another process than the input's source, across restarts.
    #[serde(default)]
    pub foreign: u64,
    /// One past the newest sequence received (inputs), current process.
    #[serde(default)]
    pub next_sequence: u64,
    /// (count, dropped, malformed, foreign) of the node's earlier processes.
    #[serde(skip)]
    earlier: [u64; 4],
    /// The last report of the current process.
    #[serde(skip)]
    last: [u64; 4],
}

impl PortView {
    /// Takes one report `[count, dropped, malformed, foreign]` of the current process; a count
    /// lower than the last one means the node restarted, so the old process's totals are
    /// carried over. Totals saturate rather than wrap.
    fn update(&mut self, raw: [u64; 4], dt_s: f64) {
        if raw[0] < self.last[0] {
            for (e, l) in self.earlier.iter_mut().zip(self.last) {
                *e = e.saturating_add(l);
            }
            self.last = [0; 4];
        }
        self.rate_hz = if dt_s > 0.0 {
            (raw[0] - self.last[0]) as f64 / dt_s
        } else {
            0.0
        };
        self.last = raw;
        self.count = self.earlier[0].saturating_add(raw[0]);
        self.dropped = self.earlier[1].saturating_add(raw[1]);
        self.malformed = self.earlier[2].saturating_add(raw[2]);
        self.foreign = self.earlier[3].saturating_add(raw[3]);
    }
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
    /// The node's own state line (a bridge: its links to the other machines).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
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

/// Answer to a [`crate::proto::ToolRequest`].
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
    for (name, s) in outputs {
        view.outputs
            .entry(name.clone())
            .or_default()
            .update([s.sent, 0, 0, 0], dt_s);
    }
    for (name, s) in inputs {
        let v = view.inputs.entry(name.clone()).or_default();
        v.update([s.received, s.dropped, s.malformed, s.foreign], dt_s);
        v.next_sequence = s.next_sequence;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn totals_survive_a_restart_and_rates_do_not_go_negative() {
        let mut v = PortView::default();
        v.update([10, 1, 0, 0], 1.0);
        v.update([30, 2, 0, 0], 1.0);
        assert_eq!((v.count, v.dropped, v.rate_hz), (30, 2, 20.0));
        v.update([5, 0, 1, 2], 1.0); // the process restarted
        assert_eq!(
            (v.count, v.dropped, v.malformed, v.foreign, v.rate_hz),
            (35, 2, 1, 2, 5.0)
        );
        v.update([15, 0, 1, 2], 0.5);
        assert_eq!((v.count, v.rate_hz), (45, 20.0));
        v.update([u64::MAX, u64::MAX, 0, 0], 0.5);
        assert_eq!(v.count, u64::MAX, "totals saturate");
    }
}
