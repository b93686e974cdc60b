//! Per-message compute times of a node (inference, projection), for the rate and latency lines
//! nodes print: the newest [`Latencies::WINDOW`] samples, so a node running for days reports
//! how it runs now in bounded memory.

use std::collections::VecDeque;
use std::time::Instant;

/// Recent durations in milliseconds.
#[derive(Debug, Default, Clone)]
pub struct Latencies {
    recent: VecDeque<f64>,
}

impl Latencies {
    /// Samples kept.
    pub const WINDOW: usize = 10_000;

    /// Records the time since `started`.
    pub fn since(&mut self, started: Instant) {
        self.push_ms(started.elapsed().as_secs_f64() * 1e3);
    }

    /// Records one duration.
    pub fn push_ms(&mut self, ms: f64) {
        if self.recent.len() == Self::WINDOW {
            self.recent.pop_front();
        }
        self.recent.push_back(ms);
    }

    /// The `q` quantile (0..1, nearest rank) of the recent samples; 0 when there are none.
    pub fn quantile(&self, q: f64) -> f64 {
        let v: Vec<f64> = self.recent.iter().copied().collect();
        gazeflow_stats::quantile(&v, q)
    }

    /// "p50 X ms, p99 Y ms".
    pub fn summary(&self) -> String {
        format!(
            "p50 {:.1} ms, p99 {:.1} ms",
            self.quantile(0.5),
            self.quantile(0.99)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_of_the_recent_window() {
        let mut l = Latencies::default();
        assert_eq!(l.quantile(0.5), 0.0);
        for ms in 1..=100 {
            l.push_ms(ms as f64);
        }
        assert_eq!(l.quantile(0.5), 51.0);
        assert_eq!(l.quantile(0.99), 99.0);
        assert_eq!(l.summary(), "p50 51.0 ms, p99 99.0 ms");
        for _ in 0..Latencies::WINDOW {
            l.push_ms(7.0);
        }
        assert_eq!(l.quantile(0.99), 7.0, "old samples left the window");
    }
}
