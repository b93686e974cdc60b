//! The supervision loop: one [`Proc`] per node, events from the control socket, exits of
//! children, restarts with back-off, the start-up barrier and the ordered stop.

mod barrier;
mod shutdown;

use super::server::{self, ServerEvent};
use super::spawn::{self, describe_exit, NodeCommand};
use super::{node_command, rundir, RunOptions};
use crate::error::io;
use crate::Result;
use gazeflow_graph::check::Manifests;
use gazeflow_graph::placement::{finish_bridge_config, is_bridge};
use gazeflow_graph::runtime::{plan, CONFIG_ENV};
use gazeflow_graph::{Graph, RestartMode, Source};
use gazeflow_node::view::{GraphView, NodeStatus, NodeView, ToolReply};
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::PathBuf;
use std::process::Child;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc::{self, Receiver};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long the barrier waits for every node's hello before starting anyway.
const BARRIER_TIMEOUT: Duration = Duration::from_secs(30);
/// How long it then waits for every node to attach its inputs (nodes without our SDK's
/// `connect` step, older Python helpers, never answer).
const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);
const TICK: Duration = Duration::from_millis(20);

static SIGNALS: AtomicU32 = AtomicU32::new(0);

extern "C" fn on_signal(_: libc::c_int) {
    SIGNALS.fetch_add(1, Ordering::SeqCst);
}

fn install_signals() {
    gazeflow_node::on_termination(on_signal);
}

/// How a run ended.
#[derive(Debug)]
pub struct Outcome {
    /// Per node: final status, restarts, last exit.
    pub nodes: Vec<NodeView>,
    /// Whether any node ended failed.
    pub failed: bool,
}

struct Proc {
    cmd: NodeCommand,
    child: Option<Child>,
    status: NodeStatus,
    restarts: u32,
    restart_at: Option<Instant>,
    last_exit: Option<String>,
    writer: Option<UnixStream>,
    /// Answered `connect`: its inputs are attached, so `block` holds from the first message.
    connected: bool,
    replace_requested: bool,
    policy: gazeflow_graph::RestartPolicy,
    args: Vec<String>,
    /// A machine bridge: started first, stopped last, never counted as the graph's work.
    bridge: bool,
}

pub(crate) struct Supervisor<'a> {
    graph: &'a Graph,
    workspace: Option<PathBuf>,
    opts: &'a RunOptions,
    procs: BTreeMap<String, Proc>,
    order: Vec<String>,
    view: Arc<Mutex<GraphView>>,
    events: Receiver<ServerEvent>,
    barrier_open: bool,
    /// When `connect` went out (phase two of the barrier), if it has.
    connect_sent: Option<Instant>,
    closed_inputs: BTreeMap<String, BTreeSet<String>>,
    /// Finishing nodes waiting until readers consumed what they sent.
    drains: Vec<(String, BTreeMap<String, u64>)>,
    started: Instant,
    control_dir: PathBuf,
}

/// The launcher's control folder, its socket (a stale one replaced) and the pid file.
fn open_control(graph: &str) -> Result<(PathBuf, PathBuf, UnixListener)> {
    let control_dir = rundir::control_dir(graph);
    std::fs::create_dir_all(&control_dir)
        .map_err(io(format!("cannot create {}", control_dir.display())))?;
    let socket = rundir::control_socket(graph);
    let _ = std::fs::remove_file(&socket);
    let listener = UnixListener::bind(&socket)
        .map_err(io(format!("cannot listen on {}", socket.display())))?;
    let pid_file = control_dir.join("launcher.pid");
    std::fs::write(&pid_file, std::process::id().to_string())
        .map_err(io(format!("cannot write {}", pid_file.display())))?;
    Ok((control_dir, socket, listener))
}

