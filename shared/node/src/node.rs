//! The node handle: settings, ports and the event loop.

use crate::control;
use crate::error::NodeError;
use crate::event::Event;
use crate::input::{Feed, Input};
use crate::link::{LinkCounter, Waker};
use crate::output::Output;
use crate::ports::{join_launcher, open_inputs, open_outputs};
use crate::signals;
use crate::stats::InputCounters;
use gazeflow_graph::runtime::{NodeConfig, CONFIG_ENV};
use gazeflow_graph::Manifest;
use gazeflow_transport::Session;
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Longest sleep of the event loop between checks of closed inputs (no data is waited on
/// this way: data and signals wake it at once).
const MAX_SLEEP: Duration = Duration::from_millis(200);

/// A running node: its settings, its inputs (read through [`Node::recv`]) and its outputs
/// (taken out with [`Node::take_output`]).
pub struct Node {
    config: NodeConfig,
    manifest: Option<Manifest>,
    /// `None` only while dropping: it goes before the last-one-out clean-up.
    session: Option<Session>,
    namespace: String,
    inputs: Vec<Input>,
    outputs: BTreeMap<String, Output>,
    round_robin: usize,
    wake_fd: i32,
    reporter: Option<Arc<control::Reporter>>,
    link_counters: BTreeMap<String, Arc<InputCounters>>,
}

impl Drop for Node {
    fn drop(&mut self) {
        if let Some(r) = &self.reporter {
            r.report();
        }
        // The last process of a graph to leave removes what iceoryx2 keeps on purpose, so
        // nothing stays in /dev/shm even when the launcher was killed and cannot clean up.
        self.inputs.clear();
        self.outputs.clear();
        self.session = None;
        let _ = gazeflow_transport::cleanup_stale(&self.namespace);
        let _ = gazeflow_transport::remove_idle_namespace(&self.namespace);
    }
}

impl std::fmt::Debug for Node {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Node")
            .field("id", &self.config.node_id)
            .finish_non_exhaustive()
    }
}

/// The process's logger (a node is a process): `RUST_LOG`, or `--verbose` in the node's
/// arguments for debug lines.
fn init_log(node_id: &str) {
    let verbose = std::env::args()
        .skip(1)
        .any(|a| a == "--verbose" || a == "-v");
    gazeflow_log::init(gazeflow_log::Who::Node(node_id.to_string()), verbose);
}

/// Handles `--describe` and `--help` for a node with manifest `manifest_yaml`; exits if asked.
fn answer_cli(manifest: &Manifest) {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let text = if args.iter().any(|a| a == "--describe") {
        match serde_json::to_string_pretty(manifest) {
            Ok(json) => json + "\n",
            Err(e) => {
                tracing::error!("cannot print manifest: {e}");
                std::process::exit(1);
            }
        }
    } else if args.iter().any(|a| a == "--help" || a == "-h") {
        help_text(manifest)
    } else {
        return;
    };
    // A closed pipe (`--help | head`) is not an error worth a panic.
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    std::process::exit(0);
}

fn help_text(manifest: &Manifest) -> String {
    use std::fmt::Write;
    let mut t = format!("{}\n\nA gazeflow node: start it from a graph with `gazeflow run dataflow.yaml`, or by hand with\n{CONFIG_ENV}='<json>' (see `gazeflow env GRAPH --node NODE`).\n\n", manifest.description);
    for (title, ports) in [("inputs", &manifest.inputs), ("outputs", &manifest.outputs)] {
        let _ = writeln!(t, "{title}:");
        if title == "inputs" && manifest.recorder {
            let _ = writeln!(t, "  any name, any type; with none listed in the graph, every output of every other node");
        }
        for (name, p) in ports.iter() {
            let _ = writeln!(t, "  {name:<16} {:<14} {}", p.kind, p.doc);
        }
    }
    let _ = writeln!(t, "params:");
    for (name, p) in &manifest.params {
        let default = p
            .default
            .as_ref()
            .map(|d| format!(" (default {d})"))
            .unwrap_or_default();
        let _ = writeln!(
            t,
            "  {name:<16} {:<14} {}{default}",
            format!("{:?}", p.ty).to_lowercase(),
            p.doc
        );
    }
    t
}

/// The settings the launcher passed in `GAZEFLOW_NODE_CONFIG` (JSON, or `@file`), for nodes
/// that must read their params before joining (a bridge dials its peers first). Installs the
/// node's logger too, so what such a node logs before it joins is not lost.
pub fn config_from_env() -> Result<NodeConfig, NodeError> {
    let raw = std::env::var(CONFIG_ENV).map_err(|_| {
            NodeError::Config(format!(
                "{CONFIG_ENV} is not set: start this node with `gazeflow run GRAPH`, or by hand with {CONFIG_ENV}=@settings.json (print them with `gazeflow env GRAPH --node NODE`)"
            ))
        })?;
    let text = match raw.strip_prefix('@') {
        Some(path) => std::fs::read_to_string(path).map_err(|source| NodeError::ConfigFile {
            path: path.to_string(),
            source,
        })?,
        None => raw,
    };
    let config: NodeConfig = serde_json::from_str(&text).map_err(NodeError::ConfigJson)?;
    init_log(&config.node_id);
    Ok(config)
}

