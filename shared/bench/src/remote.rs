//! `gazeflow bench remote`: a graph split across two machines, played by two network
//! namespaces joined by a veth pair (root only; on loopback otherwise). Each case runs two
//! launchers (`--machine a`, `--machine b`) of release binaries; frame-check on `b` reports
//! one-way latency (source send to sink arrival; both namespaces share one clock) and
//! throughput; a token bucket on the veth stands for the car's Wi-Fi.
//!
//! Right before each unshaped raw case, `zenoh-raw` measures zenoh alone on the same link: the
//! bridge's zenoh, session configuration and publisher settings, a plain `put` of a buffer of
//! the frame's size (`nodes/remote-bridge/src/bin/zenoh-peer.rs`), so each gazeflow row is read
//! against its engine as a ratio of two runs minutes apart.

use crate::{netns, stages};
use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

/// One measured case.
#[derive(Debug, Serialize)]
struct Case {
    case: String,
    link: String,
    codec: String,
    size_bytes: u64,
    sent: u64,
    received: u64,
    lost: u64,
    fps: f64,
    mb_per_s: f64,
    p50_us: f64,
    p99_us: f64,
    max_us: f64,
    target: String,
    met: Option<bool>,
    /// gazeflow / zenoh alone (p50 latency at 30 fps, throughput for the flood).
    #[serde(skip_serializing_if = "Option::is_none")]
    vs_zenoh: Option<f64>,
}

struct Spec {
    name: &'static str,
    source: String,
    frames: u64,
    codec: String,
    reliability: &'static str,
    check_content: bool,
    shaped_mbit: Option<u32>,
    target: &'static str,
}

fn specs(frames: u64, quality: u8, mbit: u32) -> Vec<Spec> {
    let pattern = |fps: f64, n: u64| {
        format!(
            "path: test-pattern\n    params: {{width: 848, height: 480, fps: {fps}, frames: {n}}}"
        )
    };
    let sim = |n: u64| format!("path: camera-source\n    params: {{frames: {n}}}");
    let jpeg = format!("jpeg, quality: {quality}");
    vec![
        Spec {
            name: "raw 1.2 MB frames at 30 fps",
            source: pattern(30.0, frames),
            frames,
            codec: "raw".into(),
            reliability: "reliable",
            check_content: true,
            shaped_mbit: None,
            target: "p50 <= 1.3x zenoh",
        },
        Spec {
            name: "raw 1.2 MB frames, flood",
            source: pattern(0.0, frames * 3),
            frames: frames * 3,
            codec: "raw".into(),
            reliability: "reliable",
            check_content: false,
            shaped_mbit: None,
            target: ">= 0.85x zenoh MB/s",
        },
        Spec {
            name: "jpeg sim frames at 30 fps",
            source: sim(frames),
            frames,
            codec: jpeg.clone(),
            reliability: "latest",
            check_content: false,
            shaped_mbit: None,
            target: "",
        },
        Spec {
            name: "raw 1.2 MB frames at 30 fps, shaped",
            source: pattern(30.0, frames),
            frames,
            codec: "raw".into(),
            reliability: "latest",
            check_content: true,
            shaped_mbit: Some(mbit),
            target: "",
        },
        Spec {
            name: "jpeg sim frames at 30 fps, shaped",
            source: sim(frames),
            frames,
            codec: jpeg.clone(),
            reliability: "latest",
            check_content: false,
            shaped_mbit: Some(mbit),
            target: ">= 29.5 fps",
        },
    ]
}

fn graph_text(spec: &Spec, addr: &str, port: u16, report: &Path) -> String {
    format!(
        "name: bench_remote\nmachines:\n  a: {{listen: tcp/{addr}:{port}}}\n  b: {{connect: tcp/{addr}:{port}}}\nnodes:\n  - id: cam\n    {}\n  - id: check\n    path: frame-check\n    machine: b\n    inputs:\n      frame: {{source: cam/frame, codec: {}, reliability: {}, queue_size: 4}}\n    params: {{check_content: {}, arrivals: true, report: \"{}\"}}\n",
        spec.source,
        spec.codec,
        spec.reliability,
        spec.check_content,
        report.display()
    )
}

