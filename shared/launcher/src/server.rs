//! The launcher's control socket: nodes say hello and report stats; tools ask for the graph's
//! state or a node restart. Every connection gets its own thread; decisions stay with the
//! supervisor, which receives [`ServerEvent`]s.

use gazeflow_node::proto::NodeToLauncher;
use gazeflow_node::proto::ToolRequest;
use gazeflow_node::view::{apply_stats, GraphView, ToolReply};
use std::io::{BufRead, BufReader, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::sync::mpsc::{self, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What the supervisor must act on.
pub enum ServerEvent {
    /// A node process has created its ports.
    Hello {
        /// Node id.
        node: String,
        /// Its pid.
        pid: u32,
        /// Where to send `go` and `closed`.
        writer: UnixStream,
    },
    /// A node attached its inputs to their writers (answer to `connect`).
    Connected {
        /// Node id.
        node: String,
    },
    /// A node is about to exit and waits until its readers consumed what it sent.
    Finishing {
        /// Node id.
        node: String,
        /// Per output, messages sent.
        outputs: std::collections::BTreeMap<String, u64>,
    },
    /// A bridge's remote writer finished output `output` (`node.output`).
    OutputClosed {
        /// The bridge output.
        output: String,
    },
    /// A tool asks to replace a node's process.
    Restart {
        /// Node id.
        node: String,
        /// New path, if swapping.
        path: Option<String>,
        /// Where the answer goes.
        reply: Sender<ToolReply>,
    },
}

/// Starts accepting on `listener`; returns at once.
pub fn serve(listener: UnixListener, view: Arc<Mutex<GraphView>>, events: Sender<ServerEvent>) {
    std::thread::spawn(move || {
        for stream in listener.incoming() {
            let Ok(stream) = stream else { continue };
            let view = view.clone();
            let events = events.clone();
            std::thread::spawn(move || {
                if let Err(e) = connection(stream, &view, &events) {
                    tracing::warn!("control connection: {e}");
                }
            });
        }
    });
}

fn connection(
    stream: UnixStream,
    view: &Mutex<GraphView>,
    events: &Sender<ServerEvent>,
) -> std::io::Result<()> {
    let mut writer = stream.try_clone()?;
    let mut reader = BufReader::new(stream);
    let mut line = String::new();
    if reader.read_line(&mut line)? == 0 {
        return Ok(());
    }
    if let Ok(NodeToLauncher::Hello { node, pid }) = serde_json::from_str(&line) {
        let _ = events.send(ServerEvent::Hello {
            node: node.clone(),
            pid,
            writer: writer.try_clone()?,
        });
        return node_reports(reader, view, &node, events);
    }
    let reply = match serde_json::from_str::<ToolRequest>(&line) {
        Ok(ToolRequest::List) => match view.lock() {
            Ok(v) => ToolReply::Graph(v.clone()),
            Err(_) => ToolReply::Error {
                message: "launcher state unavailable".into(),
            },
        },
        Ok(ToolRequest::Restart { node, path }) => {
            let (tx, rx) = mpsc::channel();
            let _ = events.send(ServerEvent::Restart {
                node,
                path,
                reply: tx,
            });
            rx.recv_timeout(Duration::from_secs(600))
                .unwrap_or(ToolReply::Error {
                    message: "launcher did not answer".into(),
                })
        }
        Err(e) => ToolReply::Error {
            message: format!("bad request: {e}"),
        },
    };
    let mut text = serde_json::to_string(&reply).map_err(std::io::Error::other)?;
    text.push('\n');
    writer.write_all(text.as_bytes())
}

fn node_reports(
    mut reader: BufReader<UnixStream>,
    view: &Mutex<GraphView>,
    node: &str,
    events: &Sender<ServerEvent>,
) -> std::io::Result<()> {
    let mut line = String::new();
    let mut last = Instant::now();
    loop {
        line.clear();
        if reader.read_line(&mut line)? == 0 {
            return Ok(());
        }
        match serde_json::from_str(&line) {
            Ok(NodeToLauncher::Stats {
                outputs,
                inputs,
                note,
                ..
            }) => {
                let dt = last.elapsed().as_secs_f64();
                last = Instant::now();
                if let Ok(mut v) = view.lock() {
                    if let Some(n) = v.nodes.iter_mut().find(|n| n.id == node) {
                        apply_stats(n, &outputs, &inputs, dt);
                        n.note = note;
                    }
                }
            }
            Ok(NodeToLauncher::OutputClosed { output, .. }) => {
                let _ = events.send(ServerEvent::OutputClosed { output });
            }
            Ok(NodeToLauncher::Connected { node }) => {
                let _ = events.send(ServerEvent::Connected { node });
            }
            Ok(NodeToLauncher::Finishing { node, outputs }) => {
                let _ = events.send(ServerEvent::Finishing { node, outputs });
            }
            _ => {}
        }
    }
}

/// Sends one request to graph `graph`'s launcher and returns its reply.
pub fn request(graph: &str, req: &ToolRequest) -> crate::Result<ToolReply> {
    let path = super::rundir::control_socket(graph);
    let unreachable = |source| crate::LaunchError::Unreachable {
        graph: graph.to_string(),
        path: path.display().to_string(),
        source,
    };
    let mut stream = UnixStream::connect(&path).map_err(unreachable)?;
    let mut text = serde_json::to_string(req)?;
    text.push('\n');
    stream.write_all(text.as_bytes()).map_err(unreachable)?;
    let mut line = String::new();
    BufReader::new(stream)
        .read_line(&mut line)
        .map_err(unreachable)?;
    Ok(serde_json::from_str(&line)?)
}