impl Node {
    /// Joins the graph as a stand-in for the node the settings in `GAZEFLOW_NODE_CONFIG` name,
    /// with that node's outputs and none of its inputs: `gazeflow replay` sends a recorded
    /// node's streams this way, and upstream nodes must not wait for a reader that never reads.
    pub fn stand_in() -> Result<Self, NodeError> {
        let mut config = config_from_env()?;
        config.inputs.clear();
        Self::with_config(config, None)
    }

    /// Joins the graph with the settings in `GAZEFLOW_NODE_CONFIG`, answering `--describe` and
    /// `--help` from `manifest_yaml` (the node's `node.yaml`, usually via `include_str!`).
    pub fn from_env(manifest_yaml: &str) -> Result<Self, NodeError> {
        let manifest = Manifest::from_yaml("node.yaml", manifest_yaml)?;
        answer_cli(&manifest);
        let mut config = config_from_env()?;
        config.params = manifest.resolve_params(&config.params);
        Self::with_config(config, Some(manifest))
    }

    /// Joins the graph with explicit settings (tests, benchmarks, embedding).
    pub fn with_config(config: NodeConfig, manifest: Option<Manifest>) -> Result<Self, NodeError> {
        Self::with_links(config, manifest, &[])
    }

    /// Like [`Node::with_config`], plus one counter per name in `links` for messages that
    /// arrive from outside shared memory (a bridge's network streams); they show in
    /// `gazeflow list` like inputs. Take them with [`Node::link_counter`].
    pub fn with_links(
        config: NodeConfig,
        manifest: Option<Manifest>,
        links: &[String],
    ) -> Result<Self, NodeError> {
        let wake_fd = signals::install();
        let session = Session::open(&config.graph, &config.node_id)?;
        let (mut outputs, out_counters) = open_outputs(&session, &config)?;
        let (mut inputs, mut in_counters, closed_flags) = open_inputs(&session, &config)?;
        let mut link_counters = BTreeMap::new();
        for name in links {
            let counters = Arc::new(InputCounters::default());
            in_counters.insert(name.clone(), counters.clone());
            link_counters.insert(name.clone(), counters);
        }
        let reporter = match &config.control {
            Some(socket) => join_launcher(
                socket,
                &config.node_id,
                &inputs,
                (out_counters, in_counters),
                closed_flags,
            )?,
            None => None,
        };
        for out in outputs.values_mut() {
            out.set_reporter(reporter.clone());
        }
        // Timers start when the graph starts, not when the ports were created.
        let now = Instant::now();
        for input in &mut inputs {
            if let Feed::Timer { period, next } = &mut input.feed {
                *next = now + *period;
            }
        }
        Ok(Self {
            namespace: config.graph.clone(),
            config,
            manifest,
            session: Some(session),
            inputs,
            outputs,
            round_robin: 0,
            wake_fd,
            reporter,
            link_counters,
        })
    }

    /// The counter of link `name` given to [`Node::with_links`].
    pub fn link_counter(&self, name: &str) -> Option<LinkCounter> {
        self.link_counters
            .get(name)
            .map(|c| LinkCounter::new(c.clone()))
    }

    /// A handle other threads use to wake [`Node::recv_timeout`] (it returns `None` early).
    pub fn waker(&self) -> Waker {
        Waker(())
    }

    /// Sets the line `gazeflow list` shows for this node (a bridge: its links).
    pub fn set_note(&self, note: Option<String>) {
        if let Some(r) = &self.reporter {
            r.set_note(note);
        }
    }

    /// This node's id in the graph.
    pub fn id(&self) -> &str {
        &self.config.node_id
    }

    /// The settings this node was started with.
    pub fn config(&self) -> &NodeConfig {
        &self.config
    }

    /// The node's manifest, when started through [`Node::from_env`].
    pub fn manifest(&self) -> Option<&Manifest> {
        self.manifest.as_ref()
    }

    /// One param, deserialized into `T`.
    pub fn param<T: DeserializeOwned>(&self, name: &str) -> Result<T, NodeError> {
        let v = self
            .config
            .params
            .get(name)
            .ok_or_else(|| NodeError::Param {
                name: name.into(),
                reason: "not set and no default".into(),
            })?;
        serde_json::from_value(v.clone()).map_err(|e| NodeError::Param {
            name: name.into(),
            reason: e.to_string(),
        })
    }

    /// All params, deserialized into a settings struct.
    pub fn params<T: DeserializeOwned>(&self) -> Result<T, NodeError> {
        serde_json::from_value(serde_json::Value::Object(self.config.params.clone())).map_err(|e| {
            NodeError::Param {
                name: "(all)".into(),
                reason: e.to_string(),
            }
        })
    }