fn launcher(
    ns: Option<&str>,
    file: &Path,
    machine: &str,
    stamps: Option<&Path>,
) -> Result<std::process::Child> {
    // The build above may have replaced the running binary, whose own path is then gone.
    let exe = release_binary("gazeflow")?;
    let mut cmd = in_ns(ns, &exe);
    if let Some(dir) = stamps {
        cmd.env("GAZEFLOW_BRIDGE_STAMPS", dir);
    }
    cmd.arg("run").arg(file).args([
        "--machine",
        machine,
        "--release",
        "--no-build",
        "-q",
        "--remote-wait",
        "20",
    ]);
    Ok(cmd.spawn()?)
}

/// The link a case runs over, shaped first when it says so.
fn link(pair: Option<&netns::NetPair>, shaped_mbit: Option<u32>) -> Result<String> {
    Ok(match (pair, shaped_mbit) {
        (Some(p), Some(mbit)) => {
            let delayed = p.shape(mbit, 3).map_err(anyhow::Error::msg)?;
            format!(
                "veth, tbf {mbit} Mbit/s{}",
                if delayed {
                    " + 3 ms netem"
                } else {
                    " (no netem here)"
                }
            )
        }
        (Some(_), None) => "veth".into(),
        (None, _) => "loopback".into(),
    })
}

/// Runs one gazeflow case; raw cases on an unshaped link also stamp each stage, and their
/// breakdown is added to `stages`.
fn run_case(
    spec: &Spec,
    pair: Option<&netns::NetPair>,
    (dir, port): (&Path, u16),
    stages: &mut Vec<stages::StageRow>,
) -> Result<Case> {
    let report = dir.join("report.json");
    let _ = std::fs::remove_file(&report);
    let stamps = (spec.codec == "raw" && spec.shaped_mbit.is_none()).then(|| dir.join("stamps"));
    if let Some(s) = &stamps {
        let _ = std::fs::remove_dir_all(s);
        std::fs::create_dir_all(s)?;
    }
    let addr = if pair.is_some() {
        netns::ADDR_A
    } else {
        "127.0.0.1"
    };
    let file = dir.join("bench-remote.yaml");
    std::fs::write(&file, graph_text(spec, addr, port, &report))?;
    let link = link(pair, spec.shaped_mbit)?;
    let a = launcher(pair.map(|p| p.a.as_str()), &file, "a", stamps.as_deref())?;
    let b = launcher(pair.map(|p| p.b.as_str()), &file, "b", stamps.as_deref())?;
    let out_a = a.wait_with_output()?;
    let out_b = b.wait_with_output()?;
    if !out_a.status.success() || !out_b.status.success() {
        bail!(
            "case `{}` failed:\n{}\n{}",
            spec.name,
            String::from_utf8_lossy(&out_a.stderr),
            String::from_utf8_lossy(&out_b.stderr)
        );
    }
    if let Some(s) = &stamps {
        stages.extend(stages::breakdown(spec.name, s, &report)?);
    }
    scored(spec, spec.name, link, &report)
}

