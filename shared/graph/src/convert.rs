//! Turning a merged YAML tree into a typed [`Graph`], reporting every shape error with its
//! location (unknown keys, wrong value types, malformed sources) instead of stopping at the first.

use crate::diag::{did_you_mean, Diagnostic, Loc};
use crate::remote::RemoteOpts;
use crate::spec::*;
use marked_yaml::types::{MarkedMappingNode, MarkedScalarNode};
use marked_yaml::Node;
use std::collections::BTreeMap;
use std::path::Path;

mod remote_keys;
mod source;

pub use source::parse_source;

const TOP_KEYS: &[&str] = &["name", "description", "machines", "nodes"];
const NODE_KEYS: &[&str] = &[
    "id",
    "path",
    "description",
    "args",
    "env",
    "params",
    "inputs",
    "outputs",
    "restart",
    "machine",
    "cpus",
];
const INPUT_KEYS: &[&str] = &[
    "source",
    "queue_size",
    "policy",
    "codec",
    "quality",
    "reliability",
];
const RESTART_KEYS: &[&str] = &["policy", "max_restarts", "backoff_ms", "max_backoff_ms"];
const MACHINE_KEYS: &[&str] = &["description", "listen", "connect", "tls"];

/// Collects diagnostics while converting.
pub struct Converter {
    /// Everything found so far.
    pub diagnostics: Vec<Diagnostic>,
}

fn loc(n: &Node) -> Loc {
    Loc::of(n.span())
}

fn key_loc(k: &MarkedScalarNode) -> Loc {
    Loc::of(k.span())
}

impl Converter {
    fn err(&mut self, d: Diagnostic) {
        self.diagnostics.push(d);
    }

    fn check_keys(&mut self, map: &MarkedMappingNode, allowed: &[&str], what: &str) {
        for (k, _) in map.iter() {
            if allowed.contains(&k.as_str()) {
                continue;
            }
            let mut d = Diagnostic::error(
                key_loc(k),
                format!("unknown key `{}` in {what}", k.as_str()),
            );
            d = match (
                k.as_str(),
                did_you_mean(k.as_str(), allowed.iter().copied()),
            ) {
                ("restart_policy", _) => d.help("gazeflow calls this `restart`"),
                ("deploy", _) | ("_unstable_deploy", _) => {
                    d.help("gazeflow places nodes with `machine: NAME`")
                }
                (_, Some(s)) => d.help(format!("did you mean `{s}`?")),
                _ => d.help(format!("allowed keys: {}", allowed.join(", "))),
            };
            self.err(d);
        }
    }