/// One node's process record (not started yet) and its first line in the graph's view.
fn node_proc(
    graph: &Graph,
    node: &gazeflow_graph::spec::NodeSpec,
    config: &gazeflow_graph::runtime::NodeConfig,
    workspace: Option<&std::path::Path>,
    opts: &RunOptions,
    log_dir: &std::path::Path,
) -> Result<(Proc, NodeView)> {
    let (program, args, _) = node_command(graph, workspace, &opts.profile, &node.path, &node.args);
    let mut env = node.env.clone();
    env.insert(CONFIG_ENV.into(), serde_json::to_string(config)?);
    env.insert("GAZEFLOW_NODE_ID".into(), node.id.clone());
    let log = log_dir.join(format!("{}.log", node.id));
    let _ = std::fs::remove_file(&log);
    let view = NodeView {
        id: node.id.clone(),
        pid: None,
        status: NodeStatus::Starting,
        restarts: 0,
        last_exit: None,
        outputs: BTreeMap::new(),
        inputs: BTreeMap::new(),
        log: log.display().to_string(),
        note: None,
    };
    let cmd = NodeCommand {
        cpus: node.cpus.clone(),
        id: node.id.clone(),
        program,
        args,
        env,
        log,
        // A bridge's few lines (waiting for, lost, back) are the launcher's news.
        echo: opts.echo || is_bridge(&node.id),
    };
    let proc = Proc {
        cmd,
        child: None,
        status: NodeStatus::Starting,
        restarts: 0,
        restart_at: None,
        last_exit: None,
        writer: None,
        connected: false,
        replace_requested: false,
        policy: node.restart,
        args: node.args.clone(),
        bridge: is_bridge(&node.id),
    };
    Ok((proc, view))
}

impl<'a> Supervisor<'a> {
    pub(crate) fn start(
        graph: &'a Graph,
        manifests: &Manifests,
        workspace: Option<PathBuf>,
        opts: &'a RunOptions,
        remote: Option<(&gazeflow_graph::placement::MachinePlan, &Graph)>,
    ) -> Result<Self> {
        install_signals();
        let (control_dir, socket, listener) = open_control(&graph.name)?;
        let log_dir = rundir::log_dir(&opts.workdir, &graph.name);
        spawn::ensure_dir(&log_dir).map_err(io(format!(
            "cannot create log folder {}",
            log_dir.display()
        )))?;
        let mut configs = plan(graph, manifests, Some(socket));
        if let Some((machine_plan, full)) = remote {
            finish_bridge_config(machine_plan, full, manifests, &mut configs)?;
        }
        let mut procs = BTreeMap::new();
        let mut views = Vec::new();
        for node in &graph.nodes {
            let config = configs.get(&node.id).ok_or_else(|| {
                crate::LaunchError::Internal(format!("node {} without plan", node.id))
            })?;
            let (proc, view) =
                node_proc(graph, node, config, workspace.as_deref(), opts, &log_dir)?;
            views.push(view);
            procs.insert(node.id.clone(), proc);
        }
        let view = Arc::new(Mutex::new(GraphView {
            graph: graph.name.clone(),
            pid: std::process::id(),
            uptime_s: 0.0,
            nodes: views,
        }));
        let (tx, rx) = mpsc::channel();
        server::serve(listener, view.clone(), tx);
        Ok(Self {
            graph,
            workspace,
            opts,
            order: graph.nodes.iter().map(|n| n.id.clone()).collect(),
            procs,
            view,
            events: rx,
            barrier_open: false,
            connect_sent: None,
            closed_inputs: BTreeMap::new(),
            drains: Vec::new(),
            started: Instant::now(),
            control_dir,
        })
    }

    pub(crate) fn run(mut self) -> Result<Outcome> {
        for id in self.order.clone() {
            if self.opts.skip.contains(&id) {
                tracing::info!("not starting `{id}` (--skip): start it with GAZEFLOW_NODE_CONFIG from `gazeflow env`");
                if let Some(p) = self.procs.get_mut(&id) {
                    p.status = NodeStatus::Stopped;
                    p.last_exit = Some("skipped".into());
                }
                continue;
            }
            self.spawn(&id, "start");
        }
        let deadline = self.opts.duration.map(|d| Instant::now() + d);
        loop {
            self.handle_events();
            self.check_barrier();
            self.reap();
            self.due_restarts();
            self.publish_view();
            self.release_drains(false);
            if SIGNALS.load(Ordering::SeqCst) > 0 {
                tracing::info!("stop requested; stopping nodes");
                break;
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                tracing::info!("--for elapsed; stopping nodes");
                break;
            }
            // Bridges serve the rest: the run is over when the nodes here are.
            let mut work = self.procs.values().filter(|p| !p.bridge).peekable();
            if work.peek().is_some() && work.all(|p| p.child.is_none() && p.restart_at.is_none()) {
                break;
            }
            std::thread::sleep(TICK);
        }
        self.stop_all();
        self.publish_view();
        self.finish()
    }

    fn spawn(&mut self, id: &str, note: &str) {
        let Some(p) = self.procs.get_mut(id) else {
            return;
        };
        p.writer = None;
        p.connected = false;
        match spawn::spawn(&p.cmd, note) {
            Ok(child) => {
                p.child = Some(child);
                p.status = NodeStatus::Starting;
                if p.bridge {
                    // Only the first start waits for the other machines.
                    p.cmd.env.insert("GAZEFLOW_START_WAIT_S".into(), "0".into());
                }
            }
            Err(e) => {
                tracing::warn!("node `{id}`: {e}");
                p.last_exit = Some(e.to_string());
                self.after_exit(id, false);
            }
        }
    }

