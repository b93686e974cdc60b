//! A policy run's `report.json` and `curves.png`: the set-up, every epoch's training loss,
//! held-out error per output and learning rate, the best epoch, and the mean held-out error of
//! the last epochs (the paper's measure).

use crate::curves::{epoch_chart, epoch_series, Curves};
use crate::policy_data::PolicyRecordingStats;
pub use crate::report::Recipe;
use gazeflow_plot::Chart;
use gazeflow_policy::train::Validation;
use serde::{Deserialize, Serialize};

/// How the run was set up.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Setup {
    /// Model preset.
    pub preset: String,
    /// Marks (recorded, predicted, none).
    pub marks: String,
    /// The attention model and its hash, for predicted marks.
    pub attention_model: Option<(String, String)>,
    /// Fraction of the training examples used.
    pub budget: f64,
    /// Training examples used.
    pub examples: usize,
    /// Training examples available before the budget cut.
    pub available: usize,
    /// Epochs, batch, learning rate, seed, sampling, size, device.
    #[serde(flatten)]
    pub recipe: Recipe,
    /// Training recordings.
    pub train: Vec<PolicyRecordingStats>,
    /// Held-out recordings.
    pub val: Vec<PolicyRecordingStats>,
}

/// One epoch (its number beside it: `crate::report::Epoch`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EpochRow {
    /// Mean training loss (MSE in training units, augmented examples).
    pub loss: f64,
    /// Learning rate at the epoch's end.
    pub lr: f64,
    /// Held-out error.
    pub val: Validation,
    /// Training examples per second.
    pub examples_per_s: f64,
}

/// The whole report: the set-up and the epochs (`crate::report`).
pub type Report = crate::report::Report<Setup, EpochRow>;

/// The paper's measure, read from a policy run's report.
pub trait LastEpochs {
    /// Mean and population standard deviation (the spread of these epochs themselves) of the
    /// held-out MSE over the last `k` epochs.
    fn last_epochs_mse(&self, k: usize) -> Option<(f64, f64)>;
}

impl LastEpochs for Report {
    fn last_epochs_mse(&self, k: usize) -> Option<(f64, f64)> {
        let tail: Vec<f64> = self
            .epochs
            .iter()
            .rev()
            .take(k.max(1))
            .map(|e| e.val.mse)
            .collect();
        if tail.is_empty() {
            return None;
        }
        let n = tail.len() as f64;
        let mean = tail.iter().sum::<f64>() / n;
        let sd = (tail.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        Some((mean, sd))
    }
}

impl Curves for Report {
    fn charts(&self) -> Vec<Chart> {
        let series = |name: &str, f: &dyn Fn(&EpochRow) -> f64| epoch_series(&self.epochs, name, f);
        let chart = epoch_chart;
        vec![
            chart(
                "MSE (training units)",
                "MSE",
                vec![
                    series("training", &|e| e.loss),
                    series("held out", &|e| e.val.mse),
                ],
            ),
            chart(
                "Held-out error per output",
                "MSE",
                vec![
                    series("steering (rad²)", &|e| e.val.steering_mse),
                    series("speed ((m/s)²)", &|e| e.val.speed_mse),
                ],
            ),
            chart("Learning rate", "lr", vec![series("lr", &|e| e.lr)]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_report_reads_and_writes_back_the_same_json() {
        let (file, back) = crate::report::shipped::<Report>("policy-small.report.json");
        assert_eq!(file, back);
    }
}
