//! foxglove-bridge: the running graph, live in Foxglove.
//!
//! Three threads: the node's own receives every input and copies a message only while a client
//! subscribes to its channel (into a one-message slot, newest wins); the sender encodes what the
//! slots hold with the logger's codec and hands it to the foxglove SDK's WebSocket server, which
//! queues at most `backlog` messages per client and drops a slow client's oldest; the health
//! thread publishes `/gazeflow/health` from the launcher's state. Clients never reach the graph.

mod look;
mod serve;
mod streams;

use anyhow::{bail, Result};
use gazeflow_msg::MessageKind;
use gazeflow_node::{Event, Node};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use streams::{Input, Streams};

#[derive(Debug, Deserialize)]
struct Params {
    address: String,
    image_codec: String,
    jpeg_quality: u8,
    downscale: u32,
    health_hz: f64,
    backlog: usize,
}

/// The node's inputs, sorted by topic.
fn inputs_of(node: &Node) -> Result<Vec<Input>> {
    let mut inputs: Vec<Input> = node
        .config()
        .inputs
        .iter()
        .map(|(name, cfg)| Input {
            name: name.clone(),
            topic: cfg.source.to_string(),
            kind: cfg.kind.parse().unwrap_or(MessageKind::Bytes),
        })
        .collect();
    if inputs.is_empty() {
        bail!("foxglove-bridge has no inputs: the graph has no other node with outputs");
    }
    inputs.sort_by(|a, b| a.topic.cmp(&b.topic));
    Ok(inputs)
}

/// Publishes the health channel every `period` until `done`.
fn health_loop(
    streams: &Streams,
    clients: &AtomicUsize,
    control: Option<PathBuf>,
    period: Duration,
    done: &AtomicBool,
) {
    let channel = match serve::health_channel() {
        Ok(c) => c,
        Err(e) => {
            tracing::warn!("no health channel: {e:#}");
            return;
        }
    };
    let mut next = Instant::now();
    while !done.load(Ordering::Relaxed) {
        if Instant::now() >= next {
            next += period;
            if channel.has_sinks() {
                let bridge = serde_json::json!({
                    "clients": clients.load(Ordering::Relaxed),
                    "rss_kb": serve::rss_kb(),
                    "channels": streams.counts_json(),
                });
                let v = serve::health(control.as_deref(), bridge);
                if let Ok(bytes) = serde_json::to_vec(&v) {
                    channel.log(&bytes);
                }
            }
        }
        std::thread::sleep(Duration::from_millis(50).min(period));
    }
}

/// Hands every arriving message to its channel until the inputs end or a stop is asked.
fn receive(node: &mut Node, streams: &Streams) -> Result<()> {
    let index: HashMap<String, usize> = streams
        .list()
        .iter()
        .enumerate()
        .map(|(i, s)| (s.input.name.clone(), i))
        .collect();
    while let Some(event) = node.recv()? {
        let Event::Input(msg) = event else { continue };
        if let Some(&i) = index.get(&*msg.input) {
            streams.offer(i, &msg.header, msg.payload());
        }
    }
    Ok(())
}

fn main() -> Result<()> {
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    let mut look = look::Look::new(&p.image_codec, p.jpeg_quality, p.downscale)?;
    let codec = p.image_codec.parse().map_err(anyhow::Error::msg)?;
    let streams = Arc::new(Streams::advertise(inputs_of(&node)?, codec)?);
    let server = serve::start(&p.address, p.backlog, &node.config().graph)?;
    let port = server.handle.port();
    let host = p.address.rsplit_once(':').map_or("127.0.0.1", |(h, _)| h);
    tracing::info!(
        "live view of {} streams on ws://{host}:{port} (Foxglove: Open connection, Foxglove WebSocket)",
        streams.list().len()
    );
    let done = Arc::new(AtomicBool::new(false));
    let sender = {
        let (streams, done) = (streams.clone(), done.clone());
        std::thread::Builder::new()
            .name("foxglove-send".into())
            .spawn(move || streams.send_loop(&mut look, &done))?
    };
    let health = (p.health_hz > 0.0).then(|| {
        let (streams, done) = (streams.clone(), done.clone());
        let clients = server.clients.clone();
        let control = node.config().control.clone();
        let period = Duration::from_secs_f64(1.0 / p.health_hz.min(100.0));
        std::thread::Builder::new()
            .name("foxglove-health".into())
            .spawn(move || health_loop(&streams, &clients, control, period, &done))
    });
    let result = receive(&mut node, &streams);
    done.store(true, Ordering::Relaxed);
    let _ = sender.join();
    if let Some(Ok(h)) = health {
        let _ = h.join();
    }
    let clients = server.handle.client_count();
    server.handle.stop().detach_all();
    let sent: u64 = streams
        .list()
        .iter()
        .map(|s| s.counts.sent.load(Ordering::Relaxed))
        .sum();
    tracing::info!("sent {sent} messages to Foxglove; {clients} clients connected at the end");
    result
}
