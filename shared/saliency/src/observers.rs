//! How well other observers' maps predict one observer's: the saliency benchmarks' "other
//! observers" baseline, the ceiling of any model that sees only the stimulus. With `K`
//! observers of one stimulus, each observer's map is scored against the mean map of `k`
//! others, for every `k` below `K`; the curve rises with `k` towards what infinitely many
//! observers would give, which [`infinite_cc`] estimates.

use crate::{cc, nss};

/// One observer's map of a stimulus and the fixations it was made from.
#[derive(Debug, Clone, Copy)]
pub struct Observed<'a> {
    /// The map, row-major, `width` wide.
    pub map: &'a [f32],
    /// Fixations as (x, y) pixels.
    pub fixations: &'a [(usize, usize)],
}

/// Sums of the scores against the mean of `k` other observers, one entry per `k` from 1.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OthersCurve {
    /// CC summed over (observer, stimulus) pairs, index `k - 1`.
    pub cc: Vec<f64>,
    /// Pairs the CC sums hold.
    pub pairs: usize,
    /// NSS summed over the pairs whose observer has fixations, index `k - 1`.
    pub nss: Vec<f64>,
    /// Pairs the NSS sums hold.
    pub nss_pairs: usize,
}

impl OthersCurve {
    /// Adds one stimulus seen by every observer in `seen` (all maps of one size, `width`
    /// wide). Observer `i`'s `k` others are the `k` after it, cyclically, so every observer
    /// is as often among the others as every other.
    pub fn add(&mut self, seen: &[Observed<'_>], width: usize) {
        let n = seen.len();
        if n < 2 {
            return;
        }
        let len = seen[0].map.len();
        if self.cc.len() < n - 1 {
            self.cc.resize(n - 1, 0.0);
            self.nss.resize(n - 1, 0.0);
        }
        let mut sum = vec![0f32; len];
        let mut mean = vec![0f32; len];
        for (i, me) in seen.iter().enumerate() {
            sum.fill(0.0);
            for k in 1..n {
                let other = &seen[(i + k) % n];
                for (s, v) in sum.iter_mut().zip(other.map) {
                    *s += v;
                }
                let inv = 1.0 / k as f32;
                for (m, s) in mean.iter_mut().zip(&sum) {
                    *m = s * inv;
                }
                self.cc[k - 1] += cc(&mean, me.map);
                if let Some(v) = nss(&mean, width, me.fixations) {
                    self.nss[k - 1] += v;
                }
            }
            self.pairs += 1;
            if !me.fixations.is_empty() {
                self.nss_pairs += 1;
            }
        }
    }

    /// Mean CC against `k` others (1-based), if any pair was added.
    pub fn cc_mean(&self, k: usize) -> Option<f64> {
        let s = self.cc.get(k.checked_sub(1)?)?;
        (self.pairs > 0).then(|| s / self.pairs as f64)
    }

    /// Mean NSS against `k` others (1-based), if any pair with fixations was added.
    pub fn nss_mean(&self, k: usize) -> Option<f64> {
        let s = self.nss.get(k.checked_sub(1)?)?;
        (self.nss_pairs > 0).then(|| s / self.nss_pairs as f64)
    }
}

/// The CC of infinitely many observers' mean map with one observer's, from `c`, the CC
/// measured against the mean of `k` others, by the split-half model: every map is a common
/// part plus independent noise of the same size, so that one other observer correlates `r`
/// with an observer, `k` others `r / sqrt(r + (1 - r) / k)`, and infinitely many `sqrt(r)`.
/// That limit is the best CC any predictor of the common part can reach against one observer.
pub fn infinite_cc(c: f64, k: usize) -> Option<f64> {
    if !(0.0..=1.0).contains(&c) || k == 0 {
        return None;
    }
    let inv = 1.0 / k as f64;
    let b = c * c * (1.0 - inv);
    let r = (b + (b * b + 4.0 * c * c * inv).sqrt()) / 2.0;
    Some(r.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infinite_cc_inverts_the_split_half_model() {
        for r in [0.1f64, 0.3, 0.6, 0.9] {
            for k in [1usize, 3, 7] {
                let c = r / (r + (1.0 - r) / k as f64).sqrt();
                let got = infinite_cc(c, k).expect("in range");
                assert!((got - r.sqrt()).abs() < 1e-9, "r {r} k {k}: {got}");
            }
        }
        assert_eq!(infinite_cc(1.2, 3), None);
        assert_eq!(infinite_cc(0.5, 0), None);
    }

    /// Maps that share a common part and have independent noise: the measured curve rises
    /// with k and follows the split-half model, and its limit is the common part's CC.
    #[test]
    fn the_curve_rises_and_matches_the_model() {
        let (w, h, n) = (64usize, 48usize, 6usize);
        let mut state = 12345u64;
        let mut noise = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) as f32 / (1u64 << 31) as f32) - 0.5
        };
        let common: Vec<f32> = (0..w * h)
            .map(|i| ((i % w) as f32 / 9.0).sin() + ((i / w) as f32 / 7.0).cos())
            .collect();
        let mut curve = OthersCurve::default();
        for _stimulus in 0..4 {
            let maps: Vec<Vec<f32>> = (0..n)
                .map(|_| common.iter().map(|c| c + 3.0 * noise()).collect())
                .collect();
            let fix = [(10usize, 10usize), (30, 20)];
            let seen: Vec<Observed> = maps
                .iter()
                .map(|m| Observed {
                    map: m,
                    fixations: &fix,
                })
                .collect();
            curve.add(&seen, w);
        }
        assert_eq!(curve.pairs, 4 * n);
        let c: Vec<f64> = (1..n).map(|k| curve.cc_mean(k).expect("pairs")).collect();
        assert!(c.windows(2).all(|p| p[1] > p[0]), "{c:?}");
        let from_one = infinite_cc(c[0], 1).expect("in range");
        let from_all = infinite_cc(c[n - 2], n - 1).expect("in range");
        assert!((from_one - from_all).abs() < 0.03, "{from_one} {from_all}");
        let truth: f64 = maps_truth(&common, n, &mut noise);
        assert!(
            (from_all - truth).abs() < 0.05,
            "{from_all} against {truth}"
        );
        assert!(curve.nss_mean(1).is_some());
        assert_eq!(curve.cc_mean(n), None);
    }

    /// The common part's mean CC with single noisy maps.
    fn maps_truth(common: &[f32], n: usize, noise: &mut impl FnMut() -> f32) -> f64 {
        let total: f64 = (0..n)
            .map(|_| {
                let m: Vec<f32> = common.iter().map(|c| c + 3.0 * noise()).collect();
                cc(common, &m)
            })
            .sum();
        total / n as f64
    }
}