    fn handle_events(&mut self) {
        while let Ok(ev) = self.events.try_recv() {
            match ev {
                ServerEvent::Hello { node, pid, writer } => self.on_hello(&node, pid, writer),
                ServerEvent::Connected { node } => self.on_connected(&node),
                ServerEvent::Finishing { node, outputs } => self.drains.push((node, outputs)),
                ServerEvent::OutputClosed { output } => self.close_remote_output(&output),
                ServerEvent::Restart { node, path, reply } => {
                    let answer = self.on_restart(&node, path);
                    let _ = reply.send(answer);
                }
            }
        }
    }

    fn on_hello(&mut self, node: &str, pid: u32, writer: UnixStream) {
        // A node that comes after the first phase (late, or restarted) attaches at once.
        let attach_now = self.barrier_open || self.connect_sent.is_some();
        let Some(p) = self.procs.get_mut(node) else {
            return;
        };
        if p.child.as_ref().map(|c| c.id()) != Some(pid) {
            return;
        }
        p.writer = Some(writer);
        if attach_now {
            send(p, r#"{"t":"connect"}"#);
        }
    }

    /// A node attached its inputs: once the barrier is open (a late or restarted node) it
    /// starts at once, learning which of its inputs already ended.
    fn on_connected(&mut self, node: &str) {
        let barrier_open = self.barrier_open;
        let closed: Vec<String> = self
            .closed_inputs
            .get(node)
            .map(|s| s.iter().cloned().collect())
            .unwrap_or_default();
        let Some(p) = self.procs.get_mut(node) else {
            return;
        };
        p.connected = true;
        if barrier_open {
            p.status = NodeStatus::Running;
            send(p, r#"{"t":"go"}"#);
            for input in closed {
                send(p, &format!(r#"{{"t":"closed","input":"{input}"}}"#));
            }
        }
    }

    fn on_restart(&mut self, node: &str, path: Option<String>) -> ToolReply {
        let Some(p) = self.procs.get_mut(node) else {
            return ToolReply::Error {
                message: format!("no node `{node}` in graph `{}`", self.graph.name),
            };
        };
        if let Some(path) = &path {
            let (program, args, crate_name) = node_command(
                self.graph,
                self.workspace.as_deref(),
                &self.opts.profile,
                path,
                &p.args,
            );
            if let (Some(c), Some(ws)) = (&crate_name, &self.workspace) {
                if let Err(e) = super::build::build(ws, std::slice::from_ref(c), &self.opts.profile)
                {
                    return ToolReply::Error {
                        message: e.to_string(),
                    };
                }
            }
            p.cmd.program = program;
            p.cmd.args = args;
        }
        p.replace_requested = true;
        match &p.child {
            Some(child) => spawn::signal(child, libc::SIGTERM),
            None => {
                p.restart_at = Some(Instant::now());
            }
        }
        let what = path.map(|p| format!(" with `{p}`")).unwrap_or_default();
        tracing::info!("replacing node `{node}`{what}");
        ToolReply::Ok {
            message: format!("node `{node}` is being restarted{what}"),
        }
    }

    fn reap(&mut self) {
        let ids: Vec<String> = self.procs.keys().cloned().collect();
        for id in ids {
            let Some(p) = self.procs.get_mut(&id) else {
                continue;
            };
            let Some(child) = p.child.as_mut() else {
                continue;
            };
            let status = match child.try_wait() {
                Ok(Some(s)) => s,
                Ok(None) => continue,
                Err(e) => {
                    tracing::warn!("cannot wait for node `{id}`: {e}");
                    continue;
                }
            };
            p.child = None;
            p.writer = None;
            p.connected = false;
            p.last_exit = Some(describe_exit(&status));
            // A node killed by a signal may have left shared memory behind: reclaim it now.
            let _ = gazeflow_transport::cleanup_stale(&self.graph.name);
            self.after_exit(&id, status.success());
        }
    }

    fn after_exit(&mut self, id: &str, success: bool) {
        let Some(p) = self.procs.get_mut(id) else {
            return;
        };
        let exit = p.last_exit.clone().unwrap_or_default();
        if p.replace_requested {
            p.replace_requested = false;
            p.restart_at = Some(Instant::now());
            p.status = NodeStatus::Restarting;
            return;
        }
        let wants_restart = match p.policy.mode {
            RestartMode::Never => false,
            RestartMode::OnFailure => !success,
            RestartMode::Always => true,
        };
        if wants_restart && p.restarts < p.policy.max_restarts {
            let delay = p.policy.backoff(p.restarts);
            p.restarts += 1;
            p.restart_at = Some(Instant::now() + delay);
            p.status = NodeStatus::Restarting;
            tracing::warn!(
                "node `{id}` exited ({exit}); restart {}/{} in {} ms",
                p.restarts,
                p.policy.max_restarts,
                delay.as_millis()
            );
            return;
        }
        p.status = if success {
            NodeStatus::Finished
        } else {
            NodeStatus::Failed
        };
        if !success {
            let why = if wants_restart {
                format!("; gave up after {} restarts", p.restarts)
            } else {
                String::new()
            };
            tracing::warn!("node `{id}` failed ({exit}){why}; the rest of the graph keeps running");
        }
        self.close_downstream(id);
    }

    /// A bridge says a remote writer's stream ended (`node.output`): its readers here end.
    fn close_remote_output(&mut self, port: &str) {
        let Some((node, output)) = port.split_once('.') else {
            return;
        };
        let readers: Vec<(String, String)> = self
            .graph
            .readers_of(node, output)
            .map(|(r, input, _)| (r.id.clone(), input.to_string()))
            .collect();
        for (reader, input) in readers {
            self.closed_inputs
                .entry(reader.clone())
                .or_default()
                .insert(input.clone());
            if let Some(p) = self.procs.get_mut(&reader) {
                send(p, &format!(r#"{{"t":"closed","input":"{input}"}}"#));
            }
        }
    }

    /// Tells every reader of `id`'s outputs that no more data will come.
    fn close_downstream(&mut self, id: &str) {
        for reader in &self.graph.nodes {
            for (input, spec) in &reader.inputs {
                if let Source::Node { node, .. } = &spec.source {
                    if node == id {
                        self.closed_inputs
                            .entry(reader.id.clone())
                            .or_default()
                            .insert(input.clone());
                        if let Some(p) = self.procs.get_mut(&reader.id) {
                            send(p, &format!(r#"{{"t":"closed","input":"{input}"}}"#));
                        }
                    }
                }
            }
        }
    }

    fn due_restarts(&mut self) {
        let now = Instant::now();
        let due: Vec<String> = self
            .procs
            .iter()
            .filter(|(_, p)| p.restart_at.is_some_and(|t| t <= now))
            .map(|(id, _)| id.clone())
            .collect();
        for id in due {
            let note = match self.procs.get_mut(&id) {
                Some(p) => {
                    p.restart_at = None;
                    format!("restart {}", p.restarts)
                }
                None => continue,
            };
            self.spawn(&id, &note);
        }
    }

    /// Answers `drained` to finishing nodes whose readers have all consumed their last message
    /// (or are gone); with `all`, to every waiting node (the graph is stopping).
    fn release_drains(&mut self, all: bool) {
        if self.drains.is_empty() {
            return;
        }
        let pending = std::mem::take(&mut self.drains);
        let view = self
            .view
            .lock()
            .map(|v| v.nodes.clone())
            .unwrap_or_default();
        for (node, outputs) in pending {
            let done = all
                || outputs.iter().all(|(output, sent)| {
                    self.graph
                        .readers_of(&node, output)
                        .all(|(reader, input, _)| {
                            let gone = self.procs.get(&reader.id).is_none_or(|p| p.child.is_none());
                            let consumed = view
                                .iter()
                                .find(|n| n.id == reader.id)
                                .and_then(|n| n.inputs.get(input))
                                .is_some_and(|p| p.next_sequence >= *sent);
                            gone || consumed
                        })
                });
            if done {
                if let Some(p) = self.procs.get_mut(&node) {
                    send(p, r#"{"t":"drained"}"#);
                }
            } else {
                self.drains.push((node, outputs));
            }
        }
    }

    fn publish_view(&mut self) {
        let Ok(mut v) = self.view.lock() else { return };
        v.uptime_s = self.started.elapsed().as_secs_f64();
        for n in v.nodes.iter_mut() {
            if let Some(p) = self.procs.get(&n.id) {
                n.pid = p.child.as_ref().map(|c| c.id());
                n.status = p.status;
                n.restarts = p.restarts;
                n.last_exit = p.last_exit.clone();
            }
        }
    }
}

fn send(p: &mut Proc, line: &str) {
    if let Some(w) = p.writer.as_mut() {
        if w.write_all(format!("{line}\n").as_bytes()).is_err() {
            p.writer = None;
            p.connected = false;
        }
    }
}
