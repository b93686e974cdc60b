//! The ego car and its expert driver: a Stanley controller along the track with swerves round
//! the obstacles ahead. Its commands are the imitation policy's labels.

use crate::track::Track;
use crate::world::{ahead_distance, Obstacle};
use glam::Vec2;
use std::collections::HashMap;

/// Axle distance of an F1TENTH car (metres).
pub const WHEELBASE: f32 = 0.33;
/// Steering limit (radians).
pub const MAX_STEER: f32 = 0.4;
/// Half the ego car's width (metres).
pub const HALF_WIDTH: f32 = 0.15;

/// The ego car's state (kinematic bicycle, reference point at the rear axle).
#[derive(Debug, Clone, Copy)]
pub struct Vehicle {
    /// Rear-axle position.
    pub pos: Vec2,
    /// Heading (radians).
    pub yaw: f32,
    /// Forward speed (m/s).
    pub speed: f32,
    /// Current steering angle (radians).
    pub steer: f32,
    /// Arclength along the track, kept for fast lookups.
    pub s: f32,
    /// Lateral offset from the centre line.
    pub lateral: f32,
}

/// What the expert commands; the imitation policy's targets.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Command {
    /// Steering angle (radians, positive left).
    pub steering_rad: f32,
    /// Speed (m/s).
    pub speed_mps: f32,
}

/// The expert's tuning.
#[derive(Debug, Clone, Copy)]
pub struct ExpertStyle {
    /// Top speed on straights (m/s).
    pub max_speed: f32,
    /// Lateral acceleration it accepts in curves (m/s²).
    pub max_lateral_accel: f32,
}

impl Default for ExpertStyle {
    fn default() -> Self {
        Self {
            max_speed: 2.2,
            max_lateral_accel: 2.0,
        }
    }
}

/// The expert driver. Remembers which side it chose for each obstacle so it never dithers.
#[derive(Debug, Clone, Default)]
pub struct Expert {
    style: ExpertStyle,
    sides: HashMap<usize, f32>,
    /// The lateral offset the expert aims for now (also where the driver's eyes look ahead).
    pub planned_offset: f32,
}

impl Vehicle {
    /// A car standing still-ish at the start of the track.
    pub fn at_start(track: &Track) -> Self {
        Self {
            pos: track.point(0.0),
            yaw: track.tangent(0.0).to_angle(),
            speed: 1.0,
            steer: 0.0,
            s: 0.0,
            lateral: 0.0,
        }
    }

    /// On the centre line at arclength `s`, facing along the track at 1 m/s: where a safety
    /// driver puts a car that left the track.
    pub fn back_on_track(track: &Track, s: f32) -> Self {
        let s = track.wrap(s);
        Self {
            pos: track.point(s),
            yaw: track.tangent(s).to_angle(),
            speed: 1.0,
            steer: 0.0,
            s,
            lateral: 0.0,
        }
    }

    /// Unit heading vector.
    pub fn forward(&self) -> Vec2 {
        Vec2::from_angle(self.yaw)
    }

    /// Integrates the kinematic bicycle for `dt` seconds under `cmd`, with steering and
    /// throttle lags like a real servo and motor.
    pub fn step(&mut self, track: &Track, cmd: Command, dt: f32) {
        self.steer += (cmd.steering_rad - self.steer) * (dt / 0.06).min(1.0);
        self.speed += (cmd.speed_mps - self.speed) * (dt / 0.4).min(1.0);
        self.yaw += self.speed / WHEELBASE * self.steer.tan() * dt;
        self.pos += self.forward() * self.speed * dt;
        let (s, lateral) = track.locate(self.pos, Some(self.s));
        self.s = s;
        self.lateral = lateral;
    }
}

impl Expert {
    /// An expert with the given tuning.
    pub fn new(style: ExpertStyle) -> Self {
        Self {
            style,
            ..Self::default()
        }
    }

    /// The command for the car's current state: a Stanley controller tracking the centre line
    /// shifted round the obstacles ahead.
    pub fn command(&mut self, track: &Track, car: &Vehicle, obstacles: &[Obstacle]) -> Command {
        let (speed_cap, avoid) = self.avoid(track, car, obstacles);
        let offset_at = |s: f32| offset_at(track, &avoid, s);
        let front = car.pos + car.forward() * WHEELBASE;
        let (s_front, lateral_front) = track.locate(front, Some(car.s + WHEELBASE));
        let off = offset_at(s_front);
        let slope = (offset_at(s_front + 0.1) - off) / 0.1;
        self.planned_offset = offset_at(s_front + 1.0);
        let path_heading = track.tangent(s_front).to_angle() + slope.atan();
        let heading_error = wrap_angle(path_heading - car.yaw);
        let cross = lateral_front - off;
        let steer = heading_error + (-2.5 * cross).atan2(car.speed + 0.4);
        let kappa = (0..10)
            .map(|k| track.curvature(car.s + k as f32 * 0.25).abs())
            .fold(0.0f32, f32::max);
        let curve_speed = (self.style.max_lateral_accel / kappa.max(1e-3)).sqrt();
        Command {
            steering_rad: steer.clamp(-MAX_STEER, MAX_STEER),
            speed_mps: speed_cap.min(curve_speed).max(0.0),
        }
    }

