//! Semantic checks of a parsed graph against its nodes' manifests: every reference resolves,
//! every edge's types agree, every param is known and typed right, every machine exists.

use crate::diag::{did_you_mean, Diagnostic, Loc};
use crate::manifest::{Manifest, PortDecl};
use crate::resolve::{resolve, NodeProgram};
use crate::spec::{Graph, NodeSpec, QueuePolicy, Source, DEFAULT_QUEUE_SIZE};
use gazeflow_msg::MessageKind;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

pub use crate::manifest::Manifests;

/// Finds the manifest of every node and checks the graph; returns manifests and findings.
pub fn check(graph: &Graph, workspace: Option<&Path>) -> (Manifests, Vec<Diagnostic>) {
    let mut diags = Vec::new();
    let mut manifests = Manifests::new();
    let mut seen: BTreeMap<&str, Loc> = BTreeMap::new();
    for node in &graph.nodes {
        if let Some(first) = seen.insert(&node.id, node.locs.id) {
            diags.push(
                Diagnostic::error(node.locs.id, format!("duplicate node id `{}`", node.id)).help(
                    format!(
                        "the first `{}` is at line {}; ids must be unique",
                        node.id, first.line
                    ),
                ),
            );
            continue;
        }
        if let Some(m) = &node.machine {
            if !graph.machines.contains_key(m) {
                let names: Vec<&str> = graph.machines.keys().map(String::as_str).collect();
                let help = match did_you_mean(m, names.iter().copied()) {
                    Some(s) => format!("did you mean `{s}`?"),
                    None if names.is_empty() => {
                        "declare it under `machines:` with its zenoh endpoints".into()
                    }
                    None => format!("declared machines: {}", names.join(", ")),
                };
                diags.push(
                    Diagnostic::error(
                        node.locs.machine,
                        format!("node `{}` is placed on unknown machine `{m}`", node.id),
                    )
                    .help(help),
                );
            }
        }
        if let Some(m) = manifest_of(graph, workspace, node, &mut diags) {
            manifests.insert(node.id.clone(), m);
        }
    }
    for node in &graph.nodes {
        if let Some(m) = manifests.get(&node.id) {
            check_ports_and_params(node, m, &mut diags);
        }
        check_inputs(graph, node, &manifests, &mut diags);
    }
    check_policies(graph, &mut diags);
    crate::check_remote::check(graph, &manifests, &mut diags);
    (manifests, diags)
}

fn manifest_of(
    graph: &Graph,
    workspace: Option<&Path>,
    node: &NodeSpec,
    diags: &mut Vec<Diagnostic>,
) -> Option<Manifest> {
    if node.path.is_empty() {
        return None;
    }
    let program = resolve(&graph.base_dir, workspace, &node.path);
    match &program {
        NodeProgram::Workspace { crate_dir, .. } => {
            match Manifest::from_file(&crate_dir.join("node.yaml")) {
                Ok(m) => Some(m),
                Err(e) => {
                    diags.push(Diagnostic::error(
                        node.locs.path,
                        format!("node `{}`: {e}", node.id),
                    ));
                    None
                }
            }
        }
        _ if !program.exists() => {
            let help = match &program {
                NodeProgram::Program(_) => "use a workspace node name (a folder in nodes/), a path like ./my_node.py, or a program on PATH",
                _ => "paths are relative to the graph file's folder",
            };
            diags.push(
                Diagnostic::error(
                    node.locs.path,
                    format!("node `{}`: `{}` not found", node.id, node.path),
                )
                .help(help),
            );
            None
        }
        _ => {
            let (prog, mut args) = program.command(workspace, "debug");
            args.extend(node.args.iter().cloned());
            match Manifest::describe(&prog.display().to_string(), &args) {
                Ok(m) => Some(m),
                Err(e) => {
                    diags.push(
                        Diagnostic::warning(
                            node.locs.path,
                            format!(
                                "node `{}`: {e}; its ports are treated as untyped bytes",
                                node.id
                            ),
                        )
                        .help("make the node answer `--describe` (the SDKs do this for you)"),
                    );
                    Some(inferred_manifest(node))
                }
            }
        }
    }
}

