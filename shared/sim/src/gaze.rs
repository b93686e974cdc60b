//! A simulated human driver's eyes: fixations on the look-ahead point, apexes and obstacles,
//! smooth pursuit while a fixated point moves in the image, saccades between targets with a
//! minimum-jerk profile and the main-sequence duration, blinks, glances off the screen, and
//! eye-tracker noise.

use glam::{Mat3, Vec2, Vec3};
use rand::RngExt;
use rand_distr::{Distribution, Exp, Normal};
use rand_pcg::Pcg64Mcg;

/// Something the driver can look at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// A fixed point in the world (on the track, an apex).
    World(Vec3),
    /// The centre of an obstacle, which may move.
    Obstacle(usize),
    /// A point off the monitor, in car-frame pixel units (outside the frame).
    Away(Vec2),
}

/// What the gaze model needs from the world: where targets appear on the monitor, and what
/// there is to look at.
pub trait Looker {
    /// Car-frame pixel of `target` in the frame on the monitor, `None` when it is not in view.
    fn car_px(&self, target: &Target) -> Option<Vec2>;
    /// Targets worth a look now, with weights.
    fn candidates(&self, rng: &mut Pcg64Mcg) -> Vec<(Target, f32)>;
}

#[derive(Debug, Clone, Copy)]
struct Saccade {
    from: Vec2,
    start: f64,
    duration: f64,
}

/// The eye state between samples.
#[derive(Debug, Clone)]
pub struct GazeModel {
    rng: Pcg64Mcg,
    target: Option<Target>,
    fixation_end: f64,
    saccade: Option<Saccade>,
    blink_until: f64,
    next_blink: f64,
    last_scene: Option<Vec2>,
    scene_f: f32,
    noise: Normal<f32>,
}

impl GazeModel {
    /// A driver's eyes; `scene_f` is the scene camera's focal length (for saccade amplitudes).
    pub fn new(seed: u64, scene_f: f32) -> Self {
        use rand::SeedableRng;
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let next_blink = 1.0 + rng.random_range(0.0..3.0);
        Self {
            rng,
            target: None,
            fixation_end: 0.0,
            saccade: None,
            blink_until: 0.0,
            next_blink,
            last_scene: None,
            scene_f,
            noise: Normal::new(0.0, 0.6).expect("valid sigma"),
        }
    }

    /// The tracker's sample at time `t` (seconds) in scene pixels, `None` during a blink.
    /// `to_scene` maps car-frame pixels to scene pixels at `t`.
    pub fn sample(&mut self, t: f64, world: &impl Looker, to_scene: &Mat3) -> Option<Vec2> {
        if t >= self.next_blink {
            let length = self.rng.random_range(0.1..0.25);
            self.blink_until = t + length;
            let gap = Exp::new(1.0 / 3.5)
                .expect("positive rate")
                .sample(&mut self.rng);
            self.next_blink = self.blink_until + 0.8 + gap;
        }
        if t < self.blink_until {
            return None;
        }
        let mut goal = self.target.and_then(|tg| world.car_px(&tg));
        if goal.is_none() || t >= self.fixation_end {
            self.choose(t, world, to_scene);
            goal = self.target.and_then(|tg| world.car_px(&tg));
        }
        let goal = crate::scene::apply(to_scene, goal?);
        let mut pos = goal;
        if let Some(s) = self.saccade {
            let tau = ((t - s.start) / s.duration).clamp(0.0, 1.0) as f32;
            if tau < 1.0 {
                let k = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
                pos = s.from.lerp(goal, k);
            } else {
                self.saccade = None;
            }
        }
        let noisy = pos
            + Vec2::new(
                self.noise.sample(&mut self.rng),
                self.noise.sample(&mut self.rng),
            );
        self.last_scene = Some(pos);
        Some(noisy)
    }

    fn choose(&mut self, t: f64, world: &impl Looker, to_scene: &Mat3) {
        let options = world.candidates(&mut self.rng);
        let total: f32 = options.iter().map(|(_, w)| w).sum();
        self.target = None;
        if total <= 0.0 {
            return;
        }
        let mut pick = self.rng.random_range(0.0..total);
        for (tg, w) in options {
            if pick < w {
                self.target = Some(tg);
                break;
            }
            pick -= w;
        }
        let Some(target) = self.target else {
            return;
        };
        let exp = Exp::new(1.0 / 0.13).expect("positive rate");
        let dwell = match target {
            Target::Away(_) => self.rng.random_range(0.3..0.8),
            _ => 0.1 + exp.sample(&mut self.rng) + exp.sample(&mut self.rng),
        };
        self.fixation_end = t + dwell;
        self.saccade = self.last_scene.map(|from| {
            let goal = world
                .car_px(&target)
                .map_or(from, |p| crate::scene::apply(to_scene, p));
            let amplitude_deg = (goal.distance(from) / self.scene_f).atan().to_degrees();
            Saccade {
                from,
                start: t,
                duration: 0.021 + 0.0022 * amplitude_deg as f64,
            }
        });
    }
}
