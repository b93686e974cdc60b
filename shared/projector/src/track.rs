//! The screen's place in the view over time: registrations arrive at the scene camera's rate,
//! gaze at the tracker's (60 Hz or more), so each gaze sample gets the map interpolated to its
//! own instant. The map is kept as the screen's four corners in scene pixels, which is where
//! smoothing and interpolation are meaningful (an average of homography matrices is not).

use crate::register::screen_quad;
use crate::Homography;
use std::collections::VecDeque;

/// How the track smooths and how far it reaches.
#[derive(Debug, Clone, Copy)]
pub struct TrackParams {
    /// 0 = every registration as measured; towards 1 = heavier smoothing. A constant-velocity
    /// (alpha-beta) filter, so a steadily turning head is followed without lag.
    pub smoothing: f64,
    /// Gaze further than this from every registration gets no map (ns).
    pub max_gap_ns: u64,
    /// A registration this far (scene pixels) from the prediction restarts the filter.
    pub reset_px: f64,
    /// Gaze up to this long after the newest registration is mapped by extrapolating the
    /// screen's motion (the filter's velocity) instead of waiting for the next scene frame
    /// (ns); 0 = wait. About one scene frame saves the projector a frame of latency.
    pub extrapolate_ns: u64,
}

impl Default for TrackParams {
    fn default() -> Self {
        Self {
            smoothing: 0.3,
            max_gap_ns: 120_000_000,
            reset_px: 25.0,
            extrapolate_ns: 40_000_000,
        }
    }
}

type Quad = [(f64, f64); 4];

/// Registrations in time order, smoothed.
#[derive(Debug, Clone)]
pub struct Track {
    params: TrackParams,
    car: (f64, f64),
    points: VecDeque<(u64, Quad)>,
    velocity: [f64; 8],
    fixed: Option<Homography>,
}

impl Track {
    /// An empty track for a `car_w` x `car_h` car frame.
    pub fn new(params: TrackParams, car_w: u32, car_h: u32) -> Self {
        Self {
            params,
            car: (car_w as f64, car_h as f64),
            points: VecDeque::new(),
            velocity: [0.0; 8],
            fixed: None,
        }
    }

    /// A track that always answers `scene_to_car` (a calibrated, unmoving screen).
    pub fn fixed(scene_to_car: Homography) -> Self {
        let mut t = Self::new(TrackParams::default(), 1, 1);
        t.fixed = Some(scene_to_car);
        t
    }

    /// Adds the registration of the scene frame taken at `t_ns`; returns the smoothed map.
    pub fn update(&mut self, t_ns: u64, scene_to_car: &Homography) -> Option<Homography> {
        if let Some(f) = self.fixed {
            return Some(f);
        }
        let meas = screen_quad(&scene_to_car.inverse()?, self.car.0, self.car.1)?;
        let quad = match self.points.back() {
            Some(&(t0, last)) if t_ns > t0 && t_ns - t0 <= self.params.max_gap_ns => {
                self.filter(t0, &last, t_ns, &meas)
            }
            _ => {
                self.velocity = [0.0; 8];
                meas
            }
        };
        if self.points.back().is_some_and(|&(t0, _)| t_ns <= t0) {
            // Out of order or repeated: keep the timeline sorted, drop the stale one.
            return self.to_map(&quad);
        }
        self.points.push_back((t_ns, quad));
        while self.points.len() > 64 {
            self.points.pop_front();
        }
        self.to_map(&quad)
    }

