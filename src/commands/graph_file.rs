//! Loading, checking and printing a graph: `gazeflow check`, `graph` and `env`, and the first
//! step of `run`.

use crate::cli::{GraphArgs, GraphFormat};
use anyhow::{bail, Result};
use gazeflow_graph::check::{check, wire_recorders, Manifests};
use gazeflow_graph::resolve::find_workspace;
use gazeflow_graph::runtime::plan;
use gazeflow_graph::Graph;

/// Loads and checks; prints every diagnostic; `None` when there were errors.
pub fn load_checked(args: &GraphArgs) -> Option<(Graph, Manifests)> {
    let loaded = gazeflow_graph::load(&args.file, &args.overlays, &args.sets);
    let Some(graph) = loaded.graph.clone().filter(|_| !loaded.has_errors()) else {
        eprint!("{}", loaded.render());
        let n = loaded.diagnostics.iter().filter(|d| d.is_error()).count();
        eprintln!("{}: {n} error(s)", args.file.display());
        return None;
    };
    let workspace = find_workspace(&graph.base_dir);
    let (manifests, diags) = check(&graph, workspace.as_deref());
    let errors = diags.iter().filter(|d| d.is_error()).count();
    for d in &diags {
        eprint!("{}", loaded.sources.render(d));
    }
    if errors > 0 {
        eprintln!("{}: {errors} error(s)", args.file.display());
        return None;
    }
    let mut graph = graph;
    wire_recorders(&mut graph, &manifests);
    Some((graph, manifests))
}

/// `gazeflow check`.
pub fn check_command(args: &GraphArgs) -> Result<i32> {
    match load_checked(args) {
        Some((graph, _)) => {
            let edges: usize = graph.nodes.iter().map(|n| n.inputs.len()).sum();
            println!(
                "{}: ok ({} nodes, {edges} inputs)",
                args.file.display(),
                graph.nodes.len()
            );
            Ok(0)
        }
        None => Ok(1),
    }
}

/// `gazeflow graph`.
pub fn graph_command(args: &GraphArgs, format: GraphFormat) -> Result<i32> {
    let Some((graph, _)) = load_checked(args) else {
        return Ok(1);
    };
    print!(
        "{}",
        match format {
            GraphFormat::Mermaid => gazeflow_graph::render::mermaid(&graph),
            GraphFormat::Dot => gazeflow_graph::render::dot(&graph),
        }
    );
    Ok(0)
}

/// `gazeflow env`: the settings a node gets, for starting it by hand.
pub fn env_command(args: &GraphArgs, node: &str) -> Result<i32> {
    let Some((graph, manifests)) = load_checked(args) else {
        return Ok(1);
    };
    let configs = plan(&graph, &manifests, None);
    let Some(cfg) = configs.get(node) else {
        bail!("no node `{node}` in {}", args.file.display());
    };
    println!("{}", serde_json::to_string(cfg)?);
    Ok(0)
}