/// The case's row from a frame-check report (or zenoh-peer's, which has the same keys).
fn scored(spec: &Spec, name: &str, link: String, report: &Path) -> Result<Case> {
    let r: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(report).with_context(|| format!("no report from `{name}`"))?,
    )?;
    let get = |k: &str| r[k].as_f64().unwrap_or(0.0);
    let received = get("frames") as u64;
    let seconds = (get("last_arrival_ns") - get("first_arrival_ns")) / 1e9;
    let bytes = get("bytes");
    let fps = if seconds > 0.0 {
        (received.saturating_sub(1)) as f64 / seconds
    } else {
        0.0
    };
    let mb_per_s = if seconds > 0.0 {
        bytes * (received.saturating_sub(1)) as f64 / received.max(1) as f64 / seconds / 1e6
    } else {
        0.0
    };
    let (p50, p99) = (get("p50_us"), get("p99_us"));
    let met = match spec.target {
        ">= 29.5 fps" => Some(fps >= 29.5),
        _ => None,
    };
    Ok(Case {
        case: name.into(),
        link,
        codec: spec.codec.split(',').next().unwrap_or("raw").into(),
        size_bytes: (bytes / received.max(1) as f64) as u64,
        sent: spec.frames,
        received,
        lost: spec.frames.saturating_sub(received),
        fps,
        mb_per_s,
        p50_us: p50,
        p99_us: p99,
        max_us: get("max_us"),
        target: spec.target.into(),
        met,
        vs_zenoh: None,
    })
}

/// The bytes of one test-pattern frame on the wire: header, frame info, 848x480 RGB.
const FRAME_BYTES: usize = gazeflow_msg::HEADER_LEN + gazeflow_msg::FRAME_INFO_LEN + 848 * 480 * 3;

/// zenoh alone for raw case `spec`: `zenoh-peer pub` on machine `a`, `sub` on `b`, with the
/// sessions the bridges of `spec`'s graph would open.
fn zenoh_case(spec: &Spec, pair: Option<&netns::NetPair>, dir: &Path, port: u16) -> Result<Case> {
    let (report, link) = (dir.join("zenoh-report.json"), link(pair, None)?);
    let _ = std::fs::remove_file(&report);
    let addr = pair.map_or("127.0.0.1", |_| netns::ADDR_A);
    let file = dir.join("bench-zenoh.yaml");
    std::fs::write(&file, graph_text(spec, addr, port, &report))?;
    let loaded = gazeflow_graph::load(&file, &[], &[]);
    let graph = loaded
        .graph
        .context("the benchmark's graph does not load")?;
    let config = |m: &str| -> Result<std::path::PathBuf> {
        let path = dir.join(format!("zenoh-{m}.json"));
        let json = gazeflow_graph::zenoh_config::zenoh_config(&graph, m);
        std::fs::write(&path, json.to_string())?;
        Ok(path)
    };
    let (ca, cb) = (config("a")?, config("b")?);
    let bin = release_binary("zenoh-peer")?;
    let key = "gazeflow/bench_zenoh_raw/frame";
    let fps = if spec.name.contains("flood") {
        "0"
    } else {
        "30"
    };
    let (n, size) = (spec.frames.to_string(), FRAME_BYTES.to_string());
    let sub = in_ns(pair.map(|p| p.b.as_str()), &bin)
        .arg("sub")
        .arg(&cb)
        .args([key, n.as_str()])
        .arg(&report)
        .spawn()?;
    let publisher = in_ns(pair.map(|p| p.a.as_str()), &bin)
        .arg("pub")
        .arg(&ca)
        .args([key, size.as_str(), n.as_str(), fps])
        .spawn()?;
    let (out_p, out_s) = (publisher.wait_with_output()?, sub.wait_with_output()?);
    if !out_p.status.success() || !out_s.status.success() {
        bail!(
            "zenoh-peer failed:\n{}\n{}",
            String::from_utf8_lossy(&out_p.stderr),
            String::from_utf8_lossy(&out_s.stderr)
        );
    }
    let mut case = scored(spec, &format!("zenoh-raw: {}", spec.name), link, &report)?;
    case.codec = "zenoh put".into();
    case.target = String::new();
    Ok(case)
}

/// The release binary `name` the benchmark built.
fn release_binary(name: &str) -> Result<std::path::PathBuf> {
    let ws = gazeflow_graph::resolve::find_workspace(&std::env::current_dir()?)
        .context("run the benchmark from the gazeflow checkout")?;
    let bin = gazeflow_graph::resolve::target_dir(&ws, "release").join(name);
    anyhow::ensure!(
        bin.exists(),
        "no {} (the build did not make it)",
        bin.display()
    );
    Ok(bin)
}