    fn filter(&mut self, t0: u64, last: &Quad, t: u64, meas: &Quad) -> Quad {
        let dt = (t - t0) as f64 * 1e-9;
        let alpha = (1.0 - self.params.smoothing).clamp(0.05, 1.0);
        let beta = alpha * alpha / (2.0 - alpha);
        let mut out = *meas;
        let mut worst: f64 = 0.0;
        let mut pred = [0.0; 8];
        for (k, pk) in pred.iter_mut().enumerate() {
            *pk = coord(last, k) + self.velocity[k] * dt;
            worst = worst.max((coord(meas, k) - *pk).abs());
        }
        if worst > self.params.reset_px {
            self.velocity = [0.0; 8];
            return *meas;
        }
        for (k, (&pk, vk)) in pred.iter().zip(self.velocity.iter_mut()).enumerate() {
            let r = coord(meas, k) - pk;
            set(&mut out, k, pk + alpha * r);
            *vk += beta * r / dt.max(1e-3);
        }
        out
    }

    fn to_map(&self, quad: &Quad) -> Option<Homography> {
        let (w, h) = self.car;
        Homography::from_four(quad, &[(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)])
    }

    /// Forgets everything (after a scene cut or a lost screen).
    pub fn reset(&mut self) {
        self.points.clear();
        self.velocity = [0.0; 8];
    }

    /// The latest smoothed map and its time, a prior for the next registration.
    pub fn latest(&self) -> Option<(u64, Homography)> {
        if let Some(f) = self.fixed {
            return Some((u64::MAX, f));
        }
        let &(t, q) = self.points.back()?;
        Some((t, self.to_map(&q)?))
    }

    /// Time of the newest registration (`u64::MAX` for a fixed map).
    pub fn newest_ns(&self) -> Option<u64> {
        if self.fixed.is_some() {
            return Some(u64::MAX);
        }
        self.points.back().map(|p| p.0)
    }

    /// How long after the newest registration gaze may be mapped (see
    /// [`TrackParams::extrapolate_ns`]).
    pub fn reach_ns(&self) -> u64 {
        self.params.extrapolate_ns
    }

    /// The map at `t_ns`: interpolated between the registrations around it, extrapolated
    /// from the newest one with the screen's velocity up to `extrapolate_ns` after it, held
    /// from the nearest one within half the gap limit, `None` otherwise.
    pub fn at(&self, t_ns: u64) -> Option<Homography> {
        if let Some(f) = self.fixed {
            return Some(f);
        }
        let i = self.points.partition_point(|p| p.0 <= t_ns);
        let before = i.checked_sub(1).map(|k| self.points[k]);
        let after = self.points.get(i).copied();
        let quad = match (before, after) {
            (Some((ta, qa)), None) if t_ns - ta <= self.params.extrapolate_ns => {
                let dt = (t_ns - ta) as f64 * 1e-9;
                let mut q = qa;
                for (k, v) in self.velocity.iter().enumerate() {
                    set(&mut q, k, coord(&qa, k) + v * dt);
                }
                q
            }
            (Some((ta, qa)), Some((tb, qb))) if tb - ta <= self.params.max_gap_ns => {
                let f = (t_ns - ta) as f64 / (tb - ta) as f64;
                let mut q = qa;
                for k in 0..8 {
                    set(
                        &mut q,
                        k,
                        coord(&qa, k) + f * (coord(&qb, k) - coord(&qa, k)),
                    );
                }
                q
            }
            _ => {
                let half = self.params.max_gap_ns / 2;
                let near = |p: Option<(u64, Quad)>| p.filter(|(t, _)| t.abs_diff(t_ns) <= half);
                match (near(before), near(after)) {
                    (Some(a), Some(b)) if b.0 - t_ns < t_ns - a.0 => b.1,
                    (Some(a), _) => a.1,
                    (None, Some(b)) => b.1,
                    (None, None) => return None,
                }
            }
        };
        self.to_map(&quad)
    }
}

fn coord(q: &Quad, k: usize) -> f64 {
    if k.is_multiple_of(2) {
        q[k / 2].0
    } else {
        q[k / 2].1
    }
}

