//! "Nice" tick positions and their labels, so that an axis reads 0, 0.2, 0.4
//! rather than 0.137, 0.274, and no label ever shows float noise such as
//! `0.30000000000000004`.

/// The distance between two ticks, kept as `mantissa x 10^exponent` so tick
/// values can be computed from integers and come out as the nearest double to
/// the decimal a reader expects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Step {
    /// 1, 2 or 5: the only mantissas a reader can add up at a glance.
    pub mantissa: i64,
    /// Power of ten the mantissa is scaled by.
    pub exponent: i32,
}

impl Step {
    /// The step as a plain number, for mapping and comparisons.
    pub fn value(self) -> f64 {
        scaled(self.mantissa, self.exponent)
    }

    /// Tick number `index` (`index * step`), computed so that e.g. `3 * 0.1`
    /// gives the double nearest to 0.3 instead of 0.30000000000000004.
    fn tick(self, index: i64) -> f64 {
        // Adding 0.0 turns a -0.0 into 0.0 so no label reads "-0".
        scaled(index.saturating_mul(self.mantissa), self.exponent) + 0.0
    }
}

/// The ticks of one axis: where they are and what they say. The first and
/// last tick are also the ends of the axis, so every tick has a label.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticks {
    /// Tick positions in data units, ascending, at least two.
    pub values: Vec<f64>,
    /// One label per tick, with the same number of decimals on the axis.
    pub labels: Vec<String>,
}

impl Ticks {
    /// Lower end of the axis.
    pub fn min(&self) -> f64 {
        self.values.first().copied().unwrap_or(0.0)
    }

    /// Upper end of the axis.
    pub fn max(&self) -> f64 {
        self.values.last().copied().unwrap_or(1.0)
    }
}

/// `n x 10^exponent` with exact powers of ten, dividing for negative
/// exponents: an exact integer divided by an exact power of ten is correctly
/// rounded, while multiplying by an inexact 0.1 is not.
fn scaled(n: i64, exponent: i32) -> f64 {
    let n = n as f64;
    if exponent >= 0 {
        n * pow10(exponent)
    } else {
        n / pow10(-exponent)
    }
}

/// 10^k for k >= 0, exact up to 10^22 (the largest power of ten a double
/// holds exactly).
fn pow10(k: i32) -> f64 {
    if k > 22 {
        return 10f64.powi(k);
    }
    let mut p = 1.0;
    for _ in 0..k {
        p *= 10.0;
    }
    p
}

/// Widens an empty or inverted range so that an axis can still be drawn, e.g.
/// for a series whose values are all equal or that has a single point.
pub(crate) fn pad_range(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo && (hi - lo).is_finite() && (hi - lo) > hi.abs().max(lo.abs()) * 1e-12 {
        return (lo, hi);
    }
    let mid = if lo.is_finite() { lo } else { 0.0 };
    let pad = if mid == 0.0 { 1.0 } else { mid.abs() * 0.1 };
    (mid - pad, mid + pad)
}

/// How many ticks an axis should ideally have: enough to read values off,
/// few enough that labels do not crowd.
const TARGET_TICKS: i64 = 5;

/// Picks a 1/2/5 x 10^k step whose ticks cover `lo..=hi` with a tick count
/// closest to five (four to six in practice), and labels them.
pub(crate) fn nice_ticks(lo: f64, hi: f64) -> Ticks {
    let (lo, hi) = pad_range(lo, hi);
    let span = hi - lo;
    let base = if span.is_finite() && span > 0.0 {
        span.log10().floor() as i32
    } else {
        0
    };
    let mut best: Option<(i64, Step, i64, i64)> = None;
    for exponent in (base - 2)..=(base + 1) {
        for mantissa in [1, 2, 5] {
            let step = Step { mantissa, exponent };
            let s = step.value();
            let first = (lo / s).floor();
            let last = (hi / s).ceil();
            if !(first.is_finite() && last.is_finite() && s > 0.0)
                || first.abs() > 1e12
                || last.abs() > 1e12
            {
                continue;
            }
            let (first, last) = (first as i64, last as i64);
            let score = (last - first + 1 - TARGET_TICKS).abs();
            if best.is_none_or(|(b, ..)| score < b) {
                best = Some((score, step, first, last));
            }
        }
    }
    match best {
        Some((_, step, first, last)) => {
            let values: Vec<f64> = (first..=last).map(|i| step.tick(i)).collect();
            let labels = label_ticks(&values, step);
            Ticks { values, labels }
        }
        // Only reached for ranges too extreme for a 1/2/5 step (near the
        // limits of f64): label the two ends and nothing in between.
        None => {
            let values = vec![lo, hi];
            let labels = values.iter().map(|v| format!("{v:.3e}")).collect();
            Ticks { values, labels }
        }
    }
}

