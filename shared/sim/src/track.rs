//! The race track: a closed centre line with a fixed width, generated from a seed, inside a room.

use glam::Vec2;
use rand::RngExt;

/// Spacing of the resampled centre line (metres).
const STEP: f32 = 0.02;

/// The rectangular room the track sits in (metres, origin at its centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Room {
    /// Lower-left corner.
    pub min: Vec2,
    /// Upper-right corner.
    pub max: Vec2,
}

/// A closed loop of tube-bounded track. Arclength `s` runs counter-clockwise and wraps.
#[derive(Debug, Clone)]
pub struct Track {
    pts: Vec<Vec2>,
    length: f32,
    /// Half of the drivable width, centre to tube axis (metres).
    pub half_width: f32,
    /// The room around the track.
    pub room: Room,
}

impl Track {
    /// Draws a track layout. Layouts are rejected and redrawn until they are drivable: no
    /// curve tighter than the car can take, no two stretches of track touching.
    pub fn generate(rng: &mut impl RngExt) -> Self {
        loop {
            if let Some(track) = Self::try_generate(rng) {
                return track;
            }
        }
    }

    fn try_generate(rng: &mut impl RngExt) -> Option<Self> {
        let room_w = rng.random_range(9.0..13.0f32);
        let room_h = rng.random_range(6.5..9.0f32);
        let half_width = rng.random_range(0.7..0.9f32);
        let harmonics: Vec<(f32, f32, f32)> = (2..=5)
            .map(|k| {
                let k = k as f32;
                let amp = rng.random_range(0.0..0.3 / k.sqrt());
                let phase = rng.random_range(0.0..std::f32::consts::TAU);
                (k, amp, phase)
            })
            .collect();
        let n = 2048;
        let raw: Vec<Vec2> = (0..n)
            .map(|i| {
                let th = i as f32 / n as f32 * std::f32::consts::TAU;
                let r = 1.0
                    + harmonics
                        .iter()
                        .map(|(k, a, p)| a * (k * th + p).cos())
                        .sum::<f32>();
                Vec2::new(r * th.cos(), r * th.sin())
            })
            .collect();
        let margin = half_width + 0.6;
        let (hx, hy) = (room_w / 2.0 - margin, room_h / 2.0 - margin);
        let sx = raw.iter().map(|p| p.x.abs()).fold(0.0, f32::max);
        let sy = raw.iter().map(|p| p.y.abs()).fold(0.0, f32::max);
        let scaled: Vec<Vec2> = raw
            .iter()
            .map(|p| Vec2::new(p.x / sx * hx, p.y / sy * hy))
            .collect();
        let track = Self {
            pts: resample(&scaled, STEP),
            length: 0.0,
            half_width,
            room: Room {
                min: Vec2::new(-room_w / 2.0, -room_h / 2.0),
                max: Vec2::new(room_w / 2.0, room_h / 2.0),
            },
        };
        let track = Self {
            length: track.pts.len() as f32 * STEP,
            ..track
        };
        track.is_drivable().then_some(track)
    }

    fn is_drivable(&self) -> bool {
        let min_radius = 1.2;
        let coarse = 0.1;
        let n = (self.length / coarse) as usize;
        for i in 0..n {
            if self.curvature(i as f32 * coarse).abs() > 1.0 / min_radius {
                return false;
            }
        }
        // Stretches more than 4 m apart along the track must stay apart in the room.
        let clearance = 2.0 * self.half_width + 0.8;
        for i in 0..n {
            for j in (i + 1)..n {
                let along = (j - i) as f32 * coarse;
                if along.min(self.length - along) < 4.0 {
                    continue;
                }
                let a = self.point(i as f32 * coarse);
                let b = self.point(j as f32 * coarse);
                if a.distance(b) < clearance {
                    return false;
                }
            }
        }
        true
    }

    /// Length of one lap (metres).
    pub fn length(&self) -> f32 {
        self.length
    }

    /// Wraps an arclength into `0..length`.
    pub fn wrap(&self, s: f32) -> f32 {
        s.rem_euclid(self.length)
    }