fn set(q: &mut Quad, k: usize, v: f64) {
    if k.is_multiple_of(2) {
        q[k / 2].0 = v;
    } else {
        q[k / 2].1 = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scene-to-car map of a screen at scale `s` shifted by `dx`.
    fn map(s: f64, dx: f64) -> Homography {
        Homography([
            1.0 / s,
            0.0,
            -dx / s,
            0.0,
            1.0 / s,
            -100.0 / s,
            0.0,
            0.0,
            1.0,
        ])
    }

    #[test]
    fn interpolates_between_registrations_and_refuses_far_gaps() {
        let params = TrackParams {
            smoothing: 0.0,
            ..TrackParams::default()
        };
        let mut t = Track::new(params, 848, 480);
        t.update(0, &map(0.5, 200.0));
        t.update(33_000_000, &map(0.5, 210.0));
        // Halfway: the screen is 5 px further right, so scene x = 205 + 0.5 * u.
        let h = t.at(16_500_000).expect("covered");
        let (u, _) = h.apply(205.0 + 0.5 * 400.0, 300.0).expect("finite");
        assert!((u - 400.0).abs() < 1e-6, "{u}");
        // Held within half the gap limit after the last one, nothing beyond.
        assert!(t.at(33_000_000 + 50_000_000).is_some());
        assert!(t.at(33_000_000 + 70_000_000).is_none());
        // A gap wider than the limit is not bridged.
        t.update(400_000_000, &map(0.5, 300.0));
        assert!(t.at(200_000_000).is_none());
    }

    #[test]
    fn steady_motion_is_extrapolated_past_the_newest_registration() {
        let params = TrackParams {
            smoothing: 0.3,
            ..TrackParams::default()
        };
        let mut t = Track::new(params, 848, 480);
        let period = 33_333_333u64;
        for k in 0..30u64 {
            t.update(k * period, &map(0.5, 200.0 + 3.0 * k as f64));
        }
        // 20 ms after the last registration the screen has moved on by 1.8 px.
        let last = 29 * period;
        let h = t.at(last + 20_000_000).expect("extrapolated");
        let (x, _) = h.inverse().expect("inv").apply(0.0, 0.0).expect("f");
        let truth = 200.0 + 3.0 * 29.0 + 3.0 * 0.6;
        assert!((x - truth).abs() < 0.3, "{x} vs {truth}");
        // With no reach the map is held instead (the old behaviour): 1.8 px behind.
        let mut held = Track::new(
            TrackParams {
                extrapolate_ns: 0,
                ..params
            },
            848,
            480,
        );
        for k in 0..30u64 {
            held.update(k * period, &map(0.5, 200.0 + 3.0 * k as f64));
        }
        let h = held.at(last + 20_000_000).expect("held");
        let (x, _) = h.inverse().expect("inv").apply(0.0, 0.0).expect("f");
        assert!((x - (truth - 1.8)).abs() < 0.3, "{x}");
    }

    #[test]
    fn smoothing_damps_jitter_but_follows_steady_motion() {
        let params = TrackParams {
            smoothing: 0.5,
            ..TrackParams::default()
        };
        let mut t = Track::new(params, 848, 480);
        let period = 33_333_333u64;
        let mut errs = Vec::new();
        for k in 0..60u64 {
            // 3 px per frame of steady motion plus +-1.5 px of alternating jitter.
            let truth = 200.0 + 3.0 * k as f64;
            let jitter = if k.is_multiple_of(2) { 1.5 } else { -1.5 };
            let h = t
                .update(k * period, &map(0.5, truth + jitter))
                .expect("map");
            let (x, _) = h.inverse().expect("inv").apply(0.0, 0.0).expect("f");
            if k > 20 {
                errs.push((x - truth).abs());
            }
        }
        let mean = errs.iter().sum::<f64>() / errs.len() as f64;
        assert!(
            mean < 1.2,
            "smoothed error {mean} should be below the 1.5 px jitter"
        );
        let fixed = Track::fixed(map(0.5, 0.0));
        assert_eq!(fixed.at(12345), Some(map(0.5, 0.0)));
    }
}
