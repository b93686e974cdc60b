//! How close a predicted attention map is to a recorded one, by the MIT saliency benchmark's
//! definitions (Bylinskii et al., "What do different evaluation metrics tell us about saliency
//! models?"): KLD, CC, NSS and SIM. Plain `f32` maps, no model crates, so training, the CLI and
//! anyone's scripts compute the same numbers.

pub mod observers;
mod resample;
pub use resample::resize_plane;

/// Small constant of the KLD definition.
pub const EPS: f64 = 2.2e-16;

/// A row-major single-channel map.
#[derive(Debug, Clone, Copy)]
pub struct Map<'a> {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height` values.
    pub values: &'a [f32],
}

/// The four metrics for one pair of maps; `nss` needs fixations.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Scores {
    /// Kullback-Leibler divergence of the prediction from the recording (lower is better).
    pub kld: f64,
    /// Pearson correlation (higher is better, 1 = identical up to scale).
    pub cc: f64,
    /// Normalised scanpath saliency at the fixations (higher is better).
    pub nss: Option<f64>,
    /// Histogram intersection (higher is better, 1 = identical distributions).
    pub sim: f64,
}

/// Why the metrics cannot be computed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MetricError {
    /// A map's value count does not match its size.
    Size,
}

impl std::fmt::Display for MetricError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "map has the wrong number of values for its size")
    }
}

impl std::error::Error for MetricError {}

fn check(m: &Map) -> Result<(), MetricError> {
    if m.values.len() != m.width * m.height || m.values.is_empty() {
        return Err(MetricError::Size);
    }
    Ok(())
}

/// Resamples `m` to `w` x `h` (area when shrinking, bilinear when growing), as the benchmark
/// resizes predictions to the recording's size first.
pub fn resize(m: &Map, w: usize, h: usize) -> Vec<f32> {
    resize_plane(m.values, m.width, m.height, w, h)
}

fn mean_std(v: &[f32], sample: bool) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().map(|&x| x as f64).sum::<f64>() / n;
    let ss = v.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>();
    let d = if sample { (n - 1.0).max(1.0) } else { n };
    (mean, (ss / d).sqrt())
}

/// KL divergence of the prediction `p` from the recording `q`, both sum-normalised.
pub fn kld(p: &[f32], q: &[f32]) -> f64 {
    let sp = p.iter().map(|&x| x as f64).sum::<f64>();
    let sq = q.iter().map(|&x| x as f64).sum::<f64>();
    p.iter()
        .zip(q)
        .map(|(&a, &b)| {
            let (pa, qb) = (a as f64 / (sp + EPS), b as f64 / (sq + EPS));
            qb * (EPS + qb / (pa + EPS)).ln()
        })
        .sum()
}

/// Pearson correlation of the two maps (0 when either is constant).
pub fn cc(p: &[f32], q: &[f32]) -> f64 {
    let (mp, sp) = mean_std(p, false);
    let (mq, sq) = mean_std(q, false);
    if sp == 0.0 || sq == 0.0 {
        return 0.0;
    }
    let n = p.len() as f64;
    p.iter()
        .zip(q)
        .map(|(&a, &b)| (a as f64 - mp) / sp * ((b as f64 - mq) / sq))
        .sum::<f64>()
        / n
}