/// A manifest that trusts the graph file: every listed port is untyped bytes.
fn inferred_manifest(node: &NodeSpec) -> Manifest {
    let port = |optional| PortDecl {
        kind: "bytes".into(),
        doc: String::new(),
        optional,
    };
    Manifest {
        description: String::new(),
        inputs: node
            .inputs
            .keys()
            .map(|k| (k.clone(), port(false)))
            .collect(),
        outputs: node
            .outputs
            .iter()
            .map(|k| (k.clone(), port(false)))
            .collect(),
        params: BTreeMap::new(),
        recorder: false,
        recorder_queue: None,
    }
}

fn check_ports_and_params(node: &NodeSpec, m: &Manifest, diags: &mut Vec<Diagnostic>) {
    let list = |keys: &mut dyn Iterator<Item = &String>| {
        keys.map(String::as_str).collect::<Vec<_>>().join(", ")
    };
    for out in &node.outputs {
        if !m.outputs.contains_key(out) {
            let at = node.locs.outputs.get(out).copied().unwrap_or(node.locs.id);
            diags.push(
                Diagnostic::error(
                    at,
                    format!("node `{}` ({}) has no output `{out}`", node.id, node.path),
                )
                .help(format!("its outputs: {}", list(&mut m.outputs.keys()))),
            );
        }
    }
    for name in node.inputs.keys() {
        if !m.inputs.contains_key(name) && !m.recorder {
            let at = node.locs.inputs.get(name).copied().unwrap_or(node.locs.id);
            let help = match did_you_mean(name, m.inputs.keys().map(String::as_str)) {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!("its inputs: {}", list(&mut m.inputs.keys())),
            };
            diags.push(
                Diagnostic::error(
                    at,
                    format!("node `{}` ({}) has no input `{name}`", node.id, node.path),
                )
                .help(help),
            );
        }
    }
    for (name, decl) in &m.inputs {
        if !decl.optional && !node.inputs.contains_key(name) {
            diags.push(
                Diagnostic::error(
                    node.locs.id,
                    format!("node `{}` needs input `{name}` ({})", node.id, decl.kind),
                )
                .help(format!("add `inputs: {{{name}: NODE/OUTPUT}}`")),
            );
        }
    }
    for (key, value) in &node.params {
        let at = node.locs.params.get(key).copied().unwrap_or(node.locs.id);
        match m.params.get(key) {
            None => {
                let help = match did_you_mean(key, m.params.keys().map(String::as_str)) {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => format!("its params: {}", list(&mut m.params.keys())),
                };
                diags.push(
                    Diagnostic::error(
                        at,
                        format!("node `{}` ({}) has no param `{key}`", node.id, node.path),
                    )
                    .help(help),
                );
            }
            Some(decl) if !decl.ty.admits(value) => diags.push(
                Diagnostic::error(
                    at,
                    format!(
                        "param `{key}` of node `{}` must be {:?}, found {value}",
                        node.id, decl.ty
                    )
                    .to_lowercase(),
                )
                .help(decl.doc.clone()),
            ),
            Some(decl) => check_value(node, key, value, decl, at, diags),
        }
    }
}

/// A string param with declared `values` must be one of them.
fn check_value(
    node: &NodeSpec,
    key: &str,
    value: &serde_json::Value,
    decl: &crate::manifest::ParamDecl,
    at: Loc,
    diags: &mut Vec<Diagnostic>,
) {
    let Some(text) = value.as_str() else { return };
    if decl.values.is_empty() || decl.values.iter().any(|v| v == text) {
        return;
    }
    let known = decl
        .values
        .iter()
        .map(|v| format!("`{v}`"))
        .collect::<Vec<_>>();
    let help = match did_you_mean(text, decl.values.iter().map(String::as_str)) {
        Some(s) => format!("did you mean `{s}`? ({} takes {})", key, known.join(", ")),
        None => format!("`{key}` takes {}", known.join(", ")),
    };
    diags.push(
        Diagnostic::error(
            at,
            format!("param `{key}` of node `{}` cannot be `{text}`", node.id),
        )
        .help(help),
    );
}