    /// Centre-line point at arclength `s`.
    pub fn point(&self, s: f32) -> Vec2 {
        let u = self.wrap(s) / STEP;
        let i = u.floor() as usize % self.pts.len();
        let j = (i + 1) % self.pts.len();
        let f = u - u.floor();
        self.pts[i].lerp(self.pts[j], f)
    }

    /// Unit direction of travel at `s`.
    pub fn tangent(&self, s: f32) -> Vec2 {
        (self.point(s + 0.05) - self.point(s - 0.05)).normalize_or_zero()
    }

    /// Unit normal pointing to the left of travel at `s`.
    pub fn normal(&self, s: f32) -> Vec2 {
        self.tangent(s).perp()
    }

    /// Signed curvature at `s` (1/m, positive turning left).
    pub fn curvature(&self, s: f32) -> f32 {
        let h = 0.15;
        let (t0, t1) = (self.tangent(s - h), self.tangent(s + h));
        t0.perp_dot(t1).atan2(t0.dot(t1)) / (2.0 * h)
    }

    /// The point `offset` metres left of the centre line at `s`.
    pub fn at(&self, s: f32, offset: f32) -> Vec2 {
        self.point(s) + self.normal(s) * offset
    }

    /// Arclength and signed lateral offset of `p`, searching within 2 m of `near` when given.
    pub fn locate(&self, p: Vec2, near: Option<f32>) -> (f32, f32) {
        let n = self.pts.len();
        let (lo, count) = match near {
            Some(s) => {
                let c = self.wrap(s) / STEP;
                let w = (2.0 / STEP) as usize;
                (c as usize + n - w, 2 * w)
            }
            None => (0, n),
        };
        let mut best = (f32::MAX, 0usize);
        for k in 0..count {
            let i = (lo + k) % n;
            let d = self.pts[i].distance_squared(p);
            if d < best.0 {
                best = (d, i);
            }
        }
        let s = best.1 as f32 * STEP;
        let lateral = (p - self.point(s)).dot(self.normal(s));
        (s, lateral)
    }
}

/// Resamples a closed polyline to points `step` apart along its length.
fn resample(pts: &[Vec2], step: f32) -> Vec<Vec2> {
    let n = pts.len();
    let mut cumulative = Vec::with_capacity(n + 1);
    let mut total = 0.0f32;
    cumulative.push(0.0);
    for i in 0..n {
        total += pts[i].distance(pts[(i + 1) % n]);
        cumulative.push(total);
    }
    let count = (total / step).round() as usize;
    let step = total / count as f32;
    let mut out = Vec::with_capacity(count);
    let mut seg = 0;
    for k in 0..count {
        let s = k as f32 * step;
        while cumulative[seg + 1] < s {
            seg += 1;
        }
        let len = cumulative[seg + 1] - cumulative[seg];
        let f = if len > 0.0 {
            (s - cumulative[seg]) / len
        } else {
            0.0
        };
        out.push(pts[seg].lerp(pts[(seg + 1) % n], f));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn tracks_fit_the_room_and_locate_round_trips() {
        for seed in 0..6 {
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
            let t = Track::generate(&mut rng);
            assert!(t.length() > 15.0, "seed {seed}: lap {} m", t.length());
            for i in 0..200 {
                let s = i as f32 * t.length() / 200.0;
                for side in [-1.0, 1.0] {
                    let p = t.at(s, side * (t.half_width + 0.3));
                    assert!(
                        p.x > t.room.min.x && p.x < t.room.max.x,
                        "seed {seed} s {s}"
                    );
                    assert!(
                        p.y > t.room.min.y && p.y < t.room.max.y,
                        "seed {seed} s {s}"
                    );
                }
                let (s2, off) = t.locate(t.at(s, 0.3), Some(s + 0.5));
                let ds = (s2 - s).abs().min(t.length() - (s2 - s).abs());
                assert!(
                    ds < 0.05 && (off - 0.3).abs() < 0.02,
                    "seed {seed}: {s}->{s2}, {off}"
                );
            }
        }
    }
}
