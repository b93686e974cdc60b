//! One-way node-to-node latency over the SDK between two processes, per payload size.
//!
//! The writer loans a sample, stamps the header and sends (payload untouched: the point is that
//! latency does not grow with size); the reader wakes on the event, reads the header and
//! records `now - publish_ns`. Warm-up messages (first segment mappings) are not counted. The
//! edge uses back-pressure (`block`, queue 16), so `lost` must be 0: see BENCHMARKS.md for what
//! `drop_oldest` does at this rate.

use super::percentile;
use anyhow::{bail, Context, Result};
use gazeflow_graph::runtime::{InputConfig, NodeConfig, OutputConfig, ServiceSettings};
use gazeflow_graph::{QueuePolicy, Source};
use gazeflow_node::{Event, Lineage, Node};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const WARMUP: u64 = 100;
const DEFAULT_SIZES: [usize; 4] = [1024, 848 * 480 * 3, 8_000_000, 3840 * 2160 * 3];

#[derive(Serialize, Deserialize)]
struct ReaderJob {
    namespace: String,
    service: String,
    count: u64,
}

/// Result of one size.
#[derive(Serialize, Deserialize, Debug)]
struct Case {
    #[serde(default)]
    placement: String,
    size_bytes: usize,
    count: u64,
    p50_us: f64,
    p99_us: f64,
    p999_us: f64,
    max_us: f64,
    lost: u64,
    /// Lost while the first segments were mapped (not part of the measurement).
    warmup_lost: u64,
}

fn settings() -> ServiceSettings {
    ServiceSettings {
        max_queue: 16,
        max_readers: 2,
        block: true,
    }
}

fn reader_config(job: &ReaderJob) -> NodeConfig {
    let mut inputs = BTreeMap::new();
    inputs.insert(
        "data".to_string(),
        InputConfig {
            source: Source::Node {
                node: "writer".into(),
                output: "data".into(),
            },
            service: Some(job.service.clone()),
            kind: "bytes".into(),
            queue_size: 16,
            policy: QueuePolicy::Block,
            service_settings: settings(),
        },
    );
    NodeConfig {
        graph: job.namespace.clone(),
        node_id: "reader".into(),
        params: Default::default(),
        inputs,
        outputs: BTreeMap::new(),
        control: None,
    }
}

fn writer_config(job: &ReaderJob) -> NodeConfig {
    let mut outputs = BTreeMap::new();
    outputs.insert(
        "data".to_string(),
        OutputConfig {
            service: job.service.clone(),
            kind: "bytes".into(),
            service_settings: settings(),
        },
    );
    NodeConfig {
        graph: job.namespace.clone(),
        node_id: "writer".into(),
        params: Default::default(),
        inputs: BTreeMap::new(),
        outputs,
        control: None,
    }
}

fn run_reader(job_json: &str) -> Result<i32> {
    let job: ReaderJob = serde_json::from_str(job_json).context("bad reader job")?;
    let mut node = Node::with_config(reader_config(&job), None)?;
    println!("ready");
    let total = WARMUP + job.count;
    let mut lat_us = Vec::with_capacity(job.count as usize);
    let mut received = 0u64;
    let mut last_arrival = Instant::now();
    let stop_after = Duration::from_secs(3);
    while received < total && last_arrival.elapsed() < stop_after {
        let Some(Event::Input(msg)) = node.recv_timeout(Duration::from_millis(200))? else {
            if node.is_finished() {
                break;
            }
            continue;
        };
        let now = gazeflow_msg::time::now_ns();
        last_arrival = Instant::now();
        received += 1;
        if msg.header.sequence >= WARMUP {
            lat_us.push(now.saturating_sub(msg.header.publish_ns) as f64 / 1e3);
        }
    }
    lat_us.sort_by(f64::total_cmp);
    let case = Case {
        placement: String::new(),
        size_bytes: 0,
        count: lat_us.len() as u64,
        p50_us: percentile(&lat_us, 0.5),
        p99_us: percentile(&lat_us, 0.99),
        p999_us: percentile(&lat_us, 0.999),
        max_us: lat_us.last().copied().unwrap_or(0.0),
        lost: job.count.saturating_sub(lat_us.len() as u64),
        warmup_lost: (total.saturating_sub(received))
            .saturating_sub(job.count.saturating_sub(lat_us.len() as u64)),
    };
    println!("{}", serde_json::to_string(&case)?);
    Ok(0)
}

