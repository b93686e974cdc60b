//! The paper's two experiments on our own data, each as resumable cells (one model, one seed,
//! one setting): `brightness` (detection under brightness changes) and `budget` (imitation
//! under a data budget). What both use lives here: the simulated drives and the cell files.

pub mod brightness;
pub mod budget;

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// Every `*.json` file in `dir`, in name order, as `T` (the cells of any experiment).
pub fn load_json<T: serde::de::DeserializeOwned>(dir: &Path) -> Result<Vec<T>> {
    let mut cells = Vec::new();
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
    let mut paths: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    for p in paths {
        let text = std::fs::read_to_string(&p)?;
        let cell: T =
            serde_json::from_str(&text).with_context(|| format!("{}: not a cell", p.display()))?;
        cells.push(cell);
    }
    Ok(cells)
}

/// The closing line of a partly run experiment (`scripts/run-cells.sh` reads it).
pub fn say_remaining(done: usize, total: usize) {
    if done < total {
        println!("{done} of {total} cells done; run the same command again to go on");
    }
}

/// Writes `value` as pretty JSON to `path` through a temporary file, so an interrupted write
/// never leaves half a cell behind.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let tmp = path.with_extension("json.partial");
    std::fs::write(&tmp, serde_json::to_string_pretty(value)?)
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
}

/// The JSON file at `path` as `T`; `None` when there is none (a file that does not read is an
/// error, never skipped).
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Option<T>> {
    match std::fs::read_to_string(path) {
        Ok(text) => Ok(Some(
            serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?,
        )),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("cannot read {}", path.display())),
    }
}

/// Simulated drives of `frames` frames for `seeds`, recorded into `dir` unless already there
/// (every machine records the same files from the same seeds); with `fixed_lighting` the
/// simulator's per-drive lighting variation is off.
pub fn record_drives(
    seeds: &[u64],
    frames: u64,
    fixed_lighting: bool,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let record = |seed: u64| -> Result<PathBuf> {
        let path = dir.join(format!("drive-{seed}.mcap"));
        if path.exists() {
            return Ok(path);
        }
        let tmp = dir.join(format!("drive-{seed}.mcap.partial"));
        let args = gazeflow_simrec::DriveOptions {
            frames,
            no_scene: true,
            // A fixed clock: the same seed gives the same file on every machine.
            epoch_ns: Some(1_700_000_000_000_000_000),
            fixed_lighting,
            ..gazeflow_simrec::DriveOptions::new(&tmp, seed)
        };
        tracing::info!("recording {} ({frames} frames)", path.display());
        gazeflow_simrec::write_drive(&args)?;
        std::fs::rename(&tmp, &path).with_context(|| format!("cannot rename {}", tmp.display()))?;
        Ok(path)
    };
    seeds.iter().map(|&s| record(s)).collect()
}

#[cfg(test)]
mod tests {
    use serde_json::Value;
    use std::path::Path;

    /// Whether every key of `old` is in `new` with the same value (`new` may add fields with
    /// defaults).
    fn kept(old: &Value, new: &Value) -> bool {
        match (old, new) {
            (Value::Object(o), Value::Object(n)) => {
                o.iter().all(|(k, v)| n.get(k).is_some_and(|w| kept(v, w)))
            }
            (Value::Array(o), Value::Array(n)) => {
                o.len() == n.len() && o.iter().zip(n).all(|(v, w)| kept(v, w))
            }
            _ => old == new,
        }
    }

    fn back<T: serde::de::DeserializeOwned + serde::Serialize>(v: &Value) -> Value {
        let cell: T = serde_json::from_value(v.clone()).expect("a cell of today's type");
        // Through text, as `write_json` writes it (an f32 prints as it was read).
        let text = serde_json::to_string(&cell).expect("writes");
        serde_json::from_str(&text).expect("reads back")
    }

    /// The cells of a scale run over many sessions and binaries: every committed one must read
    /// with today's types and keep every value when written back, or a scale stops being one
    /// experiment.
    #[test]
    fn every_committed_cell_reads_and_keeps_its_values() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments");
        let mut seen = 0;
        for scale in std::fs::read_dir(&root).expect("experiments/") {
            let scale = scale.expect("entry").path();
            let name = scale.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let Ok(files) = std::fs::read_dir(scale.join("cells")) else {
                continue;
            };
            for f in files {
                let f = f.expect("entry").path();
                let text = std::fs::read_to_string(&f).expect("cell file");
                let v: Value = serde_json::from_str(&text).expect("JSON");
                let w = if name.starts_with("brightness") {
                    back::<super::brightness::cell::Cell>(&v)
                } else if name.starts_with("budget") {
                    back::<super::budget::results::BudgetCell>(&v)
                } else {
                    continue;
                };
                assert!(
                    kept(&v, &w),
                    "{} changed when read and written",
                    f.display()
                );
                seen += 1;
            }
        }
        assert!(seen >= 20, "only {seen} committed cells found");
    }
}
