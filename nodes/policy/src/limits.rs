//! The car's limits: whatever the network says, the command sent is within them (a network
//! output that is not a number stops the car straight).

use anyhow::{bail, Result};
use gazeflow_node::msg::DriveCommand;

/// Steering and speed limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    max_steering: f32,
    max_speed: f32,
}

impl Limits {
    /// Steering within ±`max_steering` rad, speed within 0..`max_speed` m/s.
    pub fn new(max_steering: f32, max_speed: f32) -> Result<Self> {
        if !(max_steering.is_finite() && max_steering > 0.0) {
            bail!("max_steering_rad must be a positive number (got {max_steering})");
        }
        if !(max_speed.is_finite() && max_speed >= 0.0) {
            bail!("max_speed_mps must be 0 or more (got {max_speed})");
        }
        Ok(Self {
            max_steering,
            max_speed,
        })
    }

    /// The command within the limits, and whether it had to be changed.
    pub fn apply(&self, (steering, speed): (f32, f32)) -> (DriveCommand, bool) {
        if !(steering.is_finite() && speed.is_finite()) {
            let stop = DriveCommand {
                steering_rad: 0.0,
                speed_mps: 0.0,
            };
            return (stop, true);
        }
        let cmd = DriveCommand {
            steering_rad: steering.clamp(-self.max_steering, self.max_steering),
            speed_mps: speed.clamp(0.0, self.max_speed),
        };
        let changed = cmd.steering_rad != steering || cmd.speed_mps != speed;
        (cmd, changed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_are_clamped_and_nonsense_stops_the_car() {
        let l = Limits::new(0.46, 3.0).expect("limits");
        let (c, changed) = l.apply((0.1, 1.5));
        assert_eq!((c.steering_rad, c.speed_mps, changed), (0.1, 1.5, false));
        let (c, changed) = l.apply((-2.0, 9.0));
        assert_eq!((c.steering_rad, c.speed_mps, changed), (-0.46, 3.0, true));
        let (c, changed) = l.apply((0.2, -1.0));
        assert_eq!((c.steering_rad, c.speed_mps, changed), (0.2, 0.0, true));
        let (c, changed) = l.apply((f32::NAN, 1.0));
        assert_eq!((c.steering_rad, c.speed_mps, changed), (0.0, 0.0, true));
        assert!(Limits::new(0.0, 3.0).is_err());
        assert!(Limits::new(0.46, f32::INFINITY).is_err());
    }
}
