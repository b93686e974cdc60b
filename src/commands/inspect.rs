//! Talking to running graphs: `gazeflow list`, `logs` and `restart`.

use anyhow::{bail, Context, Result};
use gazeflow_launcher::rundir::{known_graphs, live_launcher, log_dir};
use gazeflow_launcher::server::request;
use gazeflow_node::proto::ToolRequest;
use gazeflow_node::view::{GraphView, ToolReply};
use std::io::{Read, Seek, SeekFrom};

fn running() -> Vec<GraphView> {
    known_graphs()
        .into_iter()
        .filter(|g| live_launcher(g).is_some())
        .filter_map(|g| match request(&g, &ToolRequest::List) {
            Ok(ToolReply::Graph(v)) => Some(v),
            _ => None,
        })
        .collect()
}

/// `gazeflow list`.
pub fn list(json: bool) -> Result<i32> {
    let graphs = running();
    if json {
        for g in &graphs {
            println!("{}", serde_json::to_string(g)?);
        }
        return Ok(0);
    }
    if graphs.is_empty() {
        println!("no running graphs");
        return Ok(0);
    }
    for g in graphs {
        println!(
            "graph {} (launcher pid {}, up {:.0} s)",
            g.graph, g.pid, g.uptime_s
        );
        println!(
            "  {:<16} {:>8} {:<10} {:>8}  ports",
            "node", "pid", "status", "restarts"
        );
        for n in &g.nodes {
            let pid = n.pid.map(|p| p.to_string()).unwrap_or_else(|| "-".into());
            let mut ports: Vec<String> = n
                .outputs
                .iter()
                .map(|(k, p)| format!("{k}→ {:.1} Hz ({})", p.rate_hz, p.count))
                .collect();
            ports.extend(n.inputs.iter().map(|(k, p)| {
                format!(
                    "→{k} {:.1} Hz ({}, {} dropped, {} malformed{})",
                    p.rate_hz,
                    p.count,
                    p.dropped,
                    p.malformed,
                    if p.foreign > 0 {
                        format!(", {} foreign", p.foreign)
                    } else {
                        String::new()
                    }
                )
            }));
            println!(
                "  {:<16} {:>8} {:<10} {:>8}  {}",
                n.id,
                pid,
                format!("{:?}", n.status).to_lowercase(),
                n.restarts,
                ports.join("; ")
            );
            if let Some(note) = &n.note {
                println!("  {:<16} {}", "", note);
            }
        }
    }
    Ok(0)
}

fn pick_graph(node: &str, graph: Option<&str>) -> Result<String> {
    if let Some(g) = graph {
        return Ok(g.to_string());
    }
    let with_node: Vec<String> = running()
        .into_iter()
        .filter(|g| g.nodes.iter().any(|n| n.id == node))
        .map(|g| g.graph)
        .collect();
    match with_node.as_slice() {
        [one] => Ok(one.clone()),
        [] => bail!("no running graph has a node `{node}`; name the graph with --graph"),
        many => bail!(
            "several running graphs have a node `{node}` ({}); choose one with --graph",
            many.join(", ")
        ),
    }
}

/// `gazeflow logs`.
pub fn logs(node: &str, graph: Option<&str>, follow: bool) -> Result<i32> {
    let live = pick_graph(node, graph).and_then(|g| {
        running()
            .into_iter()
            .find(|v| v.graph == g)
            .and_then(|v| v.nodes.into_iter().find(|n| n.id == node))
            .map(|n| std::path::PathBuf::from(n.log))
            .with_context(|| format!("graph `{g}` has no node `{node}`"))
    });
    let path = match live {
        Ok(p) => p,
        Err(e) if graph.is_some() => {
            let p = log_dir(&std::env::current_dir()?, graph.unwrap_or_default())
                .join(format!("{node}.log"));
            if p.is_file() {
                p
            } else {
                return Err(e);
            }
        }
        Err(e) => {
            // Not running: look for a finished run's log in this folder.
            let base = std::env::current_dir()?.join(".gazeflow").join("logs");
            let found = std::fs::read_dir(&base)
                .ok()
                .into_iter()
                .flatten()
                .filter_map(|e| e.ok())
                .map(|e| e.path().join(format!("{node}.log")))
                .find(|p| p.is_file());
            found.ok_or(e)?
        }
    };
    let mut file =
        std::fs::File::open(&path).with_context(|| format!("cannot open {}", path.display()))?;
    let mut text = String::new();
    file.read_to_string(&mut text)?;
    print!("{text}");
    if !follow {
        return Ok(0);
    }
    loop {
        std::thread::sleep(std::time::Duration::from_millis(200));
        let pos = file.stream_position()?;
        let len = file.metadata()?.len();
        if len < pos {
            file.seek(SeekFrom::Start(0))?;
        }
        let mut more = String::new();
        file.read_to_string(&mut more)?;
        print!("{more}");
    }
}

/// `gazeflow restart`.
pub fn restart(node: &str, path: Option<String>, graph: Option<&str>) -> Result<i32> {
    let g = pick_graph(node, graph)?;
    match request(
        &g,
        &ToolRequest::Restart {
            node: node.to_string(),
            path,
        },
    )? {
        ToolReply::Ok { message } => {
            println!("{message}");
            Ok(0)
        }
        ToolReply::Error { message } => {
            tracing::error!("{message}");
            Ok(1)
        }
        ToolReply::Graph(_) => bail!("unexpected reply from the launcher"),
    }
}
