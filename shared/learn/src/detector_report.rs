//! A detector run's `report.json` and `curves.png`: how it was set up, every epoch's loss,
//! learning rate and held-out mAP, and the best epoch.

use crate::curves::{epoch_chart, epoch_series, Curves};
use crate::detection::RecordingStats;
use crate::detector_run::EpochLoss;
pub use crate::report::Recipe;
use gazeflow_detect::map::MeanAp;
use gazeflow_plot::Chart;
use serde::{Deserialize, Serialize};

/// How the run was set up.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Setup {
    /// Model preset.
    pub preset: String,
    /// Attention channel (predicted, recorded, none).
    pub attention: String,
    /// The attention model and its hash, for predicted maps.
    pub attention_model: Option<(String, String)>,
    /// Mosaic on.
    pub mosaic: bool,
    /// The augmentation's HSV value gain (0.4 in reports made before it was an option).
    #[serde(default = "default_hsv_value")]
    pub hsv_value: f32,
    /// Epochs, batch, learning rate, seed, sampling, size, device.
    #[serde(flatten)]
    pub recipe: Recipe,
    /// Training recordings.
    pub train: Vec<RecordingStats>,
    /// Held-out recordings.
    pub val: Vec<RecordingStats>,
}

fn default_hsv_value() -> f32 {
    0.4
}

/// One epoch (its number beside it: `crate::report::Epoch`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EpochRow {
    /// Mean training loss.
    pub loss: EpochLoss,
    /// Learning rate at the epoch's end.
    pub lr: f64,
    /// Held-out mAP of the averaged weights.
    pub val: MeanAp,
    /// Training samples per second.
    pub samples_per_s: f64,
}

/// The whole report: the set-up and the epochs (`crate::report`).
pub type Report = crate::report::Report<Setup, EpochRow>;

impl Curves for Report {
    fn charts(&self) -> Vec<Chart> {
        let series = |name: &str, f: &dyn Fn(&EpochRow) -> f64| epoch_series(&self.epochs, name, f);
        let chart = epoch_chart;
        vec![
            chart(
                "Training loss (per step)",
                "loss",
                vec![
                    series("box (CIoU)", &|e| e.loss.boxes),
                    series("objectness", &|e| e.loss.objectness),
                    series("class", &|e| e.loss.classes),
                ],
            ),
            chart(
                "Held-out mAP (EMA weights)",
                "mAP",
                vec![
                    series("mAP@.5", &|e| e.val.map50),
                    series("mAP@.5:.95", &|e| e.val.map50_95),
                ],
            ),
            chart("Learning rate", "lr", vec![series("lr", &|e| e.lr)]),
        ]
    }
}

/// The per-class table of a score.
pub fn table(map: &MeanAp) -> String {
    let names = crate::detection::CLASS_NAMES;
    let mut t = String::from("class      objects  mAP@.5  mAP@.5:.95\n");
    for c in &map.classes {
        let name = names.get(c.class).copied().unwrap_or("?");
        t += &format!(
            "{:<10} {:>7}  {:>6.3}  {:>10.3}\n",
            format!("{} {name}", c.class),
            c.objects,
            c.ap50,
            c.ap50_95
        );
    }
    let objects: usize = map.classes.iter().map(|c| c.objects).sum();
    t += &format!(
        "{:<10} {:>7}  {:>6.3}  {:>10.3}",
        "all", objects, map.map50, map.map50_95
    );
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_report_reads_and_writes_back_the_same_json() {
        let (file, mut back) = crate::report::shipped::<Report>("detector-small.report.json");
        // Made before the HSV value gain was an option: read as the gain it trained with.
        let setup = back["setup"].as_object_mut().expect("setup");
        assert_eq!(
            setup.remove("hsv_value").and_then(|v| v.as_f64()),
            Some(0.4)
        );
        assert_eq!(file, back);
    }
}
