//! Checks of edges between machines: a codec must suit the message type it packs, one output
//! reaches a machine in one codec, machines that share edges must be able to reach each other,
//! and the per-machine names must fit.

use crate::convert::MAX_GRAPH_NAME;
use crate::diag::Diagnostic;
use crate::manifest::Manifests;
use crate::placement::{crossing_edges, instance_name, machine_of, CrossingEdge};
use crate::remote::Codec;
use crate::spec::{Graph, Source};

/// Findings about `graph`'s crossing edges (nothing when it declares no machines).
pub fn check(graph: &Graph, manifests: &Manifests, diags: &mut Vec<Diagnostic>) {
    if graph.machines.is_empty() {
        return;
    }
    instance_names(graph, diags);
    codecs_fit(graph, manifests, diags);
    let edges = crossing_edges(graph);
    one_codec_per_machine(graph, &edges, diags);
    machines_dial(graph, &edges, diags);
}

/// Every machine's shared-memory name (`<graph>_<machine>`) fits.
fn instance_names(graph: &Graph, diags: &mut Vec<Diagnostic>) {
    for name in graph.machines.keys() {
        let inst = instance_name(&graph.name, name);
        if inst.len() > MAX_GRAPH_NAME {
            let m = &graph.machines[name];
            diags.push(
                Diagnostic::error(m.loc, format!("graph `{}` on machine `{name}` is named `{inst}` in shared memory ({} > {MAX_GRAPH_NAME} characters)", graph.name, inst.len()))
                    .help("shorten the graph's `name:` or the machine's name"),
            );
        }
    }
}

/// An image codec on an edge that crosses machines carries images.
fn codecs_fit(graph: &Graph, manifests: &Manifests, diags: &mut Vec<Diagnostic>) {
    for reader in &graph.nodes {
        let to = machine_of(graph, reader);
        for (input, spec) in &reader.inputs {
            let Source::Node { node, output } = &spec.source else {
                continue;
            };
            let Some(writer) = graph.node(node) else {
                continue;
            };
            let at = reader
                .locs
                .inputs
                .get(input)
                .copied()
                .unwrap_or(reader.locs.id);
            let from = machine_of(graph, writer);
            // A codec on a local edge is allowed and unused: it applies once a `machine:` line
            // moves one end, so moving a node stays a one-line change.
            if from == to {
                continue;
            }
            let kind = manifests
                .get(node)
                .and_then(|m| m.outputs.get(output))
                .map(|p| p.kind.as_str());
            let fits = match spec.remote.codec {
                Codec::Jpeg { .. } => kind.is_none_or(|k| k == "frame"),
                Codec::Png => kind.is_none_or(|k| k == "frame" || k == "attention_map"),
                _ => true,
            };
            if !fits {
                diags.push(
                    Diagnostic::error(
                        at,
                        format!(
                            "codec `{}` packs images, but `{node}/{output}` sends `{}`",
                            spec.remote.codec.name(),
                            kind.unwrap_or("?")
                        ),
                    )
                    .help("use raw, lz4 or zstd for other messages"),
                );
            }
        }
    }
}

/// One stream per output crosses to a machine: its readers there share a codec.
fn one_codec_per_machine(graph: &Graph, edges: &[CrossingEdge], diags: &mut Vec<Diagnostic>) {
    for (i, a) in edges.iter().enumerate() {
        for b in &edges[i + 1..] {
            if a.node != b.node || a.output != b.output {
                continue;
            }
            for (m, reader, input) in &a.readers {
                if let Some((_, r2, i2)) = b.readers.iter().find(|r| &r.0 == m) {
                    let at = graph
                        .node(reader)
                        .and_then(|n| n.locs.inputs.get(input).copied())
                        .unwrap_or_default();
                    diags.push(
                        Diagnostic::error(at, format!("inputs `{reader}.{input}` and `{r2}.{i2}` read `{}/{}` on machine `{m}` with different codecs ({}, {})", a.node, a.output, a.codec.name(), b.codec.name()))
                            .help("one stream per output crosses to a machine; give both the same codec"),
                    );
                }
            }
        }
    }
}

/// Two machines that share edges can reach each other: one listens, the other connects.
fn machines_dial(graph: &Graph, edges: &[CrossingEdge], diags: &mut Vec<Diagnostic>) {
    let mut pairs: Vec<(String, String)> = Vec::new();
    for e in edges {
        for (m, _, _) in &e.readers {
            let pair = if e.from < *m {
                (e.from.clone(), m.clone())
            } else {
                (m.clone(), e.from.clone())
            };
            if !pairs.contains(&pair) {
                pairs.push(pair);
            }
        }
    }
    for (a, b) in pairs {
        let (Some(ma), Some(mb)) = (graph.machines.get(&a), graph.machines.get(&b)) else {
            continue;
        };
        let dials = |x: &crate::spec::Machine, y: &crate::spec::Machine| {
            !x.connect.is_empty() && !y.listen.is_empty()
        };
        if !dials(ma, mb) && !dials(mb, ma) {
            diags.push(
                Diagnostic::error(ma.loc, format!("machines `{a}` and `{b}` share edges but neither connects to the other"))
                    .help(format!("give `{a}` a `listen: tcp/0.0.0.0:7447` and `{b}` a `connect: tcp/<{a}'s address>:7447`")),
            );
        }
    }
}
