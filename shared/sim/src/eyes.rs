//! What the simulated driver can look at in the frame on the monitor.

use crate::camera::Intrinsics;
use crate::gaze::{Looker, Target};
use crate::track::Track;
use crate::Shown;
use glam::Vec2;
use rand::RngExt;
use rand_pcg::Pcg64Mcg;

pub(crate) struct Eyes<'a> {
    pub track: &'a Track,
    pub shown: &'a Shown,
    pub k: &'a Intrinsics,
}

impl Eyes<'_> {
    fn in_frame(&self, p: Vec2) -> Option<Vec2> {
        let (w, h) = (self.k.width as f32, self.k.height as f32);
        (p.x >= 0.0 && p.y >= 0.0 && p.x < w && p.y < h).then_some(p)
    }
}

impl Looker for Eyes<'_> {
    fn car_px(&self, target: &Target) -> Option<Vec2> {
        match *target {
            Target::World(p) => self
                .shown
                .pose
                .project(self.k, p)
                .and_then(|q| self.in_frame(q)),
            Target::Obstacle(i) => {
                let c = *self.shown.centres.get(i)?;
                self.shown
                    .pose
                    .project(self.k, c)
                    .and_then(|q| self.in_frame(q))
            }
            Target::Away(p) => Some(p),
        }
    }

    fn candidates(&self, rng: &mut Pcg64Mcg) -> Vec<(Target, f32)> {
        let s = self.shown.s;
        let mut out = Vec::new();
        let ahead = rng.random_range(1.0..2.6f32);
        let p = self.track.at(s + ahead, self.shown.planned_offset);
        out.push((Target::World(p.extend(0.0)), 0.45));
        let apex = (1..25)
            .map(|k| s + 0.8 + k as f32 * 0.2)
            .map(|sa| (sa, self.track.curvature(sa)))
            .fold((0.0, 0.0f32), |best, c| {
                if c.1.abs() > best.1.abs() {
                    c
                } else {
                    best
                }
            });
        if apex.1.abs() > 0.3 {
            let offset = apex.1.signum() * (self.track.half_width - 0.08);
            out.push((
                Target::World(self.track.at(apex.0, offset).extend(0.03)),
                0.25,
            ));
        }
        for label in &self.shown.labels {
            let c = self.shown.centres[label.obstacle];
            let dist = c.truncate().distance(self.shown.pose.pos);
            if dist < 4.5 {
                out.push((
                    Target::Obstacle(label.obstacle),
                    0.05 + 0.3 * (1.0 - dist / 4.5),
                ));
            }
        }
        out.retain(|(t, _)| self.car_px(t).is_some());
        let (w, h) = (self.k.width as f32, self.k.height as f32);
        let spot = match rng.random_range(0..3) {
            0 => Vec2::new(
                rng.random_range(-0.3..-0.05) * w,
                rng.random_range(0.1..0.9) * h,
            ),
            1 => Vec2::new(
                rng.random_range(1.05..1.3) * w,
                rng.random_range(0.1..0.9) * h,
            ),
            _ => Vec2::new(
                rng.random_range(0.1..0.9) * w,
                rng.random_range(1.1..1.4) * h,
            ),
        };
        out.push((Target::Away(spot), 0.03));
        out
    }
}