/// Labels every tick with as many decimals as the step needs and no more,
/// switching to scientific notation for very large or very small numbers so
/// that labels stay short.
pub(crate) fn label_ticks(values: &[f64], step: Step) -> Vec<String> {
    let largest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let scientific = largest >= 1e6 || step.exponent < -4;
    values
        .iter()
        .map(|&v| format_tick(v, step, scientific))
        .collect()
}

/// Formats one tick value; `scientific` is decided once per axis so that
/// all labels on it look alike.
fn format_tick(v: f64, step: Step, scientific: bool) -> String {
    if v == 0.0 {
        return "0".to_owned();
    }
    if scientific {
        let magnitude = v.abs().log10().floor() as i32;
        let decimals = (magnitude - step.exponent).clamp(0, 15) as usize;
        format!("{v:.decimals$e}")
    } else {
        let decimals = (-step.exponent).clamp(0, 15) as usize;
        format!("{v:.decimals$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_range_ticks_by_fifths() {
        let t = nice_ticks(0.0, 1.0);
        assert_eq!(t.values, vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        assert_eq!(t.labels, ["0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
    }

    #[test]
    fn small_range_ticks_by_two_hundredths() {
        let t = nice_ticks(0.013, 0.087);
        assert_eq!(t.values, vec![0.0, 0.02, 0.04, 0.06, 0.08, 0.1]);
        assert_eq!(t.labels, ["0", "0.02", "0.04", "0.06", "0.08", "0.10"]);
    }

    #[test]
    fn integer_range_ticks_by_five_hundred() {
        let t = nice_ticks(0.0, 1234.0);
        assert_eq!(t.values, vec![0.0, 500.0, 1000.0, 1500.0]);
        assert_eq!(t.labels, ["0", "500", "1000", "1500"]);
    }

    #[test]
    fn ticks_cover_the_data_and_stay_few() {
        for (lo, hi) in [
            (-3.7, 12.1),
            (0.5, 0.51),
            (1e-7, 3e-7),
            (-1e9, 1e9),
            (99.0, 101.0),
            (0.0, 7.0),
        ] {
            let t = nice_ticks(lo, hi);
            assert!(t.min() <= lo && t.max() >= hi, "{lo}..{hi}: {t:?}");
            let n = t.values.len();
            assert!((3..=7).contains(&n), "{lo}..{hi}: {n} ticks {t:?}");
        }
    }

    #[test]
    fn labels_carry_no_float_noise() {
        let step = Step {
            mantissa: 1,
            exponent: -1,
        };
        assert_eq!(label_ticks(&[0.1 + 0.2], step), ["0.3"]);
        let t = nice_ticks(0.1, 0.5);
        assert!(t.labels.contains(&"0.3".to_owned()), "{:?}", t.labels);
        for l in &t.labels {
            assert!(l.len() <= 4, "long label {l}");
        }
    }

    #[test]
    fn negative_zero_reads_zero() {
        let t = nice_ticks(-1.0, 1.0);
        assert!(t.labels.contains(&"0".to_owned()), "{:?}", t.labels);
        assert!(!t.labels.iter().any(|l| l == "-0"), "{:?}", t.labels);
    }

    #[test]
    fn extreme_magnitudes_use_scientific_notation() {
        let big = nice_ticks(0.0, 3e7);
        assert!(big.labels.iter().any(|l| l.contains('e')), "{big:?}");
        let small = nice_ticks(1e-6, 5e-6);
        assert!(small.labels.iter().all(|l| l.len() <= 6), "{small:?}");
    }

    #[test]
    fn equal_values_get_a_padded_range() {
        let t = nice_ticks(0.5, 0.5);
        assert!(t.min() < 0.5 && t.max() > 0.5, "{t:?}");
        let z = nice_ticks(0.0, 0.0);
        assert!(z.min() < 0.0 && z.max() > 0.0, "{z:?}");
    }
}
