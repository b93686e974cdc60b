//! One clock for every timestamp on the wire, so latency can be computed across processes.

use std::time::{SystemTime, UNIX_EPOCH};

/// Nanoseconds since the Unix epoch (CLOCK_REALTIME), the time base of every header field.
///
/// Real time rather than monotonic so that stamps from two machines can be compared once their
/// clocks are synchronised (chrony/PTP), as car and workstation must be for split graphs.
pub fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}
