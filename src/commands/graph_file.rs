//! Loading, checking and printing a graph: `gazeflow check`, `graph` and `env`, and the first
//! step of `run`.

use crate::cli::{GraphArgs, GraphFormat};
use crate::graph_load::load_checked;
use anyhow::{bail, Result};
use gazeflow_graph::runtime::plan;
use gazeflow_graph::Graph;

/// `gazeflow check`.
pub fn check_command(args: &GraphArgs, machine: Option<&str>) -> Result<i32> {
    let Some((graph, _)) = load_checked(args) else {
        return Ok(1);
    };
    let edges: usize = graph.nodes.iter().map(|n| n.inputs.len()).sum();
    println!(
        "{}: ok ({} nodes, {edges} inputs)",
        args.file.display(),
        graph.nodes.len()
    );
    match machine {
        Some(m) => check_machine(&graph, m),
        None => Ok(0),
    }
}

/// `gazeflow check --machine NAME`: this machine's part, and whether its endpoints work.
fn check_machine(graph: &Graph, machine: &str) -> Result<i32> {
    use gazeflow_graph::placement::plan_machine;
    use gazeflow_graph::probe::{can_listen, dial};
    let plan = match plan_machine(graph, machine, 0.0) {
        Ok(p) => p,
        Err(e) => {
            tracing::warn!("{e}");
            return Ok(1);
        }
    };
    let here: Vec<&str> = plan
        .local
        .nodes
        .iter()
        .map(|n| n.id.as_str())
        .filter(|id| !gazeflow_graph::placement::is_bridge(id))
        .collect();
    if here.is_empty() {
        println!("machine {machine}: runs no node of this graph");
    } else {
        println!("machine {machine}: runs {}", here.join(", "));
    }
    if let Some(b) = &plan.bridge {
        for e in &b.egress {
            println!(
                "  sends    {} to {} ({}, {:?})",
                e.key,
                e.to.join(", "),
                e.codec.name(),
                e.reliability
            );
        }
        for e in &b.ingress {
            println!(
                "  receives {} from {} ({}, {:?})",
                e.key,
                e.from,
                e.codec.name(),
                e.reliability
            );
        }
    }
    let Some(m) = graph.machines.get(machine) else {
        return Ok(1);
    };
    let mut failed = 0;
    for e in &m.listen {
        match can_listen(e) {
            Ok(()) => println!("machine {machine}: listen {e} ... ok"),
            Err(why) => {
                failed += 1;
                println!("machine {machine}: listen {e} ... {why}");
            }
        }
    }
    for e in &m.connect {
        match dial(e, std::time::Duration::from_secs(2)) {
            Ok(what) => println!("machine {machine}: connect {e} ... {what}"),
            Err(why) => {
                failed += 1;
                println!("machine {machine}: connect {e} ... {why}");
            }
        }
    }
    if let Some(tls) = &m.tls {
        for (what, p) in [("ca", &tls.ca), ("cert", &tls.cert), ("key", &tls.key)] {
            let path = if p.is_absolute() {
                p.clone()
            } else {
                graph.base_dir.join(p)
            };
            if !path.is_file() {
                failed += 1;
                println!("machine {machine}: tls.{what} {} ... not found (relative to the graph file's folder)", path.display());
            }
        }
    }
    Ok(if failed > 0 { 1 } else { 0 })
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
pub fn env_command(args: &GraphArgs, node: &str, machine: Option<&str>) -> Result<i32> {
    let Some((graph, manifests)) = load_checked(args) else {
        return Ok(1);
    };
    let configs = match machine {
        None => plan(&graph, &manifests, None),
        Some(m) => {
            let mp = gazeflow_graph::placement::plan_machine(&graph, m, 0.0)?;
            let mut configs = plan(&mp.local, &manifests, None);
            gazeflow_graph::placement::finish_bridge_config(&mp, &graph, &manifests, &mut configs)?;
            configs
        }
    };
    let Some(cfg) = configs.get(node) else {
        bail!("no node `{node}` in {}", args.file.display());
    };
    println!("{}", serde_json::to_string(cfg)?);
    Ok(0)
}
