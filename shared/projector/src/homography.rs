//! Plane-to-plane maps: the normalised direct linear transform and RANSAC that turn point
//! matches between the scene view and the car frame into a homography.

use nalgebra::{SMatrix, SVector, SymmetricEigen};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// A 3x3 projective map of pixel coordinates, row-major, `h[8]` not necessarily 1.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Homography(pub [f64; 9]);

impl Homography {
    /// The map that changes nothing.
    pub const IDENTITY: Homography = Homography([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);

    /// Maps a point; `None` where the point goes to infinity (behind the plane).
    pub fn apply(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let h = &self.0;
        let w = h[6] * x + h[7] * y + h[8];
        if w.abs() < 1e-12 || !w.is_finite() {
            return None;
        }
        Some((
            (h[0] * x + h[1] * y + h[2]) / w,
            (h[3] * x + h[4] * y + h[5]) / w,
        ))
    }

    /// The inverse map, `None` for a singular matrix.
    pub fn inverse(&self) -> Option<Homography> {
        let m = SMatrix::<f64, 3, 3>::from_row_slice(&self.0);
        let inv = m.try_inverse()?;
        let mut out = [0.0; 9];
        for (i, v) in out.iter_mut().enumerate() {
            *v = inv[(i / 3, i % 3)];
        }
        Some(Homography(out).normalized())
    }

    /// `self` after `first`: x -> self(first(x)).
    pub fn after(&self, first: &Homography) -> Homography {
        let a = SMatrix::<f64, 3, 3>::from_row_slice(&self.0);
        let b = SMatrix::<f64, 3, 3>::from_row_slice(&first.0);
        let c = a * b;
        let mut out = [0.0; 9];
        for (i, v) in out.iter_mut().enumerate() {
            *v = c[(i / 3, i % 3)];
        }
        Homography(out).normalized()
    }

    /// Scaled so the bottom-right entry is 1 (when it is not near 0), for printing and files.
    pub fn normalized(self) -> Homography {
        let s = self.0[8];
        if s.abs() < 1e-12 {
            return self;
        }
        Homography(self.0.map(|v| v / s))
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }

    /// The map taking four points exactly onto four others; `None` when degenerate.
    pub fn from_four(src: &[(f64, f64); 4], dst: &[(f64, f64); 4]) -> Option<Homography> {
        // h8 = 1: eight linear equations in eight unknowns.
        let mut a = SMatrix::<f64, 8, 8>::zeros();
        let mut b = SVector::<f64, 8>::zeros();
        for i in 0..4 {
            let ((x, y), (u, v)) = (src[i], dst[i]);
            let r = 2 * i;
            a.row_mut(r)
                .copy_from_slice(&[x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y]);
            a.row_mut(r + 1)
                .copy_from_slice(&[0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y]);
            b[r] = u;
            b[r + 1] = v;
        }
        let h = a.lu().solve(&b)?;
        let out = [h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0];
        let hom = Homography(out);
        hom.is_finite().then_some(hom)
    }

    /// Least-squares fit to `n >= 4` matches (normalised DLT, smallest eigenvector of AᵀA).
    pub fn fit(src: &[(f64, f64)], dst: &[(f64, f64)]) -> Option<Homography> {
        if src.len() < 4 || src.len() != dst.len() {
            return None;
        }
        let ns = Normalizer::of(src)?;
        let nd = Normalizer::of(dst)?;
        let mut ata = SMatrix::<f64, 9, 9>::zeros();
        for (&s, &d) in src.iter().zip(dst) {
            let (x, y) = ns.map(s);
            let (u, v) = nd.map(d);
            let r1 =
                SVector::<f64, 9>::from_row_slice(&[-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u]);
            let r2 =
                SVector::<f64, 9>::from_row_slice(&[0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v]);
            ata += r1 * r1.transpose() + r2 * r2.transpose();
        }
        let eig = SymmetricEigen::new(ata);
        let (k, _) = eig
            .eigenvalues
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))?;
        let v = eig.eigenvectors.column(k);
        let mut h = [0.0; 9];
        for (i, x) in h.iter_mut().enumerate() {
            *x = v[i];
        }
        let hn = Homography(h);
        // Undo the normalisation: H = Td⁻¹ · Hn · Ts.
        let out = nd.inverse().after(&hn).after(&ns.matrix());
        out.is_finite().then_some(out)
    }
}

/// Hartley normalisation: centroid to the origin, mean distance √2.
struct Normalizer {
    cx: f64,
    cy: f64,
    s: f64,
}

