//! What every training run leaves in its folder besides checkpoints: `report.json` and the
//! curves of its epochs as `curves.png`, written the same way for every model.

use anyhow::{Context, Result};
use gazeflow_learn::report::EpochRow;
use gazeflow_learn::run::RunFolder;
use gazeflow_plot::{Chart, Series};
use std::path::Path;

/// Writes `report` as `DIR/report.json` and `charts` (in `columns`) as `DIR/curves.png`.
pub fn save(
    dir: &Path,
    report: &impl serde::Serialize,
    charts: &[Chart],
    columns: usize,
) -> Result<()> {
    let run = RunFolder::new(dir);
    let path = run.report();
    std::fs::write(&path, serde_json::to_string_pretty(report)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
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
    fn save(&self, dir: &Path) -> Result<()> {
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
pub fn epoch_series<R: EpochRow>(rows: &[R], name: &str, f: impl Fn(&R) -> f64) -> Series {
    Series {
        name: name.into(),
        points: rows.iter().map(|e| (e.epoch() as f64, f(e))).collect(),
    }
}

/// The last line of a finished training run: where its checkpoints, report and curves are.
pub fn print_files(out: &Path) {
    let run = RunFolder::new(out);
    println!(
        "checkpoints {} (best), {} (last); report {}, curves {}",
        run.best().display(),
        run.last().display(),
        run.report().display(),
        run.curves().display()
    );
}

/// The progress bar of a training run's steps ("epoch E/N [====] steps loss ETA"), at `at` of
/// `total` steps (a resumed run starts where it stopped).
pub fn epoch_bar(total: u64, at: u64) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::new(total).with_style(
        indicatif::ProgressStyle::with_template(
            "epoch {prefix} [{bar:30}] {pos}/{len} steps  loss {msg}  {per_sec}  ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    b.set_position(at);
    b
}

/// What the report tests share.
#[cfg(test)]
pub mod testing {
    /// A shipped report (`models/NAME`) as read from its file, and the same read into `T` and
    /// written back: equal when `T` keeps every key and value.
    pub fn round_trip<T: serde::Serialize + serde::de::DeserializeOwned>(
        name: &str,
    ) -> (serde_json::Value, serde_json::Value) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("models")
            .join(name);
        let text = std::fs::read_to_string(&path).expect("shipped report");
        let file: serde_json::Value = serde_json::from_str(&text).expect("json");
        let typed: T = serde_json::from_str(&text).expect("the report type reads it");
        // Through text, as a report is written: an f32 field reads back as the file's number.
        let back = serde_json::to_string(&typed).expect("written back");
        (file, serde_json::from_str(&back).expect("json"))
    }
}
