//! The last line of every training command: where its run's files are.

use gazeflow_learn::run::RunFolder;
use std::path::Path;

/// Prints where the run in `out` keeps its checkpoints, report and curves.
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
