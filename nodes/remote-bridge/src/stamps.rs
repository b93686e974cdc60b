//! Where a message's time goes inside the bridges, for `gazeflow bench remote`'s breakdown.
//! With `GAZEFLOW_BRIDGE_STAMPS=DIR` in the environment, each bridge notes the clock at every
//! stage a message passes and writes `DIR/<machine>.stamps.json` when it ends: rows of
//! `[publish_ns, stage, ns]`, keyed by the writer's send time (unique per message and kept
//! across the link, since the bridges forward the writer's own header). Both sides of the
//! benchmark share one clock, so the stages of both machines line up. Off (the default), a
//! stage costs one load of an unset `OnceLock`.

use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

/// The stages a message passes through the two bridges, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Stage {
    /// The sending bridge took it from shared memory.
    Taken = 1,
    /// It was packed into its wire buffer (the copy, or the codec).
    Packed = 2,
    /// The sender thread began zenoh's `put`.
    PutStart = 3,
    /// zenoh's `put` returned.
    PutEnd = 4,
    /// zenoh's callback handed it to the receiving bridge.
    Arrived = 5,
    /// The receiving bridge's main thread took it from its queue.
    Unqueued = 6,
    /// It was unpacked into a loan, about to be published here.
    Unpacked = 7,
}

struct Log {
    dir: PathBuf,
    rows: Mutex<Vec<[u64; 3]>>,
}

static LOG: OnceLock<Option<Log>> = OnceLock::new();

fn log() -> Option<&'static Log> {
    LOG.get_or_init(|| {
        let dir = std::env::var_os("GAZEFLOW_BRIDGE_STAMPS")?;
        Some(Log {
            dir: PathBuf::from(dir),
            rows: Mutex::new(Vec::with_capacity(1 << 16)),
        })
    })
    .as_ref()
}

/// Notes that the message sent at `publish_ns` reached `stage` now.
pub fn mark(publish_ns: u64, stage: Stage) {
    mark_at(publish_ns, stage, gazeflow_msg::time::now_ns());
}

/// Notes that the message sent at `publish_ns` reached `stage` at `ns`.
pub fn mark_at(publish_ns: u64, stage: Stage, ns: u64) {
    if let Some(log) = log() {
        if let Ok(mut rows) = log.rows.lock() {
            rows.push([publish_ns, stage as u64, ns]);
        }
    }
}

/// Writes the stamps of this machine's bridge (nothing when they are off).
pub fn write(machine: &str) {
    let Some(log) = log() else { return };
    let rows = log.rows.lock().map(|r| r.clone()).unwrap_or_default();
    let path = log.dir.join(format!("{machine}.stamps.json"));
    let written = serde_json::to_string(&rows)
        .map_err(std::io::Error::other)
        .and_then(|text| std::fs::write(&path, text));
    if let Err(e) = written {
        tracing::warn!("cannot write {}: {e}", path.display());
    }
}