fn check_inputs(
    graph: &Graph,
    node: &NodeSpec,
    manifests: &Manifests,
    diags: &mut Vec<Diagnostic>,
) {
    let ids: BTreeSet<&str> = graph.nodes.iter().map(|n| n.id.as_str()).collect();
    for (name, input) in &node.inputs {
        let at = node.locs.inputs.get(name).copied().unwrap_or(node.locs.id);
        let want = manifests
            .get(&node.id)
            .and_then(|m| m.inputs.get(name))
            .and_then(PortDecl::message_kind);
        let have = match &input.source {
            Source::Timer { .. } => Some(MessageKind::Tick),
            Source::Node { node: src, output } => {
                if !ids.contains(src.as_str()) {
                    let help = match did_you_mean(src, ids.iter().copied()) {
                        Some(s) => format!("did you mean `{s}`?"),
                        None => format!(
                            "nodes in this graph: {}",
                            ids.iter().copied().collect::<Vec<_>>().join(", ")
                        ),
                    };
                    diags.push(Diagnostic::error(at, format!("input `{name}` of node `{}` reads from `{src}/{output}`, but there is no node `{src}`", node.id)).help(help));
                    continue;
                }
                let Some(src_manifest) = manifests.get(src) else {
                    continue;
                };
                match src_manifest.outputs.get(output) {
                    Some(decl) => decl.message_kind(),
                    None => {
                        let outs: Vec<&str> =
                            src_manifest.outputs.keys().map(String::as_str).collect();
                        let help = match did_you_mean(output, outs.iter().copied()) {
                            Some(s) => format!("did you mean `{src}/{s}`?"),
                            None => format!("outputs of `{src}`: {}", outs.join(", ")),
                        };
                        diags.push(Diagnostic::error(at, format!("input `{name}` of node `{}` reads `{src}/{output}`, but `{src}` has no output `{output}`", node.id)).help(help));
                        continue;
                    }
                }
            }
        };
        if let (Some(want), Some(have)) = (want, have) {
            if !want.accepts(have) {
                diags.push(
                    Diagnostic::error(at, format!("type mismatch: input `{name}` of node `{}` takes `{want}`, but `{}` produces `{have}`", node.id, input.source))
                        .help("connect an output of the right type, or put a converting node in between"),
                );
            }
        }
    }
}

/// Every reader of one output must share its queue policy: iceoryx2 turns drop-oldest on or
/// off for a whole service, so one `block` reader would make every other reader block the
/// writer too (a logger on `block` would let a slow model throttle the camera).
fn check_policies(graph: &Graph, diags: &mut Vec<Diagnostic>) {
    let mut first: BTreeMap<(&str, &str), (&str, &str, QueuePolicy)> = BTreeMap::new();
    for node in &graph.nodes {
        for (name, input) in &node.inputs {
            let Source::Node { node: src, output } = &input.source else {
                continue;
            };
            let key = (src.as_str(), output.as_str());
            let Some(&(n0, i0, p0)) = first.get(&key) else {
                first.insert(key, (&node.id, name, input.policy));
                continue;
            };
            if p0 != input.policy {
                let at = node.locs.inputs.get(name).copied().unwrap_or(node.locs.id);
                let word = |p: QueuePolicy| match p {
                    QueuePolicy::Block => "block",
                    QueuePolicy::DropOldest => "drop_oldest",
                };
                diags.push(
                    Diagnostic::error(
                        at,
                        format!(
                            "input `{name}` of node `{}` reads `{src}/{output}` with policy `{}`, but input `{i0}` of node `{n0}` reads it with `{}`",
                            node.id,
                            word(input.policy),
                            word(p0)
                        ),
                    )
                    .help("every reader of one output shares one policy (a shared-memory service drops or blocks for all its readers): give them the same `policy`, e.g. `drop_oldest` with a deeper `queue_size` for the one that must not lose messages"),
                );
            }
        }
    }
}

/// Bytes an input's default queue may hold: four camera frames. A queue the graph file does not
/// size holds as many messages of its kind as fit (at least 4, at most 256), so tiny messages
/// (gaze, detections, commands) never drop for want of slots when a writer flushes a burst.
pub const QUEUE_BYTES: usize = 4 * 848 * 480 * 3;

