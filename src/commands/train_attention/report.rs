//! The training report: what was trained on what, every epoch's losses and validation scores,
//! the held-out comparison with the baselines (`report.json`), and the curves (`curves.png`).

use super::data::Source;
use crate::cli::TrainAttentionArgs;
use gazeflow_attention::train::{EpochReport, Validation};
use gazeflow_attention::ModelConfig;
use gazeflow_learn::curves::{epoch_chart, epoch_series, Curves};
use gazeflow_learn::report::EpochLog;
use gazeflow_plot::{Chart, Series};
use std::path::Path;

/// The baselines on the held-out examples.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct HeldOut {
    /// The mean training map.
    pub centre_bias: Validation,
    /// The map recorded one frame before.
    pub previous_map: Validation,
}

/// `report.json`.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Report {
    /// The command line that made the run.
    pub command: String,
    /// The model trained.
    pub config: Option<ModelConfig>,
    /// Recordings and their shares.
    pub sources: Vec<Source>,
    /// The epochs (best: the highest validation CC, the `best.bpk` checkpoint).
    #[serde(flatten)]
    pub log: EpochLog<EpochReport>,
    /// Baselines on the held-out examples.
    pub baselines: Option<HeldOut>,
    /// The best checkpoint on the held-out examples.
    pub held_out_model: Option<Validation>,
}

impl std::ops::Deref for Report {
    type Target = EpochLog<EpochReport>;
    fn deref(&self) -> &Self::Target {
        &self.log
    }
}

impl std::ops::DerefMut for Report {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.log
    }
}

impl Report {
    /// Reads `DIR/report.json`.
    pub fn load(dir: &Path) -> Option<Self> {
        gazeflow_learn::report::load(dir)
    }

    /// Records the run's inputs.
    pub fn set_up(&mut self, args: &TrainAttentionArgs, sources: &[Source], cfg: &ModelConfig) {
        if self.command.is_empty() || !args.train.resume {
            self.command = std::env::args().collect::<Vec<_>>().join(" ");
        }
        let _ = args;
        self.sources = sources.to_vec();
        self.config = Some(cfg.clone());
    }
}

/// One held-out score of a validation.
type Score = fn(&Validation) -> f64;

impl Curves for Report {
    const COLUMNS: usize = 2;

    fn charts(&self) -> Vec<Chart> {
        let series =
            |name: &str, f: &dyn Fn(&EpochReport) -> f64| epoch_series(&self.epochs, name, f);
        let flat = |name: &str, v: Option<f64>| Series {
            name: name.into(),
            points: match (v, self.epochs.first(), self.epochs.last()) {
                (Some(v), Some(a), Some(b)) => vec![(a.epoch as f64, v), (b.epoch as f64, v)],
                _ => Vec::new(),
            },
        };
        let b = self.baselines.as_ref();
        let held_out: [(&str, &str, Score); 3] = [
            ("CC (held out, higher is better)", "CC", |v| v.cc),
            ("NSS (held out, higher is better)", "NSS", |v| v.nss),
            ("KLD (held out, lower is better)", "KLD", |v| v.kld),
        ];
        let loss = epoch_chart(
            "Smooth L1 loss",
            "loss",
            vec![
                series("train", &|e| e.train_loss),
                series("validation", &|e| e.val.loss),
            ],
        );
        let scores = held_out.into_iter().map(|(title, y, m)| {
            let series = vec![
                series("model", &|e| m(&e.val)),
                flat("centre bias", b.map(|b| m(&b.centre_bias))),
                flat("previous map", b.map(|b| m(&b.previous_map))),
            ];
            epoch_chart(title, y, series)
        });
        std::iter::once(loss).chain(scores).collect()
    }
}

/// The held-out comparison as a table.
pub fn table(model: &Validation, b: &HeldOut) -> String {
    let row = |name: &str, v: &Validation| {
        format!(
            "{name:<14} {:>7.3} {:>7.3} {:>7.3} {:>7.3}\n",
            v.cc, v.nss, v.kld, v.sim
        )
    };
    format!(
        "held out        {:>7} {:>7} {:>7} {:>7}\n{}{}{}",
        "CC",
        "NSS",
        "KLD",
        "SIM",
        row("model", model),
        row("centre bias", &b.centre_bias),
        row("previous map", &b.previous_map)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_report_reads_and_writes_back_the_same_json() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/attention-small.report.json"
        );
        let text = std::fs::read_to_string(path).expect("shipped report");
        let file: serde_json::Value = serde_json::from_str(&text).expect("json");
        let back = gazeflow_learn::report::rewritten::<Report>(&text).expect("reads");
        assert_eq!(file, back);
    }
}
