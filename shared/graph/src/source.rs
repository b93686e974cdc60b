//! The first step of every tool that takes a graph file (`check`, `graph`, `env`, `run`,
//! `replay`, the benchmarks that run graphs): load the file with its overlays and overrides,
//! check it against the node manifests, hand every diagnostic to the caller as a compiler
//! would print it, then wire the recorders and size the queues.

use crate::check::{check, size_queues, wire_recorders, Manifests};
use crate::resolve::find_workspace;
use crate::Graph;
use std::path::PathBuf;

/// A graph as its user names it on a command line.
#[derive(Debug, Clone, Default)]
pub struct GraphSource {
    /// The graph file (dataflow.yaml).
    pub file: PathBuf,
    /// Overlay files merged by node id, in order.
    pub overlays: Vec<PathBuf>,
    /// `NODE.KEY=VALUE` overrides.
    pub sets: Vec<String>,
}

impl GraphSource {
    /// The file alone, without overlays or overrides.
    pub fn file(file: impl Into<PathBuf>) -> Self {
        Self {
            file: file.into(),
            ..Self::default()
        }
    }
}

/// Loads and checks `src`, giving `say` every diagnostic (rendered with its file, line and
/// key); `None` when there were errors, which `say` has then been told.
pub fn load_checked(src: &GraphSource, say: &mut dyn FnMut(&str)) -> Option<(Graph, Manifests)> {
    let loaded = crate::load(&src.file, &src.overlays, &src.sets);
    let Some(graph) = loaded.graph.clone().filter(|_| !loaded.has_errors()) else {
        say(&format!(
            "{}{}\n",
            loaded.render(),
            loaded.error_totals(&loaded.diagnostics)
        ));
        return None;
    };
    let workspace = find_workspace(&graph.base_dir);
    let (manifests, diags) = check(&graph, workspace.as_deref());
    let errors = diags.iter().filter(|d| d.is_error()).count();
    for d in &diags {
        say(&loaded.sources.render(d));
    }
    if errors > 0 {
        say(&format!("{}\n", loaded.error_totals(&diags)));
        return None;
    }
    let mut graph = graph;
    wire_recorders(&mut graph, &manifests);
    size_queues(&mut graph, &manifests);
    Some((graph, manifests))
}

/// Diagnostics as a command's output (not log lines): written as they are to stderr, where a
/// closed stderr loses them without a panic.
pub fn to_stderr(text: &str) {
    use std::io::Write;
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}
