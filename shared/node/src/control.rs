//! The control channel between a node and its launcher: a Unix socket carrying JSON lines.
//!
//! Node → launcher: `hello` once its ports exist, then `stats` every half second.
//! Launcher → node: `go` (the start-up barrier opened) and `closed` (an upstream node finished,
//! so the input ends once drained). Losing the launcher never stops a node by itself.

use crate::error::NodeError;
use crate::signals;
use crate::stats::{InputCounters, OutputCounters};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Write};
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Message types of the control protocol, shared with the launcher.
pub mod proto {
    use crate::stats::{InputStats, OutputStats};
    use serde::{Deserialize, Serialize};
    use std::collections::BTreeMap;

    /// What a node tells its launcher.
    #[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
    #[serde(tag = "t", rename_all = "snake_case")]
    pub enum NodeToLauncher {
        /// Ports are created; waiting for `go`.
        Hello {
            /// Node id.
            node: String,
            /// Process id.
            pid: u32,
        },
        /// Answer to `connect`: every input is attached to its writers.
        Connected {
            /// Node id.
            node: String,
        },
        /// Counters since start.
        Stats {
            /// Node id.
            node: String,
            /// Per output.
            outputs: BTreeMap<String, OutputStats>,
            /// Per input.
            inputs: BTreeMap<String, InputStats>,
            /// A line of state for `gazeflow list` (a bridge: which machines are linked).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            note: Option<String>,
        },
        /// The stream of output `output` ended although the node goes on (a bridge's remote
        /// writer finished): its readers should end their inputs.
        OutputClosed {
            /// Node id.
            node: String,
            /// Output name.
            output: String,
        },
        /// The node is about to exit: it keeps its outputs alive until the launcher says
        /// `drained`, because iceoryx2 discards a writer's queued samples when it goes away.
        Finishing {
            /// Node id.
            node: String,
            /// Per output: how many messages were sent (the next sequence).
            outputs: BTreeMap<String, u64>,
        },
    }

    /// What the launcher tells a node.
    #[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
    #[serde(tag = "t", rename_all = "snake_case")]
    pub enum LauncherToNode {
        /// Every node has created its ports: attach inputs to their writers, then say
        /// `connected`.
        Connect,
        /// Every node is ready: start sending.
        Go,
        /// The node feeding `input` has finished.
        Closed {
            /// Input name.
            input: String,
        },
        /// Every reader has taken what this node sent (or is gone): it may exit.
        Drained,
    }

    /// A request from a tool (`gazeflow list`, `restart`, a node that shows the graph's
    /// health) on the control socket; answered with one JSON line.
    #[derive(Debug, Clone, Serialize, Deserialize)]
    #[serde(tag = "t", rename_all = "snake_case")]
    pub enum ToolRequest {
        /// Send the graph's state (the launcher's `GraphView`: nodes, status, port rates).
        List,
        /// Replace one node's process, optionally with another program.
        Restart {
            /// Node id.
            node: String,
            /// New `path`, if swapping the node.
            path: Option<String>,
        },
    }
}

use crate::view::{GraphView, ToolReply};
use proto::{LauncherToNode, NodeToLauncher, ToolRequest};

/// Asks the launcher at `socket` for the graph's state, as `gazeflow list --json` prints it
/// (the graph, its uptime, every node with status, restarts and port counters). Waits at most
/// `timeout` for the answer.
pub fn graph_state(socket: &Path, timeout: Duration) -> Result<GraphView, NodeError> {
    let io = |source| NodeError::ControlIo {
        socket: socket.display().to_string(),
        source,
    };
    let mut stream = UnixStream::connect(socket).map_err(io)?;
    stream.set_read_timeout(Some(timeout)).map_err(io)?;
    stream.set_write_timeout(Some(timeout)).map_err(io)?;
    let mut line =
        serde_json::to_string(&ToolRequest::List).map_err(|source| NodeError::ControlMessage {
            what: "the list request",
            source,
        })?;
    line.push('\n');
    stream.write_all(line.as_bytes()).map_err(io)?;
    let mut answer = String::new();
    BufReader::new(stream).read_line(&mut answer).map_err(io)?;
    match serde_json::from_str::<ToolReply>(&answer) {
        Ok(ToolReply::Graph(view)) => Ok(view),
        Ok(_) => Err(NodeError::Control(format!(
            "launcher refused: {}",
            answer.trim()
        ))),
        Err(source) => Err(NodeError::ControlMessage {
            what: "the launcher's answer",
            source,
        }),
    }
}

