//! The first step of every command that takes a graph file (`check`, `graph`, `env`, `run`,
//! `replay`, `bench logger`): load, check, print every diagnostic, then wire recorders and size
//! queues. Its own module, so commands and benchmarks both use it without depending on each
//! other.

use crate::cli::GraphArgs;
use gazeflow_graph::check::{check, size_queues, wire_recorders, Manifests};
use gazeflow_graph::resolve::find_workspace;
use gazeflow_graph::Graph;

/// Loads and checks; prints every diagnostic; `None` when there were errors.
pub fn load_checked(args: &GraphArgs) -> Option<(Graph, Manifests)> {
    let loaded = gazeflow_graph::load(&args.file, &args.overlays, &args.sets);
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

/// Diagnostics are the command's output (as a compiler's are), not log lines: written as they
/// are, and a closed stderr loses them without a panic.
fn say(text: &str) {
    use std::io::Write;
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}
