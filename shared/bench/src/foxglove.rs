//! The live view's cost: a test-pattern camera at 848x480 / 30 FPS behind the foxglove-bridge
//! node, watched by 1 or 3 clients of the Foxglove WebSocket protocol's own JavaScript client
//! (`tests/foxglove/client.cjs`, run by Node.js, as the Foxglove app is JavaScript too). Per
//! case: the time from a frame's publish to its arrival in the client (p50, p99, max), what the
//! clients received and skipped, and the bridge's share of one core while they watched.

use anyhow::{bail, Context, Result};
use gazeflow_graph::source::{load_checked, to_stderr, GraphSource};
use gazeflow_launcher::{self as launcher, rundir, server, RunOptions};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

#[derive(Serialize)]
struct Case {
    case: String,
    clients: usize,
    image_codec: String,
    downscale: u32,
    received: u64,
    skipped: u64,
    fps: f64,
    mb_per_s: f64,
    p50_us: f64,
    p99_us: f64,
    max_us: f64,
    bridge_cpu_percent: f64,
}

const GRAPH: &str = "bench_foxglove";

fn client_script(workspace: &Path) -> Result<PathBuf> {
    let script = workspace.join("tests/foxglove/client.cjs");
    let modules = workspace.join("tests/foxglove/node_modules/@foxglove/ws-protocol");
    if !modules.is_dir() {
        bail!(
            "this benchmark runs the Foxglove protocol's own client with Node.js: install it with `npm ci --prefix {}` (tests/run does)",
            workspace.join("tests/foxglove").display()
        );
    }
    Ok(script)
}

/// CPU seconds (user + system) of process `pid` so far.
fn cpu_seconds(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    Some(ticks / hz)
}

/// The bridge's pid, from the running launcher.
fn bridge_pid() -> Option<u32> {
    match server::request(GRAPH, &gazeflow_node::proto::ToolRequest::List).ok()? {
        gazeflow_node::view::ToolReply::Graph(v) => v.nodes.iter().find(|n| n.id == "live")?.pid,
        _ => None,
    }
}

fn run_clients(
    script: &Path,
    port: u16,
    clients: usize,
    secs: u32,
) -> Result<Vec<serde_json::Value>> {
    let url = format!("ws://127.0.0.1:{port}");
    let children: Vec<_> = (0..clients)
        .map(|_| {
            Command::new("node")
                .arg(script)
                .args(["latency", &url, &secs.to_string(), "cam/frame"])
                .stdin(Stdio::null())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .context("cannot start `node` (Node.js is needed for this benchmark)")
        })
        .collect::<Result<_>>()?;
    let mut out = Vec::new();
    for c in children {
        let o = c.wait_with_output()?;
        if !o.status.success() {
            bail!("client failed: {}", String::from_utf8_lossy(&o.stderr));
        }
        out.push(serde_json::from_slice(&o.stdout).context("client's summary")?);
    }
    Ok(out)
}

fn case(dir: &Path, script: &Path, look: (usize, &str, u32), secs: u32) -> Result<Case> {
    let (clients, codec, downscale) = look;
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let text = format!(
        "name: {GRAPH}\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {{fps: 30}}\n  - id: live\n    path: foxglove-bridge\n    params: {{address: \"127.0.0.1:{port}\", image_codec: {codec}, downscale: {downscale}, health_hz: 0}}\n"
    );
    let file = dir.join("bench-foxglove.yaml");
    std::fs::write(&file, text)?;
    let args = GraphSource {
        file,
        overlays: Vec::new(),
        sets: Vec::new(),
    };
    let (graph, manifests) =
        load_checked(&args, &mut to_stderr).context("the benchmark graph does not check")?;
    let opts = RunOptions::quiet(
        dir.to_owned(),
        Some(Duration::from_secs(u64::from(secs) + 8)),
    );
    let launcher = std::thread::spawn(move || launcher::run(&graph, &manifests, &opts));
    let mut pid = None;
    for _ in 0..600 {
        if rundir::live_launcher(GRAPH).is_some() {
            pid = bridge_pid();
            if pid.is_some() {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let pid = pid.context("the bridge did not start")?;
    std::thread::sleep(Duration::from_secs(2));
    let cpu0 = cpu_seconds(pid);
    let summaries = run_clients(script, port, clients, secs)?;
    let cpu1 = cpu_seconds(pid);
    launcher
        .join()
        .map_err(|_| anyhow::anyhow!("launcher thread panicked"))??;
    let get = |k: &str| -> Vec<f64> {
        summaries
            .iter()
            .map(|s| s[k].as_f64().unwrap_or(0.0))
            .collect()
    };
    let worst = |k: &str| get(k).into_iter().fold(0.0, f64::max);
    let mean = |k: &str| get(k).iter().sum::<f64>() / clients as f64;
    let received: f64 = get("received").iter().sum();
    let cpu = match (cpu0, cpu1) {
        (Some(a), Some(b)) => (b - a) / f64::from(secs) * 100.0,
        _ => f64::NAN,
    };
    Ok(Case {
        case: if downscale > 1 {
            format!("848x480 rgb8 at 30 FPS, {clients} client(s), {codec}, 1/{downscale} size")
        } else {
            format!("848x480 rgb8 at 30 FPS, {clients} client(s), {codec}")
        },
        clients,
        image_codec: codec.into(),
        downscale,
        received: received as u64,
        skipped: get("skipped").iter().sum::<f64>() as u64,
        fps: mean("received") / f64::from(secs),
        mb_per_s: get("bytes").iter().sum::<f64>() / f64::from(secs) / 1e6,
        p50_us: mean("p50_us"),
        p99_us: worst("p99_us"),
        max_us: worst("max_us"),
        bridge_cpu_percent: cpu,
    })
}

/// `gazeflow bench foxglove`.
pub fn main(json: bool, secs: u32) -> Result<i32> {
    let dir = std::env::current_dir()?.join(".gazeflow/bench");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let workspace = gazeflow_graph::resolve::find_workspace(&dir)
        .context("this benchmark needs the gazeflow source tree (its nodes and tests/foxglove)")?;
    let script = client_script(&workspace)?;
    let mut cases = Vec::new();
    let looks = [
        (1, "raw", 1),
        (3, "raw", 1),
        (1, "jpeg", 1),
        (3, "jpeg", 1),
        (1, "jpeg", 2),
    ];
    for look in looks {
        if !json {
            eprintln!(
                "[bench] {} client(s), {}, downscale {} ...",
                look.0, look.1, look.2
            );
        }
        cases.push(case(&dir, &script, look, secs)?);
    }
    let _ = std::fs::remove_file(dir.join("bench-foxglove.yaml"));
    if json {
        for c in &cases {
            println!("{}", serde_json::to_string(c)?);
        }
        return Ok(0);
    }
    println!(
        "{:<56} {:>6} {:>7} {:>8} {:>9} {:>9} {:>9} {:>8}",
        "case", "fps", "skipped", "MB/s", "p50 µs", "p99 µs", "max µs", "cpu %"
    );
    for c in &cases {
        println!(
            "{:<56} {:>6.1} {:>7} {:>8.1} {:>9.0} {:>9.0} {:>9.0} {:>8.1}",
            c.case,
            c.fps,
            c.skipped,
            c.mb_per_s,
            c.p50_us,
            c.p99_us,
            c.max_us,
            c.bridge_cpu_percent
        );
    }
    Ok(0)
}
