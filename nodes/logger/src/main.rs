//! Logger: records its inputs (by default every output of the graph) to MCAP.
//!
//! The receiving thread copies each message out of shared memory at once (so producers get
//! their buffers back) into a byte-bounded queue; one writer thread encodes, compresses and
//! writes. When the disk falls behind, new messages are dropped and counted per topic rather
//! than slowing the car; the counts are written into the file.

mod files;

use anyhow::{bail, Context, Result};
use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};
use files::{Counts, Files, Split, Topic};
use gazeflow_msg::{time::now_ns, Header, MessageKind, HEADER_LEN};
use gazeflow_node::{Event, Node};
use gazeflow_record::{ImageCodec, RecordOptions};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, SystemTime};

#[derive(Debug, Deserialize)]
struct Params {
    path: String,
    compression: String,
    level: u32,
    chunk_mb: f64,
    flush_secs: f64,
    queue_mb: f64,
    split_mb: f64,
    split_secs: f64,
    image_codec: String,
    jpeg_quality: u8,
    threads: u32,
}

/// Per-topic counters shared by the two threads.
#[derive(Default)]
struct TopicCounters {
    received: AtomicU64,
    queue_dropped: AtomicU64,
    transport_lost: AtomicU64,
    written: AtomicU64,
}

fn snapshot(counters: &[TopicCounters]) -> Vec<Counts> {
    counters
        .iter()
        .map(|c| Counts {
            received: c.received.load(Ordering::Relaxed),
            queue_dropped: c.queue_dropped.load(Ordering::Relaxed),
            transport_lost: c.transport_lost.load(Ordering::Relaxed),
            written: c.written.load(Ordering::Relaxed),
        })
        .collect()
}

struct Job {
    topic: usize,
    log_time_ns: u64,
    header: Header,
    payload: Vec<u8>,
}

/// Shared between the threads: counters, bytes in flight, whether the writer stopped.
struct Shared {
    counters: Vec<TopicCounters>,
    in_flight: AtomicU64,
    failed: AtomicBool,
}

fn expand_path(template: &str) -> PathBuf {
    let time = humantime::format_rfc3339_seconds(SystemTime::now())
        .to_string()
        .replace(':', "-");
    PathBuf::from(template.replace("{time}", &time))
}

fn writer_loop(
    mut files: Files,
    jobs: Receiver<Job>,
    spare: Sender<Vec<u8>>,
    shared: Arc<Shared>,
    idle: Duration,
) -> Result<Vec<PathBuf>> {
    loop {
        match jobs.recv_timeout(idle) {
            Ok(job) => {
                let counts = snapshot(&shared.counters);
                let r = files.write(
                    job.topic,
                    job.log_time_ns,
                    &job.header,
                    &job.payload,
                    &counts,
                );
                shared
                    .in_flight
                    .fetch_sub((HEADER_LEN + job.payload.len()) as u64, Ordering::Relaxed);
                r?;
                shared.counters[job.topic]
                    .written
                    .fetch_add(1, Ordering::Relaxed);
                let _ = spare.try_send(job.payload);
            }
            Err(RecvTimeoutError::Timeout) => files.tick()?,
            Err(RecvTimeoutError::Disconnected) => break,
        }
    }
    files.finish(&snapshot(&shared.counters))
}

/// The inputs as topics, sorted by topic name, with the input names in the same order.
fn topics_of(node: &Node) -> Result<(Vec<String>, Vec<Topic>)> {
    let mut inputs: Vec<(String, Topic)> = node
        .config()
        .inputs
        .iter()
        .map(|(name, cfg)| {
            let kind: MessageKind = cfg.kind.parse().unwrap_or(MessageKind::Bytes);
            (
                name.clone(),
                Topic {
                    name: cfg.source.to_string(),
                    kind,
                },
            )
        })
        .collect();
    inputs.sort_by(|a, b| a.1.name.cmp(&b.1.name));
    if inputs.is_empty() {
        bail!("the logger has no inputs: the graph has no other node with outputs");
    }
    Ok(inputs.into_iter().unzip())
}

/// The recording's files from the params: path, compression, image codec, chunks, splits.
fn open_files(p: &Params, topics: Vec<Topic>) -> Result<(Files, PathBuf, Option<Duration>)> {
    let compression = p.compression.parse().map_err(anyhow::Error::msg)?;
    let codec = match p.image_codec.parse().map_err(anyhow::Error::msg)? {
        ImageCodec::Jpeg(_) => ImageCodec::Jpeg(p.jpeg_quality.clamp(1, 100)),
        other => other,
    };
    if !(p.chunk_mb > 0.0 && p.queue_mb > 0.0) {
        bail!("chunk_mb and queue_mb must be positive");
    }
    let options = RecordOptions {
        compression,
        chunk_bytes: (p.chunk_mb * 1e6) as u64,
        level: p.level,
        threads: p.threads,
    };
    let split = Split {
        bytes: (p.split_mb * 1e6) as u64,
        every: (p.split_secs > 0.0).then(|| Duration::from_secs_f64(p.split_secs)),
    };
    let flush = (p.flush_secs > 0.0).then(|| Duration::from_secs_f64(p.flush_secs));
    let path = expand_path(&p.path);
    let files = Files::create(path.clone(), options, codec, split, flush, topics)
        .with_context(|| format!("cannot start recording {}", path.display()))?;
    Ok((files, path, flush))
}