    fn mapping<'a>(&mut self, n: &'a Node, what: &str) -> Option<&'a MarkedMappingNode> {
        let m = n.as_mapping();
        if m.is_none() {
            self.err(Diagnostic::error(
                loc(n),
                format!("{what} must be a mapping (`key: value` lines)"),
            ));
        }
        m
    }

    fn scalar<'a>(&mut self, n: &'a Node, what: &str) -> Option<&'a MarkedScalarNode> {
        let s = n.as_scalar();
        if s.is_none() {
            self.err(Diagnostic::error(
                loc(n),
                format!("{what} must be a single value"),
            ));
        }
        s
    }

    fn uint(&mut self, n: &Node, what: &str) -> Option<u64> {
        let s = self.scalar(n, what)?;
        let v = s.as_str().parse::<u64>().ok();
        if v.is_none() {
            self.err(Diagnostic::error(
                loc(n),
                format!("{what} must be a whole number, found `{}`", s.as_str()),
            ));
        }
        v
    }

    /// A whole number within what the runtime can honour; the bound is in the message.
    fn uint_in(&mut self, n: &Node, what: &str, min: u64, max: u64) -> Option<u64> {
        let v = self.uint(n, what)?;
        if v < min || v > max {
            self.err(Diagnostic::error(
                loc(n),
                format!("{what} must be {min} to {max}, found {v}"),
            ));
            return None;
        }
        Some(v)
    }

    fn string_list(&mut self, n: &Node, what: &str) -> Vec<(String, Loc)> {
        match n {
            Node::Sequence(seq) => seq
                .iter()
                .filter_map(|item| {
                    self.scalar(item, what)
                        .map(|s| (s.as_str().to_string(), loc(item)))
                })
                .collect(),
            Node::Scalar(s) if s.as_str().is_empty() => Vec::new(),
            _ => {
                self.err(Diagnostic::error(loc(n), format!("{what} must be a list")));
                Vec::new()
            }
        }
    }

    /// Converts the merged root of a graph whose base file is `base_file`.
    pub fn graph(&mut self, root: &Node, base_file: &Path) -> Option<Graph> {
        let map = self.mapping(root, "the graph file")?;
        self.check_keys(map, TOP_KEYS, "the graph file");
        let name = match map.get_node("name") {
            Some(n) => self.scalar(n, "`name`").map(|s| {
                let name = s.as_str().to_string();
                if !is_graph_name(&name) {
                    self.err(
                        Diagnostic::error(loc(n), format!("graph name `{name}` must be 1 to {MAX_GRAPH_NAME} letters, digits or `_`"))
                            .help("the name namespaces the graph's shared memory, so it must be usable in file names as it is"),
                    );
                }
                name
            }),
            None => None,
        }
        .unwrap_or_else(|| default_graph_name(base_file));
        let machines = match map.get_node("machines") {
            Some(n) => self.machines(n),
            None => BTreeMap::new(),
        };
        let mut nodes = Vec::new();
        match map.get_node("nodes") {
            Some(Node::Sequence(seq)) => {
                for item in seq.iter() {
                    if let Some(node) = self.node(item) {
                        nodes.push(node);
                    }
                }
            }
            Some(other) => self.err(
                Diagnostic::error(loc(other), "`nodes` must be a list of nodes")
                    .help("write each node as `- id: NAME` on its own line"),
            ),
            None => self.err(
                Diagnostic::error(loc(root), "the graph has no `nodes:` list")
                    .help("add `nodes:` with at least one `- id: NAME` entry"),
            ),
        }
        let base_dir = base_file
            .parent()
            .map(|p| {
                if p.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    p
                }
            })
            .unwrap_or(Path::new("."))
            .to_path_buf();
        Some(Graph {
            name,
            base_dir,
            machines,
            nodes,
        })
    }

    fn machines(&mut self, n: &Node) -> BTreeMap<String, Machine> {
        let mut out = BTreeMap::new();
        let Some(map) = self.mapping(n, "`machines`") else {
            return out;
        };
        for (order, (k, v)) in map.iter().enumerate() {
            let name = k.as_str();
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                self.err(Diagnostic::error(
                    key_loc(k),
                    format!("machine name `{name}` may only use letters, digits and `_`"),
                ));
            }
            let mut m = Machine {
                loc: key_loc(k),
                order,
                ..Machine::default()
            };
            if let Some(mm) = self.mapping(v, &format!("machine `{name}`")) {
                self.check_keys(mm, MACHINE_KEYS, &format!("machine `{name}`"));
                if let Some(v) = mm.get_node("listen") {
                    m.listen = self.endpoints(v, "listen", name);
                }
                if let Some(v) = mm.get_node("connect") {
                    m.connect = self.endpoints(v, "connect", name);
                }
                if let Some(v) = mm.get_node("tls") {
                    m.tls = self.tls(v, name);
                }
                self.check_machine_tls(&m, name);
            }
            out.insert(name.to_string(), m);
        }
        out
    }

    fn node(&mut self, item: &Node) -> Option<NodeSpec> {
        let map = self.mapping(item, "a node entry")?;
        self.check_keys(map, NODE_KEYS, "a node");
        let mut locs = NodeLocs::default();
        let Some(id_node) = map.get_node("id") else {
            self.err(
                Diagnostic::error(loc(item), "node without `id`")
                    .help("add `id: NAME` (letters, digits, `-`, `_`)"),
            );
            return None;
        };
        let id = self.scalar(id_node, "`id`")?.as_str().to_string();
        locs.id = loc(id_node);
        if id.is_empty()
            || !id
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            self.err(
                Diagnostic::error(
                    locs.id,
                    format!("node id `{id}` may only use letters, digits, `-` and `_`"),
                )
                .help(
                    "ids name shared-memory services and log files; `/` separates node and output",
                ),
            );
        }
        let path = match map.get_node("path") {
            Some(n) => {
                locs.path = loc(n);
                let path = self
                    .scalar(n, "`path`")
                    .map(|s| s.as_str().to_string())
                    .unwrap_or_default();
                if path.trim().is_empty() {
                    self.err(
                        Diagnostic::error(locs.path, format!("node `{id}` has an empty `path`"))
                            .help("set `path:` to a workspace node name (e.g. `test-pattern`), a file, or a program"),
                    );
                }
                path
            }
            None => {
                self.err(
                    Diagnostic::error(locs.id, format!("node `{id}` has no `path`"))
                        .help("set `path:` to a workspace node name (e.g. `test-pattern`), a file, or a program"),
                );
                String::new()
            }
        };
        let args = match map.get_node("args") {
            Some(Node::Scalar(s)) if !s.as_str().is_empty() => {
                let words: Vec<&str> = s.as_str().split_whitespace().collect();
                self.err(
                    Diagnostic::error(
                        Loc::of(s.span()),
                        "`args` must be a list, not a shell string",
                    )
                    .help(format!(
                        "write `args: [{}]`",
                        words
                            .iter()
                            .map(|w| format!("\"{w}\""))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
                );
                Vec::new()
            }
            Some(n) => self
                .string_list(n, "`args`")
                .into_iter()
                .map(|x| x.0)
                .collect(),
            None => Vec::new(),
        };
        let mut env = BTreeMap::new();
        if let Some(n) = map.get_node("env") {
            if let Some(m) = self.mapping(n, "`env`") {
                for (k, v) in m.iter() {
                    if let Some(s) = self.scalar(v, &format!("env `{}`", k.as_str())) {
                        env.insert(k.as_str().to_string(), s.as_str().to_string());
                    }
                }
            }
        }
        let mut params = serde_json::Map::new();
        if let Some(n) = map.get_node("params") {
            if let Some(m) = self.mapping(n, "`params`") {
                for (k, v) in m.iter() {
                    locs.params.insert(k.as_str().to_string(), key_loc(k));
                    params.insert(k.as_str().to_string(), to_json(v));
                }
            }
        }
        let mut inputs = BTreeMap::new();
        if let Some(n) = map.get_node("inputs") {
            if let Some(m) = self.mapping(n, "`inputs`") {
                for (k, v) in m.iter() {
                    if let Some((input, at)) = self.input(k.as_str(), v) {
                        locs.inputs.insert(k.as_str().to_string(), at);
                        inputs.insert(k.as_str().to_string(), input);
                    }
                }
            }
        }
        let mut outputs = Vec::new();
        if let Some(n) = map.get_node("outputs") {
            for (o, at) in self.string_list(n, "`outputs`") {
                if locs.outputs.insert(o.clone(), at).is_some() {
                    self.err(Diagnostic::error(at, format!("output `{o}` listed twice")));
                } else {
                    outputs.push(o);
                }
            }
        }
        let restart = match map.get_node("restart") {
            Some(n) => self.restart(n),
            None => RestartPolicy::default(),
        };
        let machine = match map.get_node("machine") {
            Some(n) => {
                locs.machine = loc(n);
                self.scalar(n, "`machine`").map(|s| s.as_str().to_string())
            }
            None => None,
        };
        let cpus = match map.get_node("cpus") {
            Some(n) => self.cpus(n),
            None => Vec::new(),
        };
        Some(NodeSpec {
            id,
            path,
            args,
            env,
            params,
            inputs,
            outputs,
            restart,
            machine,
            cpus,
            locs,
        })
    }

    fn cpus(&mut self, n: &Node) -> Vec<usize> {
        let available = std::thread::available_parallelism()
            .map(|c| c.get())
            .unwrap_or(1);
        let mut out = Vec::new();
        for (text, at) in self.string_list(n, "`cpus`") {
            match text.parse::<usize>() {
                Ok(c) if c < available => out.push(c),
                Ok(c) => self.err(
                    Diagnostic::warning(at, format!("CPU {c} does not exist on this machine ({available} CPUs); it is ignored here"))
                        .help("CPUs are numbered from 0; the graph may be meant for another machine"),
                ),
                Err(_) => self.err(Diagnostic::error(at, format!("`cpus` takes CPU numbers, found `{text}`")).help("e.g. `cpus: [0]` or `cpus: [2, 3]`")),
            }
        }
        out
    }

    fn input(&mut self, name: &str, v: &Node) -> Option<(InputSpec, Loc)> {
        let mut spec = InputSpec {
            source: Source::Timer { period_ns: 0 },
            queue_size: DEFAULT_QUEUE_SIZE,
            queue_set: false,
            policy: QueuePolicy::DropOldest,
            remote: RemoteOpts::default(),
        };
        let src_node = match v {
            Node::Mapping(m) => {
                self.check_keys(m, INPUT_KEYS, &format!("input `{name}`"));
                spec.remote = self.remote_opts(m);
                if let Some(q) = m.get_node("queue_size") {
                    if let Some(n) = self.uint_in(q, "`queue_size`", 1, MAX_QUEUE_SIZE as u64) {
                        spec.queue_size = n as usize;
                        spec.queue_set = true;
                    }
                }
                if let Some(p) = m.get_node("policy") {
                    if let Some(s) = self.scalar(p, "`policy`") {
                        spec.policy = match s.as_str() {
                            "drop_oldest" => QueuePolicy::DropOldest,
                            "block" => QueuePolicy::Block,
                            other => {
                                self.err(
                                    Diagnostic::error(loc(p), format!("unknown queue policy `{other}`"))
                                        .help("use `drop_oldest` (latest data wins) or `block` (no loss, back-pressure)"),
                                );
                                QueuePolicy::DropOldest
                            }
                        };
                    }
                }
                match m.get_node("source") {
                    Some(s) => s,
                    None => {
                        self.err(
                            Diagnostic::error(loc(v), format!("input `{name}` has no `source`"))
                                .help("add `source: NODE/OUTPUT`"),
                        );
                        return None;
                    }
                }
            }
            other => other,
        };
        let text = self.scalar(src_node, &format!("input `{name}`"))?.as_str();
        let at = loc(src_node);
        match parse_source(text) {
            Ok(source) => spec.source = source,
            Err(help) => {
                self.err(
                    Diagnostic::error(
                        at,
                        format!("input `{name}`: `{text}` is not a valid source"),
                    )
                    .help(help),
                );
                return None;
            }
        }
        Some((spec, at))
    }

    fn restart(&mut self, n: &Node) -> RestartPolicy {
        let mut policy = RestartPolicy::default();
        let mode_node = match n {
            Node::Mapping(m) => {
                self.check_keys(m, RESTART_KEYS, "`restart`");
                if let Some(v) = m.get_node("max_restarts") {
                    if let Some(x) = self.uint_in(v, "`max_restarts`", 0, MAX_RESTARTS) {
                        policy.max_restarts = x as u32;
                    }
                }
                if let Some(v) = m.get_node("backoff_ms") {
                    if let Some(x) = self.uint_in(v, "`backoff_ms`", 0, MAX_BACKOFF_MS) {
                        policy.backoff_ms = x;
                    }
                }
                if let Some(v) = m.get_node("max_backoff_ms") {
                    if let Some(x) = self.uint_in(v, "`max_backoff_ms`", 0, MAX_BACKOFF_MS) {
                        policy.max_backoff_ms = x;
                    }
                }
                m.get_node("policy")
            }
            other => Some(other),
        };
        if let Some(mn) = mode_node {
            if let Some(s) = self.scalar(mn, "`restart`") {
                policy.mode = match s.as_str() {
                    "never" => RestartMode::Never,
                    "on-failure" | "on_failure" => RestartMode::OnFailure,
                    "always" => RestartMode::Always,
                    other => {
                        self.err(
                            Diagnostic::error(loc(mn), format!("unknown restart policy `{other}`"))
                                .help("use `never`, `on-failure` or `always`"),
                        );
                        RestartMode::Never
                    }
                };
            }
        }
        policy
    }
}

