//! What is in the room besides the track: walls with windows, and the obstacles (cardboard boxes
//! and other cars), which the expert and the renderer both read.

use crate::track::Track;
use glam::{Vec2, Vec3};
use rand::RngExt;

/// Label class of an obstacle, as the detector learns it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObstacleClass {
    /// A cardboard box.
    Box = 0,
    /// Another car.
    Car = 1,
}

/// Class names by class id (the message crate's list, so labels and detector agree).
pub use gazeflow_msg::payload::CLASS_NAMES;

/// An obstacle standing on the floor: an oriented box.
#[derive(Debug, Clone)]
pub struct Obstacle {
    /// What it is.
    pub class: ObstacleClass,
    /// Centre of its footprint.
    pub centre: Vec2,
    /// Heading (radians).
    pub yaw: f32,
    /// Half extents: along its heading, across, and half its height.
    pub half: Vec3,
    /// Base colour.
    pub colour: [f32; 3],
    /// Where it is along the track.
    pub s: f32,
    /// Lateral offset from the centre line.
    pub lateral: f32,
    /// Forward speed along the track (0 for static obstacles).
    pub speed: f32,
    /// The lateral offset a moving obstacle keeps when nothing is in its way.
    pub lane: f32,
}

/// A window in one of the four walls.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    /// Wall index: 0 = south (min y), 1 = east (max x), 2 = north, 3 = west.
    pub wall: u8,
    /// Start and end along the wall (metres from the wall's start corner).
    pub u: (f32, f32),
    /// Bottom and top height.
    pub z: (f32, f32),
}

/// The walls' look.
#[derive(Debug, Clone)]
pub struct Walls {
    /// Ceiling height (metres).
    pub height: f32,
    /// Wall paint colour.
    pub colour: [f32; 3],
    /// Windows.
    pub windows: Vec<Window>,
}

/// How many obstacles of each kind a drive has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObstacleCounts {
    /// Static cardboard boxes.
    pub boxes: usize,
    /// Other cars driving the track, slower than the ego car.
    pub cars: usize,
}

impl Default for ObstacleCounts {
    fn default() -> Self {
        Self { boxes: 5, cars: 2 }
    }
}

impl Walls {
    /// Draws walls and windows for `track`'s room.
    pub fn generate(track: &Track, rng: &mut impl RngExt) -> Self {
        let size = track.room.max - track.room.min;
        let mut windows = Vec::new();
        for wall in 0..4u8 {
            let len = if wall % 2 == 0 { size.x } else { size.y };
            if rng.random_bool(0.35) {
                continue;
            }
            let count = rng.random_range(1..=((len / 3.0) as usize).max(1));
            let pitch = len / count as f32;
            let width = rng.random_range(0.9..1.6f32).min(pitch * 0.8);
            let bottom = rng.random_range(0.8..1.1f32);
            let top = rng.random_range(2.1..2.5f32);
            for k in 0..count {
                let mid = (k as f32 + 0.5) * pitch;
                windows.push(Window {
                    wall,
                    u: (mid - width / 2.0, mid + width / 2.0),
                    z: (bottom, top),
                });
            }
        }
        let tone = rng.random_range(215.0..245.0f32);
        let colour = [
            tone * rng.random_range(0.93..1.0f32),
            tone * rng.random_range(0.93..1.0f32),
            tone * rng.random_range(0.9..1.0f32),
        ];
        Self {
            height: 2.8,
            colour,
            windows,
        }
    }
}

/// Places obstacles along the track, spaced so that the ego car can always pass, and none
/// within the first metres where the ego car starts.
pub fn place_obstacles(
    track: &Track,
    counts: ObstacleCounts,
    rng: &mut impl RngExt,
) -> Vec<Obstacle> {
    let mut out = Vec::new();
    let usable = track.length() - 4.0;
    let slots = counts.boxes.max(1);
    for k in 0..counts.boxes {
        let s = 4.0 + (k as f32 + rng.random_range(0.35..0.65f32)) * usable / slots as f32;
        let half = Vec3::new(
            rng.random_range(0.12..0.22f32),
            rng.random_range(0.12..0.22f32),
            rng.random_range(0.1..0.2f32),
        );
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let lateral = side * rng.random_range(0.0..(track.half_width - 0.2 - half.x.max(half.y)));
        let tone = rng.random_range(0.85..1.1f32);
        out.push(Obstacle {
            class: ObstacleClass::Box,
            centre: track.at(s, lateral),
            yaw: track.tangent(s).to_angle() + rng.random_range(-0.6..0.6f32),
            half,
            colour: [178.0 * tone, 136.0 * tone, 92.0 * tone],
            s: track.wrap(s),
            lateral,
            speed: 0.0,
            lane: lateral,
        });
    }
    const CAR_COLOURS: [[f32; 3]; 5] = [
        [200.0, 30.0, 35.0],
        [30.0, 70.0, 190.0],
        [240.0, 240.0, 240.0],
        [30.0, 30.0, 34.0],
        [235.0, 180.0, 20.0],
    ];
    for k in 0..counts.cars {
        let s = track.length() * (k as f32 + 0.5) / counts.cars as f32 + 2.0;
        let lane = if k % 2 == 0 { 0.3 } else { -0.3 };
        out.push(Obstacle {
            class: ObstacleClass::Car,
            centre: track.at(s, lane),
            yaw: track.tangent(s).to_angle(),
            half: Vec3::new(0.29, 0.15, 0.09),
            colour: CAR_COLOURS[rng.random_range(0..CAR_COLOURS.len())],
            s: track.wrap(s),
            lateral: lane,
            speed: rng.random_range(0.7..1.2f32),
            lane,
        });
    }
    out
}

/// Moves the other cars along the track for `dt` seconds. They keep their lane and swerve
/// round the boxes in it.
pub fn move_cars(track: &Track, obstacles: &mut [Obstacle], dt: f32) {
    let boxes: Vec<(f32, f32, f32)> = obstacles
        .iter()
        .filter(|o| o.class == ObstacleClass::Box)
        .map(|o| (o.s, o.lateral, o.half.x.max(o.half.y)))
        .collect();
    for car in obstacles.iter_mut().filter(|o| o.speed > 0.0) {
        let mut target = car.lane;
        for &(s, lateral, r) in &boxes {
            let ahead = ahead_distance(track, car.s, s);
            if (-0.6..1.5).contains(&ahead) && (lateral - car.lane).abs() < r + 0.3 {
                let limit = track.half_width - 0.2;
                target = if lateral > 0.0 {
                    (lateral - r - 0.28).max(-limit)
                } else {
                    (lateral + r + 0.28).min(limit)
                };
            }
        }
        let max_step = 0.5 * dt;
        car.lateral += (target - car.lateral).clamp(-max_step, max_step);
        car.s = track.wrap(car.s + car.speed * dt);
        car.centre = track.at(car.s, car.lateral);
        car.yaw = track.tangent(car.s).to_angle();
    }
}

/// How far `to` lies ahead of `from` along the track, in `-length/2..length/2`.
pub fn ahead_distance(track: &Track, from: f32, to: f32) -> f32 {
    let d = track.wrap(to - from);
    if d > track.length() / 2.0 {
        d - track.length()
    } else {
        d
    }
}