impl Normalizer {
    fn of(pts: &[(f64, f64)]) -> Option<Self> {
        let n = pts.len() as f64;
        let cx = pts.iter().map(|p| p.0).sum::<f64>() / n;
        let cy = pts.iter().map(|p| p.1).sum::<f64>() / n;
        let d = pts.iter().map(|p| (p.0 - cx).hypot(p.1 - cy)).sum::<f64>() / n;
        (d > 1e-9).then(|| Self {
            cx,
            cy,
            s: std::f64::consts::SQRT_2 / d,
        })
    }

    fn map(&self, p: (f64, f64)) -> (f64, f64) {
        ((p.0 - self.cx) * self.s, (p.1 - self.cy) * self.s)
    }

    fn matrix(&self) -> Homography {
        let s = self.s;
        Homography([s, 0.0, -s * self.cx, 0.0, s, -s * self.cy, 0.0, 0.0, 1.0])
    }

    fn inverse(&self) -> Homography {
        let s = 1.0 / self.s;
        Homography([s, 0.0, self.cx, 0.0, s, self.cy, 0.0, 0.0, 1.0])
    }
}

/// How RANSAC searches.
#[derive(Debug, Clone, Copy)]
pub struct RansacParams {
    /// A match is an inlier when it lands within this many pixels of its partner.
    pub threshold_px: f64,
    /// Most hypotheses tried.
    pub max_iterations: usize,
    /// Wanted probability of having drawn one all-inlier sample.
    pub confidence: f64,
    /// Seed of the sample draws (runs are reproducible).
    pub seed: u64,
}

impl Default for RansacParams {
    fn default() -> Self {
        Self {
            threshold_px: 3.0,
            max_iterations: 600,
            confidence: 0.999,
            seed: 0x5EED,
        }
    }
}

/// A RANSAC fit: the map and which matches agree with it.
#[derive(Debug, Clone)]
pub struct RansacFit {
    /// The map refitted on all inliers.
    pub h: Homography,
    /// Per match, whether it is an inlier.
    pub inliers: Vec<bool>,
    /// Number of inliers.
    pub inlier_count: usize,
    /// Root-mean-square transfer error of the inliers (pixels of `dst`).
    pub rms_px: f64,
}

/// Robust fit of `dst ≈ H(src)`; `None` with fewer than 4 matches or no consistent map.
pub fn ransac(src: &[(f64, f64)], dst: &[(f64, f64)], p: &RansacParams) -> Option<RansacFit> {
    let n = src.len();
    if n < 4 || n != dst.len() {
        return None;
    }
    let mut rng = Pcg64Mcg::seed_from_u64(p.seed);
    let t2 = p.threshold_px * p.threshold_px;
    let mut best: Option<(usize, f64, Homography)> = None;
    let mut needed = p.max_iterations;
    let mut it = 0;
    while it < needed.min(p.max_iterations) {
        it += 1;
        let idx = sample4(&mut rng, n);
        let s = idx.map(|i| src[i]);
        if collinear_any(&s) {
            continue;
        }
        let Some(h) = Homography::from_four(&s, &idx.map(|i| dst[i])) else {
            continue;
        };
        let (count, cost) = score(&h, src, dst, t2);
        if best.as_ref().is_none_or(|b| (count, -cost) > (b.0, -b.1)) {
            best = Some((count, cost, h));
            let w = count as f64 / n as f64;
            let denom = (1.0 - w.powi(4)).max(1e-12).ln();
            if denom < 0.0 {
                needed = ((1.0 - p.confidence).ln() / denom).ceil().max(1.0) as usize;
            }
        }
    }
    let (_, _, mut h) = best?;
    // Refit on the inliers twice: the consensus set grows as the map improves.
    let mut mask = vec![false; n];
    for _ in 0..3 {
        for (i, m) in mask.iter_mut().enumerate() {
            *m = err2(&h, src[i], dst[i]) < t2;
        }
        let (s, d): (Vec<_>, Vec<_>) = (0..n)
            .filter(|&i| mask[i])
            .map(|i| (src[i], dst[i]))
            .unzip();
        h = Homography::fit(&s, &d)?;
    }
    for (i, m) in mask.iter_mut().enumerate() {
        *m = err2(&h, src[i], dst[i]) < t2;
    }
    let count = mask.iter().filter(|&&m| m).count();
    if count < 4 {
        return None;
    }
    let sum: f64 = (0..n)
        .filter(|&i| mask[i])
        .map(|i| err2(&h, src[i], dst[i]))
        .sum();
    Some(RansacFit {
        h,
        inliers: mask,
        inlier_count: count,
        rms_px: (sum / count as f64).sqrt(),
    })
}