/// What one message of `kind` typically weighs, for sizing default queues.
fn typical_bytes(kind: MessageKind) -> usize {
    match kind {
        MessageKind::Frame | MessageKind::Bytes => 848 * 480 * 3,
        MessageKind::AttentionMap => 848 * 480,
        MessageKind::GazePoints | MessageKind::Detections => 4096,
        MessageKind::DriveCommand | MessageKind::Tick => 64,
    }
}

/// The default queue of an input reading `kind` (a recorder's rides out a slow disk write).
pub fn default_queue_size(kind: MessageKind, recorder: bool) -> usize {
    let budget = if recorder {
        4 * QUEUE_BYTES
    } else {
        QUEUE_BYTES
    };
    (budget / typical_bytes(kind)).clamp(DEFAULT_QUEUE_SIZE, 256)
}

/// Gives every input whose queue the graph file leaves unset its kind's default size. Run
/// after [`check`] and [`wire_recorders`], before planning.
pub fn size_queues(graph: &mut Graph, manifests: &Manifests) {
    let kind_of = |node: &str, output: &str| {
        manifests
            .get(node)
            .and_then(|m| m.outputs.get(output))
            .and_then(PortDecl::message_kind)
            .unwrap_or(MessageKind::Bytes)
    };
    let mut sizes = Vec::new();
    for node in &graph.nodes {
        let manifest = manifests.get(&node.id);
        let recorder = manifest.is_some_and(|m| m.recorder);
        let fixed = manifest.and_then(|m| m.recorder_queue).filter(|_| recorder);
        for (name, input) in &node.inputs {
            if let (false, Source::Node { node: src, output }) = (input.queue_set, &input.source) {
                let size = fixed
                    .unwrap_or_else(|| default_queue_size(kind_of(src, output), recorder))
                    .max(1);
                sizes.push((node.id.clone(), name.clone(), size));
            }
        }
    }
    for (id, name, size) in sizes {
        if let Some(input) = graph
            .nodes
            .iter_mut()
            .find(|n| n.id == id)
            .and_then(|n| n.inputs.get_mut(&name))
        {
            input.queue_size = size;
        }
    }
}

/// Queue of each input a recorder gets by default: deep enough to ride out a slow disk write,
/// drop-oldest so a recorder never slows the car.
pub const RECORDER_QUEUE: usize = 16;

/// Gives every recorder node that lists no inputs one input per output of every other
/// (non-recorder) node, named `NODE.OUTPUT`. Run after [`check`] and before planning, so the
/// outputs' services are sized for the extra reader.
pub fn wire_recorders(graph: &mut Graph, manifests: &Manifests) {
    let is_recorder = |id: &str| manifests.get(id).is_some_and(|m| m.recorder);
    let mut sources: Vec<(String, String)> = Vec::new();
    for node in graph.nodes.iter().filter(|n| !is_recorder(&n.id)) {
        let mut outs: BTreeSet<&str> = node.outputs.iter().map(String::as_str).collect();
        if let Some(m) = manifests.get(&node.id) {
            outs.extend(m.outputs.keys().map(String::as_str));
        }
        sources.extend(outs.into_iter().map(|o| (node.id.clone(), o.to_string())));
    }
    // A recorder takes the output's own policy: one policy a service (see `check_policies`).
    let policies: Vec<QueuePolicy> = sources
        .iter()
        .map(|(src, out)| {
            let block = graph
                .readers_of(src, out)
                .any(|(_, _, i)| i.policy == QueuePolicy::Block);
            if block {
                QueuePolicy::Block
            } else {
                QueuePolicy::DropOldest
            }
        })
        .collect();
    for node in graph.nodes.iter_mut() {
        if !is_recorder(&node.id) || !node.inputs.is_empty() {
            continue;
        }
        for ((src, output), policy) in sources.iter().zip(&policies) {
            node.inputs.insert(
                format!("{src}.{output}"),
                crate::spec::InputSpec {
                    source: Source::Node {
                        node: src.clone(),
                        output: output.clone(),
                    },
                    queue_size: RECORDER_QUEUE,
                    queue_set: false,
                    policy: *policy,
                    remote: Default::default(),
                },
            );
        }
    }
}