    /// The speed cap the obstacles ahead allow and, farthest first, where to pass each:
    /// (its arc length, the wanted lateral offset there).
    fn avoid(
        &mut self,
        track: &Track,
        car: &Vehicle,
        obstacles: &[Obstacle],
    ) -> (f32, Vec<(f32, f32)>) {
        let limit = track.half_width - 0.22;
        let mut speed_cap = self.style.max_speed;
        let mut avoid = Vec::new();
        // Nearest first: each side is chosen relative to where the previous swerve leaves us.
        let mut order: Vec<(f32, usize)> = obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| (ahead_distance(track, car.s, o.s), i))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut reference = car.lateral;
        for (ahead, i) in order {
            let o = &obstacles[i];
            if !(-1.2..3.8).contains(&ahead) {
                self.sides.remove(&i);
                continue;
            }
            let clear = o.half.x.hypot(o.half.y) + HALF_WIDTH + 0.1;
            if o.speed > 0.0 && !self.sides.contains_key(&i) && ahead > 0.0 {
                // Overtake only on a clear stretch; behind a car that is passing a box, or with
                // no room beside it, follow it at a safe gap.
                let busy = obstacles.iter().any(|b| {
                    b.speed == 0.0 && (-1.0..6.0).contains(&ahead_distance(track, o.s, b.s))
                });
                let room = o.lateral + clear <= limit || o.lateral - clear >= -limit;
                if busy || !room || ahead > 1.6 {
                    speed_cap = speed_cap.min(follow_speed(o.speed, ahead));
                    continue;
                }
            }
            let side = *self.sides.entry(i).or_insert_with(|| {
                let left = o.lateral + clear;
                let right = o.lateral - clear;
                match (left <= limit, right >= -limit) {
                    (true, true) if (left - reference).abs() <= (right - reference).abs() => 1.0,
                    (true, true) => -1.0,
                    (true, false) => 1.0,
                    (false, true) => -1.0,
                    (false, false) if limit - left >= right + limit => 1.0,
                    (false, false) => -1.0,
                }
            });
            // Beside or behind it, the side is the one we are on.
            let side = if ahead < 0.3 {
                let actual = if car.lateral >= o.lateral { 1.0 } else { -1.0 };
                self.sides.insert(i, actual);
                actual
            } else {
                side
            };
            let wanted = o.lateral + side * clear;
            if o.speed > 0.0 && wanted.abs() > limit && ahead > 0.4 {
                // The car moved into our gap: fall back behind it.
                self.sides.remove(&i);
                speed_cap = speed_cap.min(follow_speed(o.speed, ahead));
                continue;
            }
            if (-0.3..1.5).contains(&ahead) {
                speed_cap = speed_cap.min(1.8);
                if wanted.abs() > limit && o.speed > 0.0 {
                    speed_cap = speed_cap.min(o.speed);
                }
            }
            reference = wanted.clamp(-limit, limit);
            avoid.push((ahead, o.s, reference));
        }
        avoid.sort_by(|a, b| b.0.total_cmp(&a.0));
        (
            speed_cap,
            avoid.into_iter().map(|(_, s, w)| (s, w)).collect(),
        )
    }
}

/// The path's lateral offset at arc length `s`, blending the passes farthest first, so the
/// nearest obstacle has the last word: a slalom, not a compromise that hits both.
fn offset_at(track: &Track, avoid: &[(f32, f32)], s: f32) -> f32 {
    let mut off: f32 = 0.0;
    for &(so, wanted) in avoid {
        let d = ahead_distance(track, s, so);
        let w = if d > 0.7 {
            1.0 - smoothstep((d - 0.7) / 2.0)
        } else if d < -0.5 {
            1.0 - smoothstep((-0.5 - d) / 0.7)
        } else {
            1.0
        };
        off += (wanted - off) * w;
    }
    off
}

fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

fn wrap_angle(a: f32) -> f32 {
    (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

/// Speed that settles 1.1 m (rear axle to its centre) behind a car driving at `speed`.
fn follow_speed(speed: f32, ahead: f32) -> f32 {
    (speed + 1.5 * (ahead - 1.1)).max(0.0)
}
