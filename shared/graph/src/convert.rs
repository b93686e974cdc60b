//! Turning a merged YAML tree into a typed [`Graph`], reporting every shape error with its
//! location (unknown keys, wrong value types, malformed sources) instead of stopping at the first.

use crate::diag::{did_you_mean, Diagnostic, Loc};
use crate::spec::*;
use marked_yaml::types::{MarkedMappingNode, MarkedScalarNode};
use marked_yaml::Node;
use std::collections::BTreeMap;
use std::path::Path;

mod node_keys;
mod remote_keys;
mod source;

pub use source::{parse_source, SourceError};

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
