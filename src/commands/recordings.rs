//! The one rule every trainer splits its recordings by: held-out recordings are named with
//! `--val`, or the last training recording is held out; never frames of one drive on both
//! sides.

use anyhow::{bail, Result};
use std::path::PathBuf;

/// (training, held-out) recordings.
pub fn split(recordings: &[PathBuf], val: &[PathBuf]) -> Result<(Vec<PathBuf>, Vec<PathBuf>)> {
    if !val.is_empty() {
        return Ok((recordings.to_vec(), val.to_vec()));
    }
    let Some((last, rest)) = recordings.split_last().filter(|(_, r)| !r.is_empty()) else {
        bail!("one recording: give held-out recordings with --val (the split is by recording, never by frame)");
    };
    Ok((rest.to_vec(), vec![last.clone()]))
}

/// Reads every recording with `read` behind a spinner (`read` gets a tick to call per frame;
/// `note` may print a line about what a recording gave): the items of all, and each one's stats.
pub fn read_each<T, S>(
    paths: &[PathBuf],
    what: &str,
    mut read: impl FnMut(&std::path::Path, &mut dyn FnMut()) -> Result<(Vec<T>, S)>,
    mut note: impl FnMut(&std::path::Path, &S) -> Option<String>,
) -> Result<(Vec<T>, Vec<S>)> {
    use anyhow::Context;
    use indicatif::{ProgressBar, ProgressStyle};
    let spinner = ProgressBar::new_spinner().with_style(
        ProgressStyle::with_template("{spinner} reading {msg}: {pos} frames ({per_sec})")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    let (mut items, mut stats) = (Vec::new(), Vec::new());
    for path in paths {
        spinner.set_message(path.display().to_string());
        let (s, st) = read(path, &mut || spinner.inc(1))
            .with_context(|| format!("cannot read {what} from {}", path.display()))?;
        if let Some(line) = note(path, &st) {
            spinner.suspend(|| tracing::info!("{line}"));
        }
        items.extend(s);
        stats.push(st);
    }
    spinner.finish_and_clear();
    Ok((items, stats))
}