    /// Takes output `name` out of the node, so it can be written while events are read.
    pub fn take_output(&mut self, name: &str) -> Result<Output, NodeError> {
        self.outputs.remove(name).ok_or_else(|| NodeError::NoPort {
            node: self.config.node_id.clone(),
            what: "output",
            name: name.into(),
            have: self
                .config
                .outputs
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

    /// Counters of input `name` (received, dropped, malformed) so far.
    pub fn input_stats(&self, name: &str) -> Option<crate::InputStats> {
        self.inputs
            .iter()
            .find(|i| &*i.name == name)
            .map(|i| i.counters.snapshot())
    }

    /// Whether the graph has wired input `name`.
    pub fn has_input(&self, name: &str) -> bool {
        self.inputs.iter().any(|i| &*i.name == name)
    }

    /// Whether SIGINT/SIGTERM asked this node to stop (for nodes running their own loop).
    pub fn should_stop(&self) -> bool {
        signals::stop_requested()
    }

    /// Waits for the next event. `None` means: stop was requested, or every input has ended.
    pub fn recv(&mut self) -> Result<Option<Event>, NodeError> {
        loop {
            if let Some(ev) = self.recv_timeout(MAX_SLEEP)? {
                return Ok(Some(ev));
            }
            if self.is_finished() {
                return Ok(None);
            }
        }
    }

    /// Whether the event loop is over: stop was requested, or every input has ended.
    pub fn is_finished(&self) -> bool {
        signals::stop_requested()
            || (!self.inputs.is_empty() && self.inputs.iter().all(Input::is_finished))
    }

    /// Like [`Node::recv`], but returns `None` also when nothing happened within `timeout`
    /// (for nodes that must notice silence); [`Node::is_finished`] tells the cases apart.
    pub fn recv_timeout(&mut self, timeout: Duration) -> Result<Option<Event>, NodeError> {
        let deadline = Instant::now() + timeout;
        loop {
            if signals::stop_requested() || signals::take_external() {
                return Ok(None);
            }
            let now = Instant::now();
            for input in &mut self.inputs {
                if let Some(tick) = input.due_tick(now) {
                    return Ok(Some(tick));
                }
            }
            if let Some(ev) = self.poll_inputs()? {
                return Ok(Some(ev));
            }
            self.clear_wakeups();
            if let Some(ev) = self.poll_inputs()? {
                return Ok(Some(ev));
            }
            if let Some(ev) = self.closed_input()? {
                return Ok(Some(ev));
            }
            if self.is_finished() || now >= deadline || signals::take_external() {
                return Ok(None);
            }
            self.wait(now, deadline);
        }
    }

    fn poll_inputs(&mut self) -> Result<Option<Event>, NodeError> {
        let n = self.inputs.len();
        for i in 0..n {
            let idx = (self.round_robin + i) % n;
            if let Some(msg) = self.inputs[idx].try_message()? {
                self.round_robin = (idx + 1) % n;
                return Ok(Some(Event::Input(msg)));
            }
        }
        Ok(None)
    }

    fn clear_wakeups(&self) {
        signals::clear();
        for input in &self.inputs {
            if let Feed::Shm { sub, .. } = &input.feed {
                sub.clear_wakeups();
            }
        }
    }

    fn closed_input(&mut self) -> Result<Option<Event>, NodeError> {
        for input in &mut self.inputs {
            let is_closed = match &input.feed {
                Feed::Shm {
                    closed,
                    closed_reported: false,
                    ..
                } => closed.load(Ordering::SeqCst),
                _ => false,
            };
            if is_closed {
                // The flag was set before this check, so anything still queued is drained first.
                if let Some(msg) = input.try_message()? {
                    return Ok(Some(Event::Input(msg)));
                }
                if let Feed::Shm {
                    closed_reported, ..
                } = &mut input.feed
                {
                    *closed_reported = true;
                }
                return Ok(Some(Event::InputClosed {
                    input: input.name.clone(),
                }));
            }
        }
        Ok(None)
    }

    fn wait(&self, now: Instant, deadline: Instant) {
        let mut timeout = MAX_SLEEP.min(deadline.saturating_duration_since(now));
        for input in &self.inputs {
            if let Some(d) = input.deadline() {
                timeout = timeout.min(d.saturating_duration_since(now));
            }
        }
        let mut fds = vec![libc::pollfd {
            fd: self.wake_fd,
            events: libc::POLLIN,
            revents: 0,
        }];
        for input in &self.inputs {
            if let Feed::Shm {
                sub,
                closed_reported: false,
                ..
            } = &input.feed
            {
                fds.push(libc::pollfd {
                    fd: sub.wake_fd(),
                    events: libc::POLLIN,
                    revents: 0,
                });
            }
        }
        let ts = libc::timespec {
            tv_sec: timeout.as_secs() as libc::time_t,
            tv_nsec: timeout.subsec_nanos() as libc::c_long,
        };
        // SAFETY: `fds` is a live, correctly sized array of pollfd; the timespec lives on the
        // stack for the call; no signal mask is passed.
        unsafe {
            libc::ppoll(
                fds.as_mut_ptr(),
                fds.len() as libc::nfds_t,
                &ts,
                std::ptr::null(),
            )
        };
    }
}

/// Asks a node's event loop to end as if SIGTERM had arrived (tests, embedding).
pub fn request_stop() {
    signals::request_stop();
}