/// Longest graph name (it prefixes shared-memory file names).
pub const MAX_GRAPH_NAME: usize = 24;

fn is_graph_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_GRAPH_NAME
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The graph name when the file sets none: its file stem, with other characters as `_`.
fn default_graph_name(base_file: &Path) -> String {
    let stem = base_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let clean: String = stem
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .take(MAX_GRAPH_NAME)
        .collect();
    if clean.is_empty() {
        "graph".into()
    } else {
        clean
    }
}

/// A YAML value as JSON, with YAML's plain-scalar typing (quoted values stay strings).
pub fn to_json(n: &Node) -> serde_json::Value {
    use serde_json::Value;
    match n {
        Node::Scalar(s) => {
            let t = s.as_str();
            if !s.may_coerce() {
                return Value::String(t.to_string());
            }
            match t {
                "true" | "True" | "TRUE" => return Value::Bool(true),
                "false" | "False" | "FALSE" => return Value::Bool(false),
                "~" | "null" | "Null" | "NULL" => return Value::Null,
                _ => {}
            }
            if let Ok(i) = t.parse::<i64>() {
                return Value::from(i);
            }
            if let Some(f) = t.parse::<f64>().ok().and_then(serde_json::Number::from_f64) {
                return Value::Number(f);
            }
            Value::String(t.to_string())
        }
        Node::Sequence(seq) => Value::Array(seq.iter().map(to_json).collect()),
        Node::Mapping(m) => Value::Object(
            m.iter()
                .map(|(k, v)| (k.as_str().to_string(), to_json(v)))
                .collect(),
        ),
    }
}
