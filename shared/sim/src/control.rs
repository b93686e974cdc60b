//! Who drives the ego car, and how the drive went. The expert always computes its command (the
//! camera source publishes it as the reference); the car follows the expert, a command from
//! outside (a policy in closed loop), or brakes to a stop when the outside command is stale.

use crate::expert::{Command, Vehicle};
use crate::track::Track;

/// What the car follows from now on.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum Steering {
    /// The built-in expert (open loop: recording data).
    #[default]
    Expert,
    /// A command from outside, held until the next one.
    External(Command),
    /// Full braking with the steering held: what a car does when its driver goes silent.
    Brake,
}

impl Steering {
    /// The command applied this tick, given the expert's and the car's state.
    pub fn applied(self, expert: Command, car: &Vehicle) -> Command {
        match self {
            Steering::Expert => expert,
            Steering::External(c) => c,
            Steering::Brake => Command {
                steering_rad: car.steer,
                speed_mps: 0.0,
            },
        }
    }
}

/// How the drive went, for tests, reports and the closed-loop evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriveStats {
    /// Distance driven (metres, along the car's path).
    pub distance_m: f64,
    /// Progress along the centre line (metres; driving backwards counts against it).
    pub progress_m: f64,
    /// Laps completed (whole laps of progress).
    pub laps: u32,
    /// Times the ego car touched an obstacle.
    pub collisions: u32,
    /// Physics ticks with the car's centre within 10 cm of a tube or beyond.
    pub off_track_ticks: u64,
    /// Times the car went off the track (entered that band).
    pub off_track_events: u32,
    /// Progress along the centre line before the first off-track event (the whole progress
    /// when there was none).
    pub progress_before_off_track_m: f64,
    /// Largest |lateral offset| seen (metres).
    pub max_lateral_m: f32,
    /// Sum of |lateral offset| over ticks (for the mean).
    pub lateral_sum_m: f64,
    /// Physics ticks so far.
    pub ticks: u64,
    /// Whether the last tick was off the track.
    last_off: bool,
}

impl DriveStats {
    /// Whether the last tick was off the track.
    pub fn is_off_track(&self) -> bool {
        self.last_off
    }

    /// Mean |distance from the centre line| (metres).
    pub fn mean_abs_lateral_m(&self) -> f64 {
        self.lateral_sum_m / self.ticks.max(1) as f64
    }

    /// Adds one tick: the car moved from `before` (position, arclength) to `car`.
    pub(crate) fn tick(&mut self, track: &Track, before: (glam::Vec2, f32), car: &Vehicle) {
        self.ticks += 1;
        self.distance_m += before.0.distance(car.pos) as f64;
        let len = track.length();
        let mut ds = car.s - before.1;
        if ds > len / 2.0 {
            ds -= len;
        } else if ds < -len / 2.0 {
            ds += len;
        }
        self.progress_m += ds as f64;
        self.laps = (self.progress_m.max(0.0) / len as f64).floor() as u32;
        let lateral = car.lateral.abs();
        self.lateral_sum_m += lateral as f64;
        self.max_lateral_m = self.max_lateral_m.max(lateral);
        let off = lateral > track.half_width - 0.1;
        if off {
            self.off_track_events += u32::from(!self.last_off);
            self.off_track_ticks += 1;
        }
        if self.off_track_events == 0 {
            self.progress_before_off_track_m = self.progress_m;
        }
        self.last_off = off;
    }
}
