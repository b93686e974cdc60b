//! Drawing a graph as Mermaid or Graphviz DOT, with machines as clusters.

use crate::spec::{Graph, NodeSpec, Source};
use std::collections::BTreeMap;
use std::fmt::Write;

fn by_machine(graph: &Graph) -> BTreeMap<Option<&str>, Vec<&NodeSpec>> {
    let mut groups: BTreeMap<Option<&str>, Vec<&NodeSpec>> = BTreeMap::new();
    for n in &graph.nodes {
        groups.entry(n.machine.as_deref()).or_default().push(n);
    }
    groups
}

fn timer_label(period_ns: u64) -> String {
    let hz = 1e9 / period_ns as f64;
    if (hz - hz.round()).abs() < 1e-6 {
        format!("timer {} Hz", hz.round())
    } else {
        format!("timer {:.3} ms", period_ns as f64 / 1e6)
    }
}

fn safe(id: &str) -> String {
    id.replace('-', "_")
}

/// Mermaid flowchart text (GitHub and most Markdown viewers draw it).
pub fn mermaid(graph: &Graph) -> String {
    let mut s = String::from("flowchart LR\n");
    for (machine, nodes) in by_machine(graph) {
        let indent = if let Some(m) = machine {
            let _ = writeln!(s, "  subgraph machine_{}[\"machine: {m}\"]", safe(m));
            "    "
        } else {
            "  "
        };
        for n in nodes {
            let _ = writeln!(
                s,
                "{indent}{}[\"{}<br/><small>{}</small>\"]",
                safe(&n.id),
                n.id,
                n.path
            );
        }
        if machine.is_some() {
            s.push_str("  end\n");
        }
    }
    for n in &graph.nodes {
        for (name, input) in &n.inputs {
            match &input.source {
                Source::Node { node, output } => {
                    let _ = writeln!(
                        s,
                        "  {} -- \"{output} → {name}\" --> {}",
                        safe(node),
                        safe(&n.id)
                    );
                }
                Source::Timer { period_ns } => {
                    let t = format!("timer_{}_{}", safe(&n.id), safe(name));
                    let _ = writeln!(
                        s,
                        "  {t}((\"{}\")) -- \"{name}\" --> {}",
                        timer_label(*period_ns),
                        safe(&n.id)
                    );
                }
            }
        }
    }
    s
}

/// Graphviz DOT text (`dot -Tsvg`).
pub fn dot(graph: &Graph) -> String {
    let mut s = format!(
        "digraph \"{}\" {{\n  rankdir=LR;\n  node [shape=box, style=rounded];\n",
        graph.name
    );
    for (machine, nodes) in by_machine(graph) {
        if let Some(m) = machine {
            let _ = writeln!(
                s,
                "  subgraph \"cluster_{m}\" {{\n    label=\"machine: {m}\";"
            );
        }
        for n in nodes {
            let _ = writeln!(s, "    \"{}\" [label=\"{}\\n{}\"];", n.id, n.id, n.path);
        }
        if machine.is_some() {
            s.push_str("  }\n");
        }
    }
    for n in &graph.nodes {
        for (name, input) in &n.inputs {
            match &input.source {
                Source::Node { node, output } => {
                    let _ = writeln!(
                        s,
                        "  \"{node}\" -> \"{}\" [label=\"{output} → {name}\"];",
                        n.id
                    );
                }
                Source::Timer { period_ns } => {
                    let t = format!("timer:{}:{}", n.id, name);
                    let _ = writeln!(s, "  \"{t}\" [shape=circle, label=\"{}\"];\n  \"{t}\" -> \"{}\" [label=\"{name}\"];", timer_label(*period_ns), n.id);
                }
            }
        }
    }
    s.push_str("}\n");
    s
}
