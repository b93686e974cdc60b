//! The keys of one node entry: `id`, `path`, `args`, `env`, `params`, `inputs`, `outputs`,
//! `restart`, `machine`, `cpus`.

use super::{key_loc, loc, parse_source, to_json, Converter, INPUT_KEYS, NODE_KEYS, RESTART_KEYS};
use crate::diag::{Diagnostic, Loc};
use crate::remote::RemoteOpts;
use crate::spec::*;
use marked_yaml::types::MarkedMappingNode;
use marked_yaml::Node;
use std::collections::BTreeMap;

impl Converter {
    /// One entry of `nodes:`; `None` when it has no usable id.
    pub(super) fn node(&mut self, item: &Node) -> Option<NodeSpec> {
        let map = self.mapping(item, "a node entry")?;
        self.check_keys(map, NODE_KEYS, "a node");
        let mut locs = NodeLocs::default();
        let id = self.node_id(item, map, &mut locs)?;
        let path = self.node_path(map, &id, &mut locs);
        let args = match map.get_node("args") {
            Some(n) => self.args(n),
            None => Vec::new(),
        };
        let env = match map.get_node("env") {
            Some(n) => self.env(n),
            None => BTreeMap::new(),
        };
        let mut params = serde_json::Map::new();
        if let Some(m) = map
            .get_node("params")
            .and_then(|n| self.mapping(n, "`params`"))
        {
            for (k, v) in m.iter() {
                locs.params.insert(k.as_str().to_string(), key_loc(k));
                params.insert(k.as_str().to_string(), to_json(v));
            }
        }
        let mut inputs = BTreeMap::new();
        if let Some(m) = map
            .get_node("inputs")
            .and_then(|n| self.mapping(n, "`inputs`"))
        {
            for (k, v) in m.iter() {
                if let Some((input, at)) = self.input(k.as_str(), v) {
                    locs.inputs.insert(k.as_str().to_string(), at);
                    inputs.insert(k.as_str().to_string(), input);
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

    /// The node's `id`, present and made of the characters service and file names allow.
    fn node_id(
        &mut self,
        item: &Node,
        map: &MarkedMappingNode,
        locs: &mut NodeLocs,
    ) -> Option<String> {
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
        Some(id)
    }

    /// The node's `path`, present and not empty.
    fn node_path(&mut self, map: &MarkedMappingNode, id: &str, locs: &mut NodeLocs) -> String {
        const HELP: &str =
            "set `path:` to a workspace node name (e.g. `test-pattern`), a file, or a program";
        let Some(n) = map.get_node("path") else {
            self.err(Diagnostic::error(locs.id, format!("node `{id}` has no `path`")).help(HELP));
            return String::new();
        };
        locs.path = loc(n);
        let path = self
            .scalar(n, "`path`")
            .map(|s| s.as_str().to_string())
            .unwrap_or_default();
        if path.trim().is_empty() {
            self.err(
                Diagnostic::error(locs.path, format!("node `{id}` has an empty `path`")).help(HELP),
            );
        }
        path
    }

    /// `args`: a list; a shell string is refused with the list it should be.
    fn args(&mut self, n: &Node) -> Vec<String> {
        match n {
            Node::Scalar(s) if !s.as_str().is_empty() => {
                let words: Vec<String> = s
                    .as_str()
                    .split_whitespace()
                    .map(|w| format!("\"{w}\""))
                    .collect();
                self.err(
                    Diagnostic::error(
                        Loc::of(s.span()),
                        "`args` must be a list, not a shell string",
                    )
                    .help(format!("write `args: [{}]`", words.join(", "))),
                );
                Vec::new()
            }
            n => self
                .string_list(n, "`args`")
                .into_iter()
                .map(|x| x.0)
                .collect(),
        }
    }

    /// `env`: a mapping of names to scalar values.
    fn env(&mut self, n: &Node) -> BTreeMap<String, String> {
        let mut env = BTreeMap::new();
        if let Some(m) = self.mapping(n, "`env`") {
            for (k, v) in m.iter() {
                if let Some(s) = self.scalar(v, &format!("env `{}`", k.as_str())) {
                    env.insert(k.as_str().to_string(), s.as_str().to_string());
                }
            }
        }
        env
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
                    .help(help.0),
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
