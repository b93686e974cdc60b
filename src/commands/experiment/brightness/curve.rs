//! How long the cells train: one run of the 3-channel baseline without Mosaic per regime, for
//! the scale's maximum of epochs and with a seed no cell uses, scored after every epoch on the
//! validation drives (never the test drives); the cells then train for the first epoch at
//! which that curve, smoothed over three epochs, comes within [`TOLERANCE`] of its best. The
//! curve and the choice are kept in `curve-REGIME.json` and shown in the results.

use super::scale::{Epochs, Regime, YOLOV7_NO_MOSAIC};
use super::Plan;
use anyhow::{Context, Result};
use gazeflow_learn::detector_report::Report;
use serde::{Deserialize, Serialize};

/// How close (mAP@.5:.95, absolute) to the curve's best smoothed value the chosen epoch is.
pub const TOLERANCE: f64 = 0.01;

/// Epochs the trailing mean smooths over.
const SMOOTH: usize = 3;

/// One regime's curve and the epochs chosen from it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Curve {
    /// The regime.
    pub regime: String,
    /// The run's training seed.
    pub seed: u64,
    /// Epochs it trained (its cosine's length).
    pub max_epochs: usize,
    /// Validation mAP@.5:.95 after each epoch (1-based: the first value is epoch 1).
    pub map50_95: Vec<f64>,
    /// Validation mAP@.5 after each epoch.
    pub map50: Vec<f64>,
    /// The epochs every cell of the regime trains.
    pub chosen: usize,
    /// The rule, in words.
    pub rule: String,
}

/// The first epoch (1-based) whose trailing mean over [`SMOOTH`] epochs is within
/// [`TOLERANCE`] of the best trailing mean; none for an empty curve.
pub fn choose(map: &[f64]) -> Option<usize> {
    let smooth: Vec<f64> = (0..map.len())
        .map(|i| {
            let lo = (i + 1).saturating_sub(SMOOTH);
            map[lo..=i].iter().sum::<f64>() / (i + 1 - lo) as f64
        })
        .collect();
    let best = smooth.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    smooth
        .iter()
        .position(|&m| m >= best - TOLERANCE)
        .map(|i| i + 1)
}

/// Whether `regime`'s epochs are known without a run: a fixed number, or a curve already made.
pub fn done(plan: &Plan, regime: Regime) -> bool {
    matches!(plan.scale.epochs, Epochs::Fixed(_)) || file(plan, regime).exists()
}

fn file(plan: &Plan, regime: Regime) -> std::path::PathBuf {
    plan.out.join(format!("curve-{}.json", regime.name()))
}

/// The epochs of `regime`'s cells: the scale's fixed number, or the curve's choice (running
/// or finishing the curve first when it is not there yet).
pub fn epochs(plan: &Plan, regime: Regime) -> Result<(usize, Option<Curve>)> {
    let (max, seed) = match plan.scale.epochs {
        Epochs::Fixed(n) => return Ok((n, None)),
        Epochs::Curve { max, seed } => (max, seed),
    };
    let file = file(plan, regime);
    if let Ok(text) = std::fs::read_to_string(&file) {
        let curve: Curve = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a curve", file.display()))?;
        return Ok((curve.chosen, Some(curve)));
    }
    tracing::info!(
        "== curve ({} regime): {} for {max} epochs, seed {seed}, scored on the validation drives",
        regime.name(),
        YOLOV7_NO_MOSAIC.name
    );
    let mut t = super::cell::train_args(plan, regime, &YOLOV7_NO_MOSAIC, seed, max);
    t.train.out = plan
        .out
        .join("runs")
        .join(format!("curve-{}", regime.name()));
    t.train.resume = gazeflow_learn::run::RunFolder::new(&t.train.out).can_resume();
    crate::commands::detector::train::main(&t)?;
    let report = Report::load(&t.train.out)
        .with_context(|| format!("no report in {}", t.train.out.display()))?;
    let map50_95: Vec<f64> = report.epochs.iter().map(|e| e.val.map50_95).collect();
    let chosen = choose(&map50_95).context("the curve run has no epochs")?;
    let curve = Curve {
        regime: regime.name().into(),
        seed,
        max_epochs: max,
        map50: report.epochs.iter().map(|e| e.val.map50).collect(),
        map50_95,
        chosen,
        rule: format!(
            "the first epoch whose {SMOOTH}-epoch trailing mean of validation mAP@.5:.95 is within {TOLERANCE} of the curve's best"
        ),
    };
    super::super::write_json(&file, &curve)?;
    tracing::info!(
        "   {} regime: {chosen} epochs a cell ({})",
        regime.name(),
        file.display()
    );
    Ok((chosen, Some(curve)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plateau_is_where_the_smoothed_curve_nears_its_best() {
        // Rises, then flattens at 0.50 from epoch 6.
        let c = [0.1, 0.2, 0.3, 0.4, 0.45, 0.5, 0.5, 0.5, 0.5, 0.5];
        // Trailing means: ..., e7 0.4833, e8 0.5: within 0.01 of 0.5 first at epoch 8.
        assert_eq!(choose(&c), Some(8));
        // A curve still rising at its end chooses its last epoch.
        let rising: Vec<f64> = (0..10).map(|i| f64::from(i) * 0.05).collect();
        assert_eq!(choose(&rising), Some(10));
        // Noise around a plateau does not push the choice to the single best epoch.
        let noisy = [0.3, 0.45, 0.50, 0.50, 0.51, 0.50, 0.52, 0.49];
        assert_eq!(choose(&noisy), Some(5));
        assert_eq!(choose(&[]), None);
    }
}
