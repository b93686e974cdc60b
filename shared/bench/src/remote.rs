//! `gazeflow bench remote`: a graph split across two machines, played by two network
//! namespaces joined by a veth pair (root only; on loopback otherwise). Each case runs two
//! launchers (`--machine a`, `--machine b`) of release binaries; frame-check on `b` reports
//! one-way latency (source send to sink arrival; both namespaces share one clock) and
//! throughput; a token bucket on the veth stands for the car's Wi-Fi.

use crate::netns;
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
            target: "p50 <= 2 ms",
        },
        Spec {
            name: "raw 1.2 MB frames, flood",
            source: pattern(0.0, frames * 3),
            frames: frames * 3,
            codec: "raw".into(),
            reliability: "reliable",
            check_content: false,
            shaped_mbit: None,
            target: ">= 1000 MB/s",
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
        "name: bench_remote\nmachines:\n  a: {{listen: tcp/{addr}:{port}}}\n  b: {{connect: tcp/{addr}:{port}}}\nnodes:\n  - id: cam\n    {}\n  - id: check\n    path: frame-check\n    machine: b\n    inputs:\n      frame: {{source: cam/frame, codec: {}, reliability: {}, queue_size: 4}}\n    params: {{check_content: {}, report: \"{}\"}}\n",
        spec.source,
        spec.codec,
        spec.reliability,
        spec.check_content,
        report.display()
    )
}

fn launcher(ns: Option<&str>, file: &Path, machine: &str) -> Result<std::process::Child> {
    let exe = std::env::current_exe()?;
    let mut cmd = match ns {
        Some(ns) => {
            let mut c = Command::new("ip");
            c.args(["netns", "exec", ns]).arg(&exe);
            c
        }
        None => Command::new(&exe),
    };
    cmd.arg("run")
        .arg(file)
        .args([
            "--machine",
            machine,
            "--release",
            "--no-build",
            "-q",
            "--remote-wait",
            "20",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    Ok(cmd.spawn()?)
}

fn run_case(spec: &Spec, pair: Option<&netns::NetPair>, dir: &Path, port: u16) -> Result<Case> {
    let report = dir.join("report.json");
    let _ = std::fs::remove_file(&report);
    let addr = if pair.is_some() {
        netns::ADDR_A
    } else {
        "127.0.0.1"
    };
    let file = dir.join("bench-remote.yaml");
    std::fs::write(&file, graph_text(spec, addr, port, &report))?;
    let link = match (pair, spec.shaped_mbit) {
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
    };
    let a = launcher(pair.map(|p| p.a.as_str()), &file, "a")?;
    let b = launcher(pair.map(|p| p.b.as_str()), &file, "b")?;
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
    let r: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&report)
            .with_context(|| format!("no report from `{}`", spec.name))?,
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
        "p50 <= 2 ms" => Some(p50 <= 2000.0),
        ">= 1000 MB/s" => Some(mb_per_s >= 1000.0),
        ">= 29.5 fps" => Some(fps >= 29.5),
        _ => None,
    };
    Ok(Case {
        case: spec.name.into(),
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
    })
}

/// Runs the cases and prints a table (or JSON lines).
pub fn main(json: bool, frames: u64, quality: u8, mbit: u32) -> Result<i32> {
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
    for (i, spec) in specs(frames, quality, mbit).iter().enumerate() {
        if spec.shaped_mbit.is_some() && pair.is_none() {
            continue;
        }
        tracing::info!("[bench] {}", spec.name);
        let case = run_case(spec, pair.as_ref(), &dir, 17447 + i as u16)?;
        if json {
            println!("{}", serde_json::to_string(&case)?);
        }
        cases.push(case);
        std::thread::sleep(Duration::from_millis(500));
    }
    if !json {
        println!(
            "{:<38} {:<30} {:>9} {:>6} {:>6} {:>8} {:>9} {:>9} {:>9}  target",
            "case", "link", "bytes", "recv", "lost", "fps", "MB/s", "p50 ms", "p99 ms"
        );
        for c in &cases {
            let verdict = match c.met {
                Some(true) => format!("{} (met)", c.target),
                Some(false) => format!("{} (MISSED)", c.target),
                None => String::new(),
            };
            println!(
                "{:<38} {:<30} {:>9} {:>6} {:>6} {:>8.1} {:>9.1} {:>9.2} {:>9.2}  {verdict}",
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
    }
    Ok(0)
}
