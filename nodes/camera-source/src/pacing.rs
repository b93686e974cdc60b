//! Real-time pacing: publish each item when its timestamp comes due, or as fast as possible.

use std::time::{Duration, Instant};

/// Sleeps until an offset from the start has passed, when pacing in real time.
pub struct Pacer {
    realtime: bool,
    start: Instant,
}

impl Pacer {
    /// Starts the clock now.
    pub fn new(realtime: bool) -> Self {
        Self {
            realtime,
            start: Instant::now(),
        }
    }

    /// Waits until `offset_ns` after the start (returns at once when not real time).
    pub fn wait_until(&self, offset_ns: u64) {
        if !self.realtime {
            return;
        }
        let due = self.start + Duration::from_nanos(offset_ns);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
}