fn err2(h: &Homography, s: (f64, f64), d: (f64, f64)) -> f64 {
    match h.apply(s.0, s.1) {
        Some((x, y)) => (x - d.0).powi(2) + (y - d.1).powi(2),
        None => f64::INFINITY,
    }
}

/// Inliers and the truncated squared error (MSAC) over all matches.
fn score(h: &Homography, src: &[(f64, f64)], dst: &[(f64, f64)], t2: f64) -> (usize, f64) {
    let mut count = 0;
    let mut cost = 0.0;
    for (&s, &d) in src.iter().zip(dst) {
        let e = err2(h, s, d);
        if e < t2 {
            count += 1;
            cost += e;
        } else {
            cost += t2;
        }
    }
    (count, cost)
}

fn collinear_any(p: &[(f64, f64); 4]) -> bool {
    let area = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
        ((b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)).abs()
    };
    [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)]
        .iter()
        .any(|&(i, j, k)| area(p[i], p[j], p[k]) < 25.0)
}

/// Four distinct indices below `n` (at least 4), drawn from the seeded generator, so RANSAC
/// draws the same samples on every machine.
fn sample4(rng: &mut Pcg64Mcg, n: usize) -> [usize; 4] {
    let mut out = [0usize; 4];
    let mut k = 0;
    while k < 4 {
        let c = rng.random_range(0..n);
        if !out[..k].contains(&c) {
            out[k] = c;
            k += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth() -> Homography {
        Homography([
            1.8, 0.05, -400.0, -0.03, 1.75, -200.0, 0.0001, -0.00005, 1.0,
        ])
    }

    #[test]
    fn four_points_and_least_squares_recover_the_map() {
        let h = truth();
        let src = [(100.0, 80.0), (700.0, 90.0), (650.0, 420.0), (120.0, 400.0)];
        let dst = src.map(|p| h.apply(p.0, p.1).expect("finite"));
        let h4 = Homography::from_four(&src, &dst).expect("solvable");
        let pts: Vec<(f64, f64)> = (0..50)
            .map(|i| (50.0 + 13.0 * i as f64, 30.0 + (i * 37 % 400) as f64))
            .collect();
        let img: Vec<_> = pts.iter().map(|p| h.apply(p.0, p.1).expect("f")).collect();
        let hf = Homography::fit(&pts, &img).expect("fit");
        for p in &pts {
            let a = h.apply(p.0, p.1).expect("f");
            for g in [h4, hf] {
                let b = g.apply(p.0, p.1).expect("f");
                assert!((a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6);
            }
        }
        let back = hf.inverse().expect("invertible").after(&hf);
        for (x, y) in back.0.iter().zip(Homography::IDENTITY.0) {
            assert!((x - y).abs() < 1e-9);
        }
    }

    #[test]
    fn ransac_ignores_a_third_of_wrong_matches() {
        let h = truth();
        let mut src = Vec::new();
        let mut dst = Vec::new();
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        for i in 0..300 {
            let p = (
                (rng.random_range(0..800usize) + 20) as f64,
                (rng.random_range(0..440usize) + 20) as f64,
            );
            let q = h.apply(p.0, p.1).expect("f");
            src.push(p);
            if i % 3 == 0 {
                dst.push((
                    rng.random_range(0..900usize) as f64,
                    rng.random_range(0..500usize) as f64,
                ));
            } else {
                // Half a pixel of noise.
                let n = |r: &mut Pcg64Mcg| r.random::<f64>() - 0.5;
                dst.push((q.0 + n(&mut rng), q.1 + n(&mut rng)));
            }
        }
        let fit = ransac(&src, &dst, &RansacParams::default()).expect("fits");
        assert!(
            fit.inlier_count >= 195 && fit.inlier_count <= 210,
            "{}",
            fit.inlier_count
        );
        for (i, &m) in fit.inliers.iter().enumerate() {
            if i % 3 != 0 {
                assert!(m, "good match {i} rejected");
            }
        }
        assert!(fit.rms_px < 0.6, "rms {}", fit.rms_px);
        let (a, b) = (
            h.apply(400.0, 240.0).expect("f"),
            fit.h.apply(400.0, 240.0).expect("f"),
        );
        assert!((a.0 - b.0).hypot(a.1 - b.1) < 0.3);
        assert!(ransac(&src[..3], &dst[..3], &RansacParams::default()).is_none());
    }
}
