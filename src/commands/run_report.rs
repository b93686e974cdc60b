//! What every training run leaves in its folder besides checkpoints: `report.json` and the
//! curves of its epochs as `curves.png`, written the same way for every model.

use anyhow::{Context, Result};
use gazeflow_plot::Chart;
use std::path::Path;

/// Writes `report` as `DIR/report.json` and `charts` (in `columns`) as `DIR/curves.png`.
pub fn save(
    dir: &Path,
    report: &impl serde::Serialize,
    charts: &[Chart],
    columns: usize,
) -> Result<()> {
    let path = dir.join("report.json");
    std::fs::write(&path, serde_json::to_string_pretty(report)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    gazeflow_plot::save_png(charts, columns, (520, 340), &dir.join("curves.png"))?;
    Ok(())
}