/// Mean of the z-scored prediction (standard deviation with N-1) at fixation pixels; `None`
/// without fixations or for a constant prediction.
pub fn nss(p: &[f32], width: usize, fixations: &[(usize, usize)]) -> Option<f64> {
    let (m, s) = mean_std(p, true);
    if fixations.is_empty() || s == 0.0 {
        return None;
    }
    let mut sum = 0.0;
    let mut n = 0;
    for &(x, y) in fixations {
        if let Some(&v) = p.get(y * width + x).filter(|_| x < width) {
            sum += (v as f64 - m) / s;
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// Histogram intersection after min-max, then sum normalisation of each map.
pub fn sim(p: &[f32], q: &[f32]) -> f64 {
    let norm = |v: &[f32]| -> Vec<f64> {
        let (lo, hi) = v
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let r = (hi - lo) as f64;
        let mm: Vec<f64> = v
            .iter()
            .map(|&x| if r > 0.0 { (x - lo) as f64 / r } else { 0.0 })
            .collect();
        let s: f64 = mm.iter().sum();
        mm.iter()
            .map(|&x| if s > 0.0 { x / s } else { 0.0 })
            .collect()
    };
    let (a, b) = (norm(p), norm(q));
    a.iter().zip(&b).map(|(x, y)| x.min(*y)).sum()
}

/// All four metrics: the prediction is resized to the recording's size first.
pub fn scores(pred: &Map, gt: &Map, fixations: &[(usize, usize)]) -> Result<Scores, MetricError> {
    check(pred)?;
    check(gt)?;
    let p = resize(pred, gt.width, gt.height);
    Ok(Scores {
        kld: kld(&p, gt.values),
        cc: cc(&p, gt.values),
        nss: nss(&p, gt.width, fixations),
        sim: sim(&p, gt.values),
    })
}

/// The fixation pixels of a binary fixation map (any value above 0).
pub fn fixations_of(m: &Map) -> Vec<(usize, usize)> {
    m.values
        .iter()
        .enumerate()
        .filter(|(_, &v)| v > 0.0)
        .map(|(i, _)| (i % m.width, i / m.width))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(w: usize, h: usize, v: &[f32]) -> Map<'_> {
        Map {
            width: w,
            height: h,
            values: v,
        }
    }

    #[test]
    fn identical_maps() {
        let v = [0.0, 1.0, 2.0, 5.0, 1.0, 0.0];
        let s = scores(&map(3, 2, &v), &map(3, 2, &v), &[(0, 1)]).expect("ok");
        assert!(s.kld.abs() < 1e-9);
        assert!((s.cc - 1.0).abs() < 1e-12);
        assert!((s.sim - 1.0).abs() < 1e-12);
        // z of 5 with mean 1.5 and sample std sqrt(17.5/5) = 1.8708.
        let z = (5.0 - 1.5) / (17.5f64 / 5.0).sqrt();
        assert!((s.nss.expect("fixations") - z).abs() < 1e-9);
    }

    #[test]
    fn disjoint_maps() {
        let p = [1.0, 0.0, 0.0, 0.0];
        let q = [0.0, 0.0, 0.0, 1.0];
        let s = scores(&map(2, 2, &p), &map(2, 2, &q), &[(1, 1)]).expect("ok");
        assert_eq!(s.sim, 0.0);
        // CC of two one-hot maps at different pixels: -1/3.
        assert!((s.cc + 1.0 / 3.0).abs() < 1e-12);
        // KLD: ln(eps + 1/eps) for the one pixel where q is 1.
        assert!((s.kld - (EPS + 1.0 / EPS).ln()).abs() < 1e-6);
        // NSS at q's fixation where p is 0: (0 - 0.25) / 0.5.
        assert!((s.nss.expect("nss") + 0.5).abs() < 1e-12);
    }

    #[test]
    fn uniform_maps() {
        let u = [0.5f32; 6];
        let q = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let s = scores(&map(3, 2, &u), &map(3, 2, &q), &[(1, 0)]).expect("ok");
        assert_eq!(s.cc, 0.0, "a constant prediction does not correlate");
        assert_eq!(s.nss, None, "nor has a z-score");
        // Uniform P = 1/6 against one-hot Q: KLD = ln 6.
        assert!((s.kld - 6f64.ln()).abs() < 1e-9);
        // Min-max of a constant map is all 0: nothing in common.
        assert_eq!(s.sim, 0.0);
        assert!(scores(&map(3, 3, &u), &map(3, 2, &q), &[]).is_err());
    }

    #[test]
    fn prediction_is_resized_to_the_recording() {
        let p = [1.0f32; 16];
        let r = resize(&map(4, 4, &p), 2, 2);
        assert_eq!(r, vec![1.0; 4]);
        let fx = fixations_of(&map(3, 2, &[0.0, 0.0, 1.0, 0.0, 1.0, 0.0]));
        assert_eq!(fx, vec![(2, 0), (1, 1)]);
    }
}
