//! What every training run leaves in its folder besides checkpoints: `report.json` and the
//! curves of its epochs as `curves.png`, written the same way for every model.

use crate::report::Epoch;
use crate::run::RunFolder;
use crate::LearnError;
use gazeflow_plot::{Chart, Series};
use std::path::Path;

/// Writes `report` as `DIR/report.json` and `charts` (in `columns`) as `DIR/curves.png`.
pub fn save(
    dir: &Path,
    report: &impl serde::Serialize,
    charts: &[Chart],
    columns: usize,
) -> Result<(), LearnError> {
    let run = RunFolder::new(dir);
    crate::run::write_json(&run.report(), report)?;
    gazeflow_plot::save_png(charts, columns, (520, 340), &run.curves())?;
    Ok(())
}

/// A report that draws its own curves: `save` writes `report.json` and `curves.png`.
pub trait Curves: serde::Serialize + Sized {
    /// Panels in a row of `curves.png`.
    const COLUMNS: usize = 3;

    /// The panels of `curves.png`.
    fn charts(&self) -> Vec<Chart>;

    /// Writes `DIR/report.json` and `DIR/curves.png`.
    fn save(&self, dir: &Path) -> Result<(), LearnError> {
        save(dir, self, &self.charts(), Self::COLUMNS)
    }
}

/// A panel of `curves.png`: `series` against the epoch.
pub fn epoch_chart(title: &str, y: &str, series: Vec<Series>) -> Chart {
    Chart {
        title: title.into(),
        x_label: "epoch".into(),
        y_label: y.into(),
        series,
    }
}

/// One curve of a report: `f` of each row against the row's epoch.
pub fn epoch_series<R>(rows: &[Epoch<R>], name: &str, f: impl Fn(&R) -> f64) -> Series {
    Series {
        name: name.into(),
        points: rows.iter().map(|e| (e.epoch as f64, f(&e.row))).collect(),
    }
}