/// Copies each received message into the writer's queue, or drops and counts it when the
/// queue holds `limit` bytes; until the inputs end or the writer fails.
fn receive(
    node: &mut Node,
    names: &[String],
    shared: &Shared,
    jobs: Sender<Job>,
    spare: &Receiver<Vec<u8>>,
    limit: u64,
) -> Result<()> {
    let index: HashMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, name)| (name.as_str(), i))
        .collect();
    while let Some(event) = node.recv()? {
        if shared.failed.load(Ordering::Relaxed) {
            break;
        }
        let Event::Input(msg) = event else { continue };
        let Some(&topic) = index.get(&*msg.input) else {
            continue;
        };
        let c = &shared.counters[topic];
        c.received.fetch_add(1, Ordering::Relaxed);
        if let Some(s) = node.input_stats(&names[topic]) {
            c.transport_lost.store(s.dropped, Ordering::Relaxed);
        }
        let payload = msg.payload();
        let size = (HEADER_LEN + payload.len()) as u64;
        if shared.in_flight.load(Ordering::Relaxed) + size > limit {
            c.queue_dropped.fetch_add(1, Ordering::Relaxed);
            continue;
        }
        let mut buf = spare.try_recv().unwrap_or_default();
        buf.clear();
        buf.extend_from_slice(payload);
        shared.in_flight.fetch_add(size, Ordering::Relaxed);
        let job = Job {
            topic,
            log_time_ns: now_ns(),
            header: msg.header,
            payload: buf,
        };
        if jobs.send(job).is_err() {
            break;
        }
    }
    for (i, name) in names.iter().enumerate() {
        if let Some(s) = node.input_stats(name) {
            shared.counters[i]
                .transport_lost
                .store(s.dropped, Ordering::Relaxed);
        }
    }
    Ok(())
}

fn main() -> Result<()> {
    // A file-size limit (ulimit -f, quotas) must give a write error we can report, not kill the
    // process mid-chunk.
    // SAFETY: setting a signal's disposition to "ignore" has no preconditions.
    unsafe { libc::signal(libc::SIGXFSZ, libc::SIG_IGN) };
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    let (names, topics) = topics_of(&node)?;
    let n_topics = topics.len();
    let (files, path, flush) = open_files(&p, topics)?;
    tracing::info!("recording {n_topics} topics to {}", path.display());

    let shared = Arc::new(Shared {
        counters: (0..names.len()).map(|_| TopicCounters::default()).collect(),
        in_flight: AtomicU64::new(0),
        failed: AtomicBool::new(false),
    });
    let (job_tx, job_rx) = crossbeam_channel::unbounded::<Job>();
    let (spare_tx, spare_rx) = crossbeam_channel::bounded::<Vec<u8>>(64);
    let writer = {
        let shared = shared.clone();
        let idle = flush.unwrap_or(Duration::from_millis(500));
        std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || {
                let r = writer_loop(files, job_rx, spare_tx, shared.clone(), idle);
                if r.is_err() {
                    shared.failed.store(true, Ordering::Relaxed);
                }
                r
            })?
    };
    let limit = (p.queue_mb * 1e6) as u64;
    receive(&mut node, &names, &shared, job_tx, &spare_rx, limit)?;
    let result = writer
        .join()
        .map_err(|_| anyhow::anyhow!("the MCAP writer thread panicked"))?;
    let counts = snapshot(&shared.counters);
    let received: u64 = counts.iter().map(|c| c.received).sum();
    let written: u64 = counts.iter().map(|c| c.written).sum();
    let dropped: u64 = counts.iter().map(|c| c.queue_dropped).sum();
    let lost: u64 = counts.iter().map(|c| c.transport_lost).sum();
    match result {
        Ok(paths) => {
            let list: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
            tracing::info!(
                "wrote {written} of {received} messages on {n_topics} topics ({dropped} dropped at the disk queue, {lost} lost before the logger) to {}",
                list.join(", ")
            );
            Ok(())
        }
        Err(e) => bail!(
            "{e:#}\nlogger: stopped after {written} messages; {} is readable up to its last complete chunk (`gazeflow mcap recover {} FIXED.mcap` rewrites it with a summary)",
            path.display(),
            path.display()
        ),
    }
}