/// Pins this process (and the reader it spawns next) to CPU 0, or lets both float on all CPUs.
fn set_placement(same_core: bool) -> Result<()> {
    // SAFETY: cpu_set_t is plain data; CPU_* only write inside it; sched_setaffinity reads it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        let cpus = if same_core {
            1
        } else {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        };
        for cpu in 0..cpus {
            libc::CPU_SET(cpu, &mut set);
        }
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            bail!(
                "sched_setaffinity failed: {}",
                std::io::Error::last_os_error()
            );
        }
    }
    Ok(())
}

fn run_case(size: usize, count: u64, rate: f64) -> Result<Case> {
    let job = ReaderJob {
        namespace: format!("bench_{}", std::process::id()),
        service: format!("gazeflow/bench/s{size}"),
        count,
    };
    let mut child = Command::new(std::env::current_exe()?)
        .args([
            "bench",
            "transport",
            "--reader",
            &serde_json::to_string(&job)?,
        ])
        .stdout(Stdio::piped())
        .spawn()
        .context("cannot start the reader process")?;
    let mut lines = BufReader::new(child.stdout.take().context("reader stdout")?).lines();
    let mut writer = Node::with_config(writer_config(&job), None)?;
    let mut out = writer.take_output("data")?;
    match lines.next() {
        Some(Ok(l)) if l == "ready" => {}
        other => bail!("reader did not start: {other:?}"),
    }
    std::thread::sleep(Duration::from_millis(100));
    let period = (rate > 0.0).then(|| Duration::from_secs_f64(1.0 / rate));
    let start = Instant::now();
    for i in 0..WARMUP + count {
        if writer.should_stop() {
            let _ = child.kill();
            bail!("interrupted");
        }
        if let Some(p) = period {
            let due = start + p * i as u32;
            while Instant::now() < due {
                std::thread::sleep(
                    due.saturating_duration_since(Instant::now())
                        .min(Duration::from_micros(500)),
                );
            }
        }
        out.send_with(size, Lineage::default(), |_| {})?;
    }
    let line = lines.next().context("reader ended without a result")??;
    let _ = child.wait();
    // Both processes are gone once the ports are: remove what iceoryx2 keeps per prefix.
    drop(out);
    drop(writer);
    let _ = gazeflow_transport::remove_idle_namespace(&job.namespace);
    let mut case: Case = serde_json::from_str(&line)?;
    case.size_bytes = size;
    Ok(case)
}

/// Entry point of `gazeflow bench transport`.
pub fn main(
    json: bool,
    count: usize,
    rate: f64,
    sizes: &[usize],
    placements: &[String],
    reader: Option<&str>,
) -> Result<i32> {
    if let Some(job) = reader {
        return run_reader(job);
    }
    let sizes = if sizes.is_empty() {
        DEFAULT_SIZES.to_vec()
    } else {
        sizes.to_vec()
    };
    let placements: Vec<String> = if placements.is_empty() {
        vec!["same-core".into(), "any-core".into()]
    } else {
        placements.to_vec()
    };
    if !json {
        println!("one-way latency, writer -> reader process, {count} messages per size at {rate} msg/s (event wake-up)");
        println!(
            "{:<10} {:>12} {:>7} {:>9} {:>9} {:>9} {:>9} {:>6} {:>11}",
            "placement",
            "size_bytes",
            "count",
            "p50_us",
            "p99_us",
            "p99.9_us",
            "max_us",
            "lost",
            "warmup_lost"
        );
    }
    for placement in &placements {
        let same_core = match placement.as_str() {
            "same-core" => true,
            "any-core" => false,
            other => bail!("unknown placement `{other}` (same-core, any-core)"),
        };
        set_placement(same_core)?;
        for &size in &sizes {
            let mut c = run_case(size, count as u64, rate)?;
            c.placement = placement.clone();
            if json {
                println!("{}", serde_json::to_string(&c)?);
            } else {
                println!(
                    "{:<10} {:>12} {:>7} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>6} {:>11}",
                    c.placement,
                    c.size_bytes,
                    c.count,
                    c.p50_us,
                    c.p99_us,
                    c.p999_us,
                    c.max_us,
                    c.lost,
                    c.warmup_lost
                );
            }
        }
    }
    set_placement(false)?;
    Ok(0)
}
