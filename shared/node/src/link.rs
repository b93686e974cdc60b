//! Handles a bridge's other threads and network streams get from their node: a [`Waker`] for
//! the event loop, and a [`LinkCounter`] per incoming stream.

use crate::signals;
use crate::stats::{saturating_add, saturating_inc, InputCounters};
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// Wakes a node's event loop from another thread (see [`crate::Node::waker`]).
#[derive(Debug, Clone, Default)]
pub struct Waker(pub(crate) ());

impl Waker {
    /// Makes the node's current or next `recv_timeout` return early.
    pub fn wake(&self) {
        signals::wake_external();
    }
}

/// Counts the messages of one network stream by the sender's own counter: a jump is a loss on
/// the link, a step back a restarted sender. Counts saturate instead of wrapping.
#[derive(Debug)]
pub struct LinkCounter {
    counters: Arc<InputCounters>,
    last: Option<u64>,
}

impl LinkCounter {
    pub(crate) fn new(counters: Arc<InputCounters>) -> Self {
        Self {
            counters,
            last: None,
        }
    }

    /// Message number `seq` arrived; returns how many were lost before it.
    pub fn received(&mut self, seq: u64) -> u64 {
        let lost = match self.last {
            Some(last) => seq.saturating_sub(last.saturating_add(1)),
            None => 0,
        };
        self.last = Some(seq);
        saturating_inc(&self.counters.received);
        saturating_add(&self.counters.dropped, lost);
        self.counters
            .next_sequence
            .store(seq.saturating_add(1), Ordering::Relaxed);
        lost
    }

    /// A message was rejected (bad attachment, header or payload).
    pub fn malformed(&self) {
        saturating_inc(&self.counters.malformed);
    }

    /// Counts so far.
    pub fn stats(&self) -> crate::InputStats {
        self.counters.snapshot()
    }
}