/// `program` to run in namespace `ns` (here without one), output captured.
fn in_ns(ns: Option<&str>, program: &Path) -> Command {
    let mut cmd = match ns {
        Some(ns) => {
            let mut c = Command::new("ip");
            c.args(["netns", "exec", ns]).arg(program);
            c
        }
        None => Command::new(program),
    };
    cmd.stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    cmd
}

/// What `gazeflow bench remote` is told.
#[derive(Debug, Clone)]
pub struct RemoteBench {
    /// One JSON object per case.
    pub json: bool,
    /// Frames per case (the flood sends three times as many).
    pub frames: u64,
    /// JPEG quality.
    pub quality: u8,
    /// Rate of the shaped link, Mbit/s.
    pub mbit: u32,
    /// Only the cases whose name contains this (repeat one case without the rest).
    pub only: Option<String>,
    /// Times each case runs (each raw one right after its zenoh-alone row); with 2 or more the
    /// median ratio to zenoh is reported.
    pub repeat: usize,
}

/// Runs the cases and prints a table (or JSON lines).
pub fn main(opts: &RemoteBench) -> Result<i32> {
    let RemoteBench {
        json,
        frames,
        quality,
        mbit,
        ..
    } = *opts;
    let ws = gazeflow_graph::resolve::find_workspace(&std::env::current_dir()?)
        .context("run the benchmark from the gazeflow checkout (it builds the node binaries)")?;
    tracing::info!("[bench] building release node binaries");
    let status = gazeflow_launcher::build::cargo_command()
        .current_dir(&ws)
        .args(gazeflow_launcher::build::NODE_BUILD_ARGS)
        .args(gazeflow_launcher::build::feature_args())
        .args(["--release", "--quiet"])
        .status()?;
    if !status.success() {
        bail!("building the node binaries failed");
    }
    let pair = match netns::NetPair::create(9) {
        Ok(p) => Some(p),
        Err(why) => {
            tracing::info!(
                "[bench] no network namespaces ({why}): loopback only, shaped cases skipped"
            );
            None
        }
    };
    let dir = ws.join(".gazeflow").join("bench-remote");
    std::fs::create_dir_all(&dir)?;
    let mut cases = Vec::new();
    let mut breakdown = Vec::new();
    let mut summaries = Vec::new();
    let all = specs(frames, quality, mbit);
    for (i, spec) in all.iter().enumerate() {
        let wanted = opts.only.as_deref().is_none_or(|o| {
            // A whole name picks that case alone, else every name containing the text.
            spec.name == o || (!all.iter().any(|s| s.name == o) && spec.name.contains(o))
        });
        if !wanted || (spec.shaped_mbit.is_some() && pair.is_none()) {
            continue;
        }
        let port = 17447 + 2 * i as u16;
        let mut ratios = Vec::new();
        for _ in 0..opts.repeat.max(1) {
            let rows = measure(spec, pair.as_ref(), (&dir, port), &mut breakdown, json)?;
            ratios.extend(rows.last().and_then(|c| c.vs_zenoh));
            cases.extend(rows);
        }
        if let Some(summary) = summarise(spec, &ratios) {
            if json {
                println!("{}", serde_json::to_string(&summary)?);
            }
            summaries.push(summary);
        }
    }
    if !json {
        println!(
            "{:<48} {:<30} {:>9} {:>6} {:>6} {:>8} {:>9} {:>9} {:>9}  target",
            "case", "link", "bytes", "recv", "lost", "fps", "MB/s", "p50 ms", "p99 ms"
        );
        for c in &cases {
            let ratio = c.vs_zenoh.map_or(String::new(), |r| format!(": {r:.2}x"));
            let verdict = match c.met {
                Some(true) => format!("{}{ratio} (met)", c.target),
                Some(false) => format!("{}{ratio} (MISSED)", c.target),
                None => String::new(),
            };
            println!(
                "{:<48} {:<30} {:>9} {:>6} {:>6} {:>8.1} {:>9.1} {:>9.2} {:>9.2}  {verdict}",
                c.case,
                c.link,
                c.size_bytes,
                c.received,
                c.lost,
                c.fps,
                c.mb_per_s,
                c.p50_us / 1e3,
                c.p99_us / 1e3
            );
        }
        stages::print(&breakdown);
        for r in &summaries {
            println!(
                "\n{}: gazeflow / zenoh over {} pairs: median {:.2}x (min {:.2}, max {:.2}); target {}: {}",
                r.case, r.runs, r.vs_zenoh_median, r.vs_zenoh_min, r.vs_zenoh_max, r.target,
                if r.met { "met" } else { "MISSED" }
            );
        }
    }
    Ok(0)
}

