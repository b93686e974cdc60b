//! Per-port counters, shared between the event loop and the thread reporting to the launcher.

use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};

/// Counters of one output.
#[derive(Debug, Default)]
pub struct OutputCounters {
    pub(crate) sent: AtomicU64,
    pub(crate) bytes: AtomicU64,
}

/// Counters of one input.
#[derive(Debug, Default)]
pub struct InputCounters {
    pub(crate) received: AtomicU64,
    pub(crate) dropped: AtomicU64,
    pub(crate) malformed: AtomicU64,
    pub(crate) foreign: AtomicU64,
    /// Sequence + 1 of the newest message handed over (0 = none yet).
    pub(crate) next_sequence: AtomicU64,
}

/// A snapshot of an output's counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutputStats {
    /// Messages sent.
    pub sent: u64,
    /// Payload bytes sent (headers included).
    pub bytes: u64,
}

/// A snapshot of an input's counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputStats {
    /// Messages handed to the node.
    pub received: u64,
    /// Messages lost before they reached the node (sequence gaps).
    pub dropped: u64,
    /// Messages rejected as malformed (bad header, wrong type, short payload).
    pub malformed: u64,
    /// Messages rejected because another process than the input's source wrote them.
    #[serde(default)]
    pub foreign: u64,
    /// One past the sequence of the newest message handed over (0 = none yet); the launcher
    /// uses it to know when a finishing writer's last message was consumed.
    #[serde(default)]
    pub next_sequence: u64,
}

impl OutputCounters {
    /// Current values.
    pub fn snapshot(&self) -> OutputStats {
        OutputStats {
            sent: self.sent.load(Ordering::Relaxed),
            bytes: self.bytes.load(Ordering::Relaxed),
        }
    }
}

impl InputCounters {
    /// Current values.
    pub fn snapshot(&self) -> InputStats {
        InputStats {
            received: self.received.load(Ordering::Relaxed),
            dropped: self.dropped.load(Ordering::Relaxed),
            malformed: self.malformed.load(Ordering::Relaxed),
            foreign: self.foreign.load(Ordering::Relaxed),
            next_sequence: self.next_sequence.load(Ordering::Relaxed),
        }
    }
}

/// Adds `n` without ever wrapping: a counter fed by outside input stops at `u64::MAX`.
pub(crate) fn saturating_add(c: &AtomicU64, n: u64) {
    if n > 0 {
        let _ = c.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |v| {
            Some(v.saturating_add(n))
        });
    }
}

/// Adds one without wrapping; returns the new value.
pub(crate) fn saturating_inc(c: &AtomicU64) -> u64 {
    saturating_add(c, 1);
    c.load(Ordering::Relaxed)
}
