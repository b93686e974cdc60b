//! Closed loop: with the `command` input wired, the simulated car follows the commands it
//! receives instead of the expert (who keeps publishing what it would have done). The command
//! of frame N (by lineage) takes effect at frame N + `delay` (the actuation delay; the car
//! brakes during the first `delay` frames, before any command can exist). A command that goes
//! stale (none new within the timeout) brakes the car to a stop, and each such stop is counted.
//!
//! `lockstep` pacing: before frame N + `delay` the simulator waits (up to the timeout) for a
//! command of frame N or later, so a slow machine and a fast one drive the same drive. With
//! `delay` at least 1, nodes that hand out a frame's result only after later frames arrive
//! (the gaze projector) cannot deadlock the loop, as long as `delay` covers their lag.

use anyhow::{bail, Result};
use gazeflow_node::msg::DriveCommand;
use gazeflow_node::{Event, Node, NodeError};
use gazeflow_sim::expert::Command;
use gazeflow_sim::Steering;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// At most this many commands wait to take effect.
const MAX_WAITING: usize = 256;

/// The command input and what it did.
pub struct ClosedLoop {
    delay: u64,
    timeout: Duration,
    lockstep: bool,
    commands: BTreeMap<u64, DriveCommand>,
    newest_at: Option<Instant>,
    stale: bool,
    /// Commands received.
    pub received: u64,
    /// Commands that were not a drive command.
    pub rejected: u64,
    /// Times the car braked to a stop because commands went stale.
    pub stale_stops: u64,
}

impl ClosedLoop {
    /// Commands take effect `delay` frames after their frame; stale after `timeout_ms`.
    pub fn new(delay: u64, timeout_ms: f64, lockstep: bool) -> Result<Self> {
        if !(timeout_ms.is_finite() && timeout_ms > 0.0) {
            bail!("command_timeout_ms must be positive (got {timeout_ms})");
        }
        if lockstep && delay == 0 {
            bail!("lockstep needs actuation_delay_frames of at least 1 (the command of a frame cannot come before the frame)");
        }
        Ok(Self {
            delay,
            timeout: Duration::from_secs_f64(timeout_ms / 1e3),
            lockstep,
            commands: BTreeMap::new(),
            newest_at: None,
            stale: false,
            received: 0,
            rejected: 0,
            stale_stops: 0,
        })
    }

    /// Reads what has arrived on the command input, waiting at most `wait` for the first.
    fn read(&mut self, node: &mut Node, wait: Duration) -> Result<(), NodeError> {
        let mut wait = wait;
        while let Some(ev) = node.recv_timeout(wait)? {
            wait = Duration::ZERO;
            let Event::Input(msg) = ev else { continue };
            if &*msg.input != "command" {
                continue;
            }
            match DriveCommand::decode(msg.payload()) {
                Ok(c) if c.steering_rad.is_finite() && c.speed_mps.is_finite() => {
                    self.received += 1;
                    self.newest_at = Some(Instant::now());
                    self.commands.insert(msg.header.source_sequence, c);
                    while self.commands.len() > MAX_WAITING {
                        self.commands.pop_first();
                    }
                }
                _ => self.rejected += 1,
            }
        }
        Ok(())
    }

    /// Who drives from frame `frame` on.
    pub fn steer(&mut self, node: &mut Node, frame: u64) -> Result<Steering, NodeError> {
        self.read(node, Duration::ZERO)?;
        let Some(need) = frame.checked_sub(self.delay) else {
            return Ok(Steering::Brake);
        };
        if self.lockstep {
            let started = Instant::now();
            while self.commands.range(need..).next().is_none() {
                let left = self.timeout.saturating_sub(started.elapsed());
                if left.is_zero() || node.should_stop() {
                    return Ok(self.go_stale());
                }
                self.read(node, left.min(Duration::from_millis(50)))?;
            }
        } else {
            // The clock of a first command starts when one is first needed.
            let newest = *self.newest_at.get_or_insert_with(Instant::now);
            if newest.elapsed() > self.timeout {
                return Ok(self.go_stale());
            }
        }
        // The newest command old enough to have taken effect; older ones are done with.
        let Some((&seq, &c)) = self.commands.range(..=need).next_back() else {
            return Ok(Steering::Brake);
        };
        self.commands = self.commands.split_off(&seq);
        self.stale = false;
        Ok(Steering::External(Command {
            steering_rad: c.steering_rad,
            speed_mps: c.speed_mps,
        }))
    }

    fn go_stale(&mut self) -> Steering {
        if !self.stale {
            self.stale = true;
            self.stale_stops += 1;
        }
        Steering::Brake
    }
}