/// Per-input "upstream finished" flags set by the control thread.
pub type ClosedFlags = BTreeMap<String, Arc<AtomicBool>>;

/// How long a finishing node waits for its readers to drain what it sent.
const DRAIN_TIMEOUT: Duration = Duration::from_secs(10);

/// Reads the launcher's lines until `go`, attaching the inputs on `connect`; false when a stop
/// was requested first.
fn wait_for_go(
    reader: &mut BufReader<UnixStream>,
    writer: &mut UnixStream,
    node: &str,
    closed: &ClosedFlags,
    attach: &dyn Fn(),
    fail: &dyn Fn(std::io::Error) -> NodeError,
) -> Result<bool, NodeError> {
    loop {
        if signals::stop_requested() {
            return Ok(false);
        }
        let mut line = String::new();
        reader
            .get_mut()
            .set_read_timeout(Some(Duration::from_millis(200)))
            .map_err(fail)?;
        match reader.read_line(&mut line) {
            Ok(0) => {
                return Err(NodeError::Control(
                    "launcher closed the control socket before start".into(),
                ))
            }
            Ok(_) => match serde_json::from_str::<LauncherToNode>(&line) {
                Ok(LauncherToNode::Connect) => {
                    attach();
                    let connected = NodeToLauncher::Connected {
                        node: node.to_string(),
                    };
                    send(writer, &connected).map_err(fail)?;
                }
                Ok(LauncherToNode::Go) => return Ok(true),
                Ok(LauncherToNode::Closed { input }) => mark_closed(closed, &input),
                Ok(LauncherToNode::Drained) => {}
                Err(e) => tracing::warn!("ignoring bad control message: {e}"),
            },
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => return Err(fail(e)),
        }
    }
}

/// The two threads of a started node: counters every 500 ms, and the launcher's later lines
/// (an input's writer finished, everything sent was drained).
fn spawn_threads(
    reporter: Arc<Reporter>,
    mut reader: BufReader<UnixStream>,
    closed: ClosedFlags,
    drained: Arc<AtomicBool>,
) -> Result<(), NodeError> {
    std::thread::Builder::new()
        .name("gazeflow-stats".into())
        .spawn(move || {
            while reporter.report() {
                std::thread::sleep(Duration::from_millis(500));
            }
        })
        .map_err(|source| NodeError::ControlIo {
            socket: "the stats thread".into(),
            source,
        })?;
    std::thread::Builder::new()
        .name("gazeflow-control".into())
        .spawn(move || {
            let mut line = String::new();
            while matches!(reader.read_line(&mut line), Ok(n) if n > 0) {
                match serde_json::from_str(&line) {
                    Ok(LauncherToNode::Closed { input }) => mark_closed(&closed, &input),
                    Ok(LauncherToNode::Drained) => drained.store(true, Ordering::SeqCst),
                    _ => {}
                }
                line.clear();
            }
        })
        .map_err(|source| NodeError::ControlIo {
            socket: "the control thread".into(),
            source,
        })?;
    Ok(())
}

