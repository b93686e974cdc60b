//! The part of `report.json` every training run shares: the rows of its epochs, the best of
//! them and the seconds it took, and one form of the report for runs described by a set-up.
//!
//! [`EpochLog`] is flattened into each model's report, so the JSON keeps the keys it always had
//! (`epochs`, `best_epoch`, `train_secs`); [`Report`] adds `setup` in front. Both dereference to
//! the log, so `report.epochs` and `report.best()` read the same for every model.

use crate::run::RunFolder;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::ops::{Deref, DerefMut};
use std::path::Path;

/// One finished epoch in a report: its number beside the model's own row, flattened, so
/// `report.json` keeps one flat object per epoch (`{"epoch": 3, "loss": ..}`). It dereferences
/// to the row, so `e.val` reads the same as before.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Epoch<R> {
    /// 1-based.
    pub epoch: usize,
    /// What the model says of it.
    #[serde(flatten)]
    pub row: R,
}

impl<R> Deref for Epoch<R> {
    type Target = R;
    fn deref(&self) -> &R {
        &self.row
    }
}

/// The epochs of a run so far.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochLog<R> {
    /// One row per finished epoch, in order.
    pub epochs: Vec<Epoch<R>>,
    /// The epoch `best.bpk` is from.
    pub best_epoch: Option<usize>,
    /// Seconds spent training, over every resumed part.
    pub train_secs: f64,
}

impl<R> Default for EpochLog<R> {
    fn default() -> Self {
        Self {
            epochs: Vec::new(),
            best_epoch: None,
            train_secs: 0.0,
        }
    }
}

impl<R> EpochLog<R> {
    /// The best epoch's row.
    pub fn best(&self) -> Option<&Epoch<R>> {
        let b = self.best_epoch?;
        self.epochs.iter().find(|e| e.epoch == b)
    }

    /// Puts in `row` as epoch `epoch`, dropping rows of that epoch and later ones (a resumed
    /// run does them again); true when it is the new best, as `better(row, best so far)` says
    /// (the first row always is).
    pub fn record(&mut self, epoch: usize, row: R, better: impl Fn(&R, &R) -> bool) -> bool {
        let best = self
            .best()
            .is_none_or(|b| b.epoch >= epoch || better(&row, b));
        self.epochs.retain(|e| e.epoch < epoch);
        self.epochs.push(Epoch { epoch, row });
        if best {
            self.best_epoch = Some(epoch);
        }
        best
    }
}

/// What every run's set-up holds besides its model's own choices; flattened into each model's
/// `setup`, so `report.json` keeps its flat keys.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Recipe {
    /// Passes over the examples.
    pub epochs: usize,
    /// Examples per step.
    pub batch: usize,
    /// Peak learning rate.
    pub lr: f64,
    /// Seed.
    pub seed: u64,
    /// One frame in this many.
    pub every: usize,
    /// Trainable parameters.
    pub parameters: usize,
    /// Device.
    pub backend: String,
}

/// A report made of a run's set-up and its epochs (the detector's and the policy's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report<S, R> {
    /// How the run was set up.
    pub setup: S,
    /// Its epochs.
    #[serde(flatten)]
    pub log: EpochLog<R>,
}

impl<S: Default, R> Default for Report<S, R> {
    fn default() -> Self {
        Self {
            setup: S::default(),
            log: EpochLog::default(),
        }
    }
}

impl<S: DeserializeOwned, R: DeserializeOwned> Report<S, R> {
    /// The report of the run in `dir`, if it has a readable one.
    pub fn load(dir: &Path) -> Option<Self> {
        load(dir)
    }
}

/// The report (any form) of the run in `dir`, if it has a readable one.
pub fn load<T: DeserializeOwned>(dir: &Path) -> Option<T> {
    let text = std::fs::read_to_string(RunFolder::new(dir).report()).ok()?;
    serde_json::from_str(&text).ok()
}

impl<S, R> Deref for Report<S, R> {
    type Target = EpochLog<R>;
    fn deref(&self) -> &EpochLog<R> {
        &self.log
    }
}

impl<S, R> DerefMut for Report<S, R> {
    fn deref_mut(&mut self) -> &mut EpochLog<R> {
        &mut self.log
    }
}

/// The JSON `text` as `T` keeps it: read into `T` and written back through text, as a report
/// is written (an `f32` field reads back as the file's number). A report type that reads older
/// files gives back every key and value of them; the shipped reports' tests check it.
pub fn rewritten<T: Serialize + DeserializeOwned>(
    text: &str,
) -> Result<serde_json::Value, serde_json::Error> {
    let typed: T = serde_json::from_str(text)?;
    serde_json::from_str(&serde_json::to_string(&typed)?)
}

/// A shipped report (`models/NAME` of the workspace) as its file has it, and as `T` rewrites it.
#[cfg(test)]
pub(crate) fn shipped<T: Serialize + DeserializeOwned>(
    name: &str,
) -> (serde_json::Value, serde_json::Value) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(name);
    let text = std::fs::read_to_string(&path).expect("shipped report");
    let file = serde_json::from_str(&text).expect("json");
    (
        file,
        rewritten::<T>(&text).expect("the report type reads it"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Row {
        score: f64,
    }

    #[test]
    fn the_best_row_follows_the_rule_and_a_resumed_epoch_replaces_its_row() {
        let mut log = EpochLog::default();
        let higher = |a: &Row, b: &Row| a.score > b.score;
        assert!(log.record(1, Row { score: 0.2 }, higher));
        assert!(log.record(2, Row { score: 0.5 }, higher));
        assert!(!log.record(3, Row { score: 0.4 }, higher));
        assert_eq!(log.best().map(|r| r.epoch), Some(2));
        // Resumed after epoch 1: epochs 2 and 3 are done again, and the old best goes with them.
        assert!(log.record(2, Row { score: 0.3 }, higher));
        assert_eq!((log.epochs.len(), log.best_epoch), (2, Some(2)));
        assert!(!log.record(3, Row { score: 0.1 }, higher));
    }

    #[test]
    fn a_report_keeps_its_keys_flat() {
        let mut r: Report<String, Row> = Report {
            setup: "s".into(),
            log: EpochLog::default(),
        };
        r.record(1, Row { score: 0.1 }, |a, b| a.score < b.score);
        r.train_secs = 2.5;
        let v = serde_json::to_value(&r).expect("json");
        let keys: Vec<&str> = v
            .as_object()
            .expect("object")
            .keys()
            .map(|k| k.as_str())
            .collect();
        assert_eq!(keys.len(), 4, "{v}");
        for k in ["setup", "epochs", "best_epoch", "train_secs"] {
            assert!(keys.contains(&k), "{k}: {v}");
        }
        // Each epoch is one flat object: its number beside the row's own keys.
        assert_eq!(
            v["epochs"][0],
            serde_json::json!({"epoch": 1, "score": 0.1})
        );
        let back: Report<String, Row> = serde_json::from_value(v).expect("reads back");
        assert_eq!(back, r);
    }
}