/// One case after its zenoh-alone row (raw, unshaped): both rows, the gazeflow one with its
/// ratio to zenoh; its stage rows go to `breakdown`.
fn measure(
    spec: &Spec,
    pair: Option<&netns::NetPair>,
    (dir, port): (&Path, u16),
    breakdown: &mut Vec<stages::StageRow>,
    json: bool,
) -> Result<Vec<Case>> {
    let mut rows = Vec::new();
    if spec.codec == "raw" && spec.shaped_mbit.is_none() {
        tracing::info!("[bench] zenoh-raw: {}", spec.name);
        let z = zenoh_case(spec, pair, dir, port + 1)?;
        if json {
            println!("{}", serde_json::to_string(&z)?);
        }
        rows.push(z);
        std::thread::sleep(Duration::from_millis(500));
    }
    let (zenoh_p50, zenoh_mb) = rows
        .first()
        .map_or((None, None), |z| (Some(z.p50_us), Some(z.mb_per_s)));
    tracing::info!("[bench] {}", spec.name);
    let before = breakdown.len();
    let mut case = run_case(spec, pair, (dir, port), breakdown)?;
    match spec.target {
        "p50 <= 1.3x zenoh" => {
            case.vs_zenoh = zenoh_p50.map(|z| case.p50_us / z.max(1e-9));
            case.met = case.vs_zenoh.map(|r| r <= 1.3);
        }
        ">= 0.85x zenoh MB/s" => {
            case.vs_zenoh = zenoh_mb.map(|z| case.mb_per_s / z.max(1e-9));
            case.met = case.vs_zenoh.map(|r| r >= 0.85);
        }
        _ => {}
    }
    if json {
        println!("{}", serde_json::to_string(&case)?);
        for row in &breakdown[before..] {
            println!("{}", serde_json::to_string(row)?);
        }
    }
    rows.push(case);
    std::thread::sleep(Duration::from_millis(500));
    Ok(rows)
}

/// The ratios of repeated pairs (zenoh alone, then gazeflow, minutes apart on a machine whose
/// speed drifts): the median is the figure the target is read against.
#[derive(Debug, Serialize)]
struct Summary {
    case: String,
    runs: usize,
    vs_zenoh_median: f64,
    vs_zenoh_min: f64,
    vs_zenoh_max: f64,
    target: String,
    met: bool,
}

fn summarise(spec: &Spec, ratios: &[f64]) -> Option<Summary> {
    if ratios.len() < 2 {
        return None;
    }
    let mut sorted = ratios.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = gazeflow_stats::quantile_sorted(&sorted, 0.5);
    Some(Summary {
        case: format!("pairs: {}", spec.name),
        runs: sorted.len(),
        vs_zenoh_median: median,
        vs_zenoh_min: sorted[0],
        vs_zenoh_max: sorted[sorted.len() - 1],
        target: spec.target.into(),
        met: if spec.target.starts_with("p50") {
            median <= 1.3
        } else {
            median >= 0.85
        },
    })
}