/// Connects, says hello, attaches the inputs on `connect` (calling `attach`), waits for `go`,
/// then keeps reporting in a background thread.
pub fn join(
    socket: &Path,
    node: &str,
    outputs: BTreeMap<String, Arc<OutputCounters>>,
    inputs: BTreeMap<String, Arc<InputCounters>>,
    closed: ClosedFlags,
    attach: &dyn Fn(),
) -> Result<Option<Arc<Reporter>>, NodeError> {
    let fail = |source| NodeError::ControlIo {
        socket: socket.display().to_string(),
        source,
    };
    let stream = UnixStream::connect(socket).map_err(fail)?;
    let mut writer = stream.try_clone().map_err(fail)?;
    let hello = NodeToLauncher::Hello {
        node: node.to_string(),
        pid: std::process::id(),
    };
    send(&mut writer, &hello).map_err(fail)?;
    let mut reader = BufReader::new(stream);
    if !wait_for_go(&mut reader, &mut writer, node, &closed, attach, &fail)? {
        return Ok(None);
    }
    let _ = reader.get_mut().set_read_timeout(None);
    let drained = Arc::new(AtomicBool::new(false));
    let reporter = Arc::new(Reporter {
        node: node.to_string(),
        writer: Mutex::new(writer),
        outputs,
        inputs,
        drained: drained.clone(),
        note: Mutex::new(None),
    });
    spawn_threads(reporter.clone(), reader, closed, drained)?;
    Ok(Some(reporter))
}

/// Sends counters to the launcher: periodically, and once more when the node ends, so the
/// launcher's totals are exact.
pub struct Reporter {
    node: String,
    writer: Mutex<UnixStream>,
    outputs: BTreeMap<String, Arc<OutputCounters>>,
    inputs: BTreeMap<String, Arc<InputCounters>>,
    drained: Arc<AtomicBool>,
    note: Mutex<Option<String>>,
}

impl Reporter {
    /// Before output `name` goes away: final counters, then wait (bounded) until its readers
    /// have consumed what it sent, so the last messages of a finishing source are not lost.
    /// `next_sequence` is one past the last message's sequence.
    pub fn drain(&self, name: &str, next_sequence: u64) {
        self.report();
        if signals::stop_requested() {
            return;
        }
        let sent = next_sequence;
        let any = self
            .outputs
            .get(name)
            .is_some_and(|c| c.snapshot().sent > 0);
        if !any {
            return;
        }
        self.drained.store(false, Ordering::SeqCst);
        let outputs = BTreeMap::from([(name.to_string(), sent)]);
        let msg = NodeToLauncher::Finishing {
            node: self.node.clone(),
            outputs,
        };
        let sent = match self.writer.lock() {
            Ok(mut w) => send(&mut w, &msg).is_ok(),
            Err(_) => false,
        };
        let deadline = std::time::Instant::now() + DRAIN_TIMEOUT;
        while sent && !self.drained.load(Ordering::SeqCst) && std::time::Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Sets the state line shown by `gazeflow list`.
    pub fn set_note(&self, note: Option<String>) {
        if let Ok(mut n) = self.note.lock() {
            *n = note;
        }
    }

    /// Tells the launcher that output `name`'s stream ended.
    pub fn output_closed(&self, name: &str) {
        self.report();
        let msg = NodeToLauncher::OutputClosed {
            node: self.node.clone(),
            output: name.to_string(),
        };
        if let Ok(mut w) = self.writer.lock() {
            let _ = send(&mut w, &msg);
        }
    }

    /// Sends one report; false once the launcher is gone.
    pub fn report(&self) -> bool {
        let msg = NodeToLauncher::Stats {
            node: self.node.clone(),
            outputs: self
                .outputs
                .iter()
                .map(|(k, c)| (k.clone(), c.snapshot()))
                .collect(),
            inputs: self
                .inputs
                .iter()
                .map(|(k, c)| (k.clone(), c.snapshot()))
                .collect(),
            note: self.note.lock().ok().and_then(|n| n.clone()),
        };
        match self.writer.lock() {
            Ok(mut w) => send(&mut w, &msg).is_ok(),
            Err(_) => false,
        }
    }
}

fn mark_closed(closed: &ClosedFlags, input: &str) {
    if let Some(flag) = closed.get(input) {
        flag.store(true, Ordering::SeqCst);
        signals::wake();
    }
}

fn send(w: &mut UnixStream, msg: &NodeToLauncher) -> std::io::Result<()> {
    let mut line = serde_json::to_string(msg).map_err(std::io::Error::other)?;
    line.push('\n');
    w.write_all(line.as_bytes())
}
