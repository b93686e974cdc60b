//! Summaries of repeated measurements (one value per seed) with Student-t 95 % intervals, and
//! paired differences: the one place the experiments say what "mean ± interval" means.
//!
//! - [`Summary::of`]: mean, sample standard deviation (n − 1: the seeds are a sample of the
//!   seeds one could have drawn) and the two-sided 95 % t interval of the mean.
//! - [`paired`]: the same of `a[i] − b[i]`, for cells that share a seed (same data subset,
//!   order and augmentation), which removes the seed-to-seed spread the two arms share.
//! - [`quantile`]: the p50/p99 of timings (benchmarks, a node's stats line), by nearest rank.
//!
//! ```
//! let s = gazeflow_stats::Summary::of(&[0.40, 0.42, 0.44]).expect("three values");
//! assert!((s.mean - 0.42).abs() < 1e-12);
//! let [lo, hi] = s.ci95.expect("n > 1");
//! assert!(lo < 0.42 && hi > 0.42);
//! ```

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Mean, spread and 95 % interval of a handful of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1; 0 for one value).
    pub std: f64,
    /// Values.
    pub n: usize,
    /// Two-sided 95 % Student-t interval of the mean; none for a single value.
    #[serde(default)]
    pub ci95: Option<[f64; 2]>,
}

impl Summary {
    /// The summary of `v`; none when it is empty or holds a non-finite value.
    pub fn of(v: &[f64]) -> Option<Self> {
        if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let ci95 = (n > 1).then(|| {
            let half = t975(n - 1) * std / (n as f64).sqrt();
            [mean - half, mean + half]
        });
        Some(Self { mean, std, n, ci95 })
    }

    /// Half the interval's width (0 without one): the error bar of a figure.
    pub fn half_width(&self) -> f64 {
        self.ci95.map_or(0.0, |[lo, hi]| (hi - lo) / 2.0)
    }

    /// Whether the interval lies wholly above (1), wholly below (−1) or across (0) zero.
    pub fn sign(&self) -> i8 {
        match self.ci95 {
            Some([lo, _]) if lo > 0.0 => 1,
            Some([_, hi]) if hi < 0.0 => -1,
            _ => 0,
        }
    }

    /// `mean [lo, hi]` with `digits` decimals, or `mean (n=1)` without an interval.
    pub fn text(&self, digits: usize) -> String {
        match self.ci95 {
            Some([lo, hi]) => format!("{:.digits$} [{lo:.digits$}, {hi:.digits$}]", self.mean),
            None => format!("{:.digits$} (n=1)", self.mean),
        }
    }
}

/// The summary of the differences `a[i] − b[i]` of paired values; none when the lengths differ
/// or there are none.
pub fn paired(a: &[f64], b: &[f64]) -> Option<Summary> {
    if a.len() != b.len() {
        return None;
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    Summary::of(&d)
}

/// The `q` quantile (0..1) of values sorted ascending, by nearest rank on `(n − 1) q`: the
/// p50 and p99 of the benchmarks and of a node's timing line; 0 for no values.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// The `q` quantile of values in any order (see [`quantile_sorted`]).
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    quantile_sorted(&v, q)
}

/// The 97.5 % quantile of Student's t with `df` degrees of freedom (the half-width factor of a
/// two-sided 95 % interval).
pub fn t975(df: usize) -> f64 {
    match StudentsT::new(0.0, 1.0, df.max(1) as f64) {
        Ok(t) => t.inverse_cdf(0.975),
        // Only a non-positive df is refused, and df is at least 1 here.
        Err(_) => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_the_tables() {
        // Fisher and Yates' table: 12.706, 4.303, 2.776, 2.262; the normal's 1.960.
        for (df, q) in [
            (1, 12.706),
            (2, 4.303),
            (4, 2.776),
            (9, 2.262),
            (100_000, 1.960),
        ] {
            assert!((t975(df) - q).abs() < 1e-3, "df {df}: {}", t975(df));
        }
    }

    #[test]
    fn a_summary_has_the_sample_spread_and_a_t_interval() {
        let s = Summary::of(&[0.2, 0.4, 0.6]).expect("summary");
        assert!((s.mean - 0.4).abs() < 1e-12 && (s.std - 0.2).abs() < 1e-12 && s.n == 3);
        let [lo, hi] = s.ci95.expect("interval");
        let half = 4.303 * 0.2 / 3f64.sqrt();
        assert!((lo - (0.4 - half)).abs() < 1e-3 && (hi - (0.4 + half)).abs() < 1e-3);
        // Three seeds put the t factor at 4.3: this interval crosses zero, a tighter one not.
        assert_eq!(s.sign(), 0);
        assert_eq!(Summary::of(&[0.40, 0.41, 0.42]).map(|s| s.sign()), Some(1));
        assert_eq!(
            Summary::of(&[-0.40, -0.41, -0.42]).map(|s| s.sign()),
            Some(-1)
        );
        let one = Summary::of(&[0.5]).expect("one");
        assert_eq!((one.std, one.ci95, one.half_width()), (0.0, None, 0.0));
        assert!(Summary::of(&[]).is_none() && Summary::of(&[1.0, f64::NAN]).is_none());
    }

    #[test]
    fn quantiles_are_nearest_ranks() {
        let v: Vec<f64> = (1..=101).map(f64::from).collect();
        assert_eq!(
            (quantile_sorted(&v, 0.5), quantile_sorted(&v, 0.99)),
            (51.0, 100.0)
        );
        assert_eq!(quantile(&[3.0, 1.0, 2.0], 0.0), 1.0);
        assert_eq!(quantile(&[3.0, 1.0, 2.0], 1.0), 3.0);
        assert_eq!(quantile(&[3.0, 1.0, 2.0], 7.0), 3.0);
        assert_eq!(quantile(&[], 0.5), 0.0);
    }

    #[test]
    fn pairing_removes_the_shared_spread() {
        // Two arms that move together over the seeds and differ by 0.01 each time.
        let a = [0.30, 0.50, 0.40, 0.60, 0.35];
        let b: Vec<f64> = a.iter().map(|x| x - 0.01).collect();
        let d = paired(&a, &b).expect("paired");
        assert!(
            (d.mean - 0.01).abs() < 1e-12 && d.std < 1e-12 && d.sign() == 1,
            "{d:?}"
        );
        let unpaired = Summary::of(&a).expect("a").half_width();
        assert!(unpaired > 0.1 && d.half_width() < 1e-9);
        assert!(paired(&a, &b[..4]).is_none());
        let across = paired(&[0.1, 0.3], &[0.2, 0.1]).expect("two");
        assert_eq!(across.sign(), 0);
        assert!(across.text(2).starts_with("0.05 ["), "{}", across.text(2));
    }
}
