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
