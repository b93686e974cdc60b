//! When a command goes out: at most one per period (the newest wins), and one zero-speed stop
//! when the commands stop coming. Pure, so the timing rules are tested without ROS.

use anyhow::{bail, Result};
use std::time::{Duration, Instant};

/// One command as it will be published.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cmd {
    /// Radians, positive left.
    pub steering_rad: f32,
    /// Metres per second.
    pub speed_mps: f32,
    /// Header stamp, ns since the Unix epoch.
    pub stamp_ns: u64,
}

/// What to publish now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// A command from the input.
    Send(Cmd),
    /// The input went stale: speed zero, steering kept.
    Stop(Cmd),
}

/// The rate limit and staleness rules.
pub struct Pacer {
    period: Duration,
    stale_after: Duration,
    pending: Option<Cmd>,
    last_sent: Option<Instant>,
    last_input: Option<Instant>,
    last_steering: Option<f32>,
    stopped: bool,
}

impl Pacer {
    /// At most `max_rate_hz` commands a second; a stop after `stale_ms` without input.
    pub fn new(max_rate_hz: f64, stale_ms: f64) -> Result<Self> {
        if !(max_rate_hz.is_finite() && max_rate_hz > 0.0) {
            bail!("max_rate_hz must be positive (got {max_rate_hz})");
        }
        if !(stale_ms.is_finite() && stale_ms > 0.0) {
            bail!("stale_ms must be positive (got {stale_ms})");
        }
        Ok(Self {
            period: Duration::from_secs_f64(1.0 / max_rate_hz),
            stale_after: Duration::from_secs_f64(stale_ms / 1e3),
            pending: None,
            last_sent: None,
            last_input: None,
            last_steering: None,
            stopped: false,
        })
    }

    /// A command arrived; it replaces one still waiting for its slot.
    pub fn input(&mut self, cmd: Cmd, now: Instant) {
        self.pending = Some(cmd);
        self.last_input = Some(now);
        self.last_steering = Some(cmd.steering_rad);
        self.stopped = false;
    }

    /// What is due at `now` (`now_ns` stamps a stop), if anything.
    pub fn poll(&mut self, now: Instant, now_ns: u64) -> Option<Action> {
        if let Some(cmd) = self.pending {
            if self.last_sent.is_none_or(|t| now >= t + self.period) {
                self.pending = None;
                self.last_sent = Some(now);
                return Some(Action::Send(cmd));
            }
            return None;
        }
        let input = self.last_input?;
        if !self.stopped && now >= input + self.stale_after {
            self.stopped = true;
            self.last_sent = Some(now);
            return Some(Action::Stop(self.stop_cmd(now_ns)?));
        }
        None
    }

    /// When [`Pacer::poll`] next has something, if it waits for time.
    pub fn next_deadline(&self) -> Option<Instant> {
        if self.pending.is_some() {
            return Some(
                self.last_sent
                    .map_or_else(Instant::now, |t| t + self.period),
            );
        }
        match self.last_input {
            Some(t) if !self.stopped => Some(t + self.stale_after),
            _ => None,
        }
    }

    /// The stop to send as the input closes: `None` when nothing was ever sent.
    pub fn closing(&mut self, now_ns: u64) -> Option<Cmd> {
        self.pending = None;
        self.stopped = true;
        self.stop_cmd(now_ns)
    }

    fn stop_cmd(&self, now_ns: u64) -> Option<Cmd> {
        Some(Cmd {
            steering_rad: self.last_steering?,
            speed_mps: 0.0,
            stamp_ns: now_ns,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmd(speed: f32, stamp_ns: u64) -> Cmd {
        Cmd {
            steering_rad: 0.1,
            speed_mps: speed,
            stamp_ns,
        }
    }

    #[test]
    fn faster_input_is_thinned_to_the_newest_per_period() {
        let mut p = Pacer::new(10.0, 1000.0).expect("pacer");
        let t0 = Instant::now();
        p.input(cmd(1.0, 1), t0);
        assert_eq!(p.poll(t0, 0), Some(Action::Send(cmd(1.0, 1))));
        // Two more within the 100 ms period: nothing goes, then the newest.
        p.input(cmd(2.0, 2), t0 + Duration::from_millis(30));
        p.input(cmd(3.0, 3), t0 + Duration::from_millis(60));
        assert_eq!(p.poll(t0 + Duration::from_millis(60), 0), None);
        assert_eq!(p.next_deadline(), Some(t0 + Duration::from_millis(100)));
        assert_eq!(
            p.poll(t0 + Duration::from_millis(100), 0),
            Some(Action::Send(cmd(3.0, 3)))
        );
        assert_eq!(p.poll(t0 + Duration::from_millis(150), 0), None);
    }

    #[test]
    fn silence_brings_one_stop_with_the_steering_kept() {
        let mut p = Pacer::new(50.0, 250.0).expect("pacer");
        let t0 = Instant::now();
        assert_eq!(p.closing(5), None, "nothing sent, nothing to stop");
        p.input(cmd(2.0, 1), t0);
        assert!(matches!(p.poll(t0, 0), Some(Action::Send(_))));
        assert_eq!(p.poll(t0 + Duration::from_millis(200), 0), None);
        let stop = p.poll(t0 + Duration::from_millis(250), 77);
        assert_eq!(stop, Some(Action::Stop(cmd(0.0, 77))));
        assert_eq!(p.poll(t0 + Duration::from_millis(900), 0), None, "one stop");
        assert_eq!(p.next_deadline(), None);
        // Commands again: they go out, and a later silence stops again.
        p.input(cmd(1.5, 2), t0 + Duration::from_secs(1));
        assert!(matches!(
            p.poll(t0 + Duration::from_secs(1), 0),
            Some(Action::Send(_))
        ));
        assert_eq!(p.closing(9), Some(cmd(0.0, 9)));
    }

    #[test]
    fn bad_limits_are_named() {
        for (rate, stale) in [(0.0, 100.0), (f64::NAN, 100.0), (10.0, -1.0)] {
            assert!(Pacer::new(rate, stale).is_err());
        }
        let e = Pacer::new(10.0, 0.0).err().expect("stale 0");
        assert!(e.to_string().contains("stale_ms"), "{e}");
    }
}
