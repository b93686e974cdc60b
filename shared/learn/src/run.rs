//! A training run's folder, one layout for every model, so a run of any of them resumes the
//! same way and tools find the same files:
//!
//! - `last.bpk` (+ `.json`): the weights after the last epoch (for the detector its averaged
//!   weights: what is evaluated and shipped);
//! - `best.bpk`: the epoch with the best held-out score;
//! - `raw.bpk`: the detector's raw weights beside the averaged ones (only it has both);
//! - `optimizer.bpk`: the optimiser's state;
//! - `progress.json`: epochs done and steps taken, written after every epoch once its weights
//!   and optimiser state are, so its presence means they describe a finished epoch;
//! - `report.json` and `curves.png`: the report and its figure.

use crate::LearnError;
pub use gazeflow_nn::schedule::Progress;
use std::path::{Path, PathBuf};

/// The folder of one training run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// The run in `dir` (nothing is created yet).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// The folder itself.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The weights after the last epoch.
    pub fn last(&self) -> PathBuf {
        self.dir.join("last.bpk")
    }

    /// The best epoch's weights.
    pub fn best(&self) -> PathBuf {
        self.dir.join("best.bpk")
    }

    /// Raw weights beside averaged ones (the detector's).
    pub fn raw(&self) -> PathBuf {
        self.dir.join("raw.bpk")
    }

    /// The optimiser's state.
    pub fn optimizer(&self) -> PathBuf {
        self.dir.join("optimizer.bpk")
    }

    /// Where the run stands.
    pub fn progress_file(&self) -> PathBuf {
        self.dir.join("progress.json")
    }

    /// The report.
    pub fn report(&self) -> PathBuf {
        self.dir.join("report.json")
    }

    /// The report's figure.
    pub fn curves(&self) -> PathBuf {
        self.dir.join("curves.png")
    }

    /// Whether a finished epoch is there to resume from.
    pub fn can_resume(&self) -> bool {
        self.progress_file().exists()
    }

    /// Where the run stands, as the last finished epoch left it.
    pub fn read_progress(&self) -> Result<Progress, LearnError> {
        let path = self.progress_file();
        let text = std::fs::read_to_string(&path).map_err(|source| LearnError::Io {
            path: path.display().to_string(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|source| LearnError::Json {
            path: path.display().to_string(),
            source,
        })
    }

    /// Records a finished epoch (call it after every other file of the epoch is written).
    pub fn write_progress(&self, p: Progress) -> Result<(), LearnError> {
        write_json(&self.progress_file(), &p)
    }
}

/// Writes `value` as pretty JSON to `path`: every file of a run folder is written this way, so
/// its errors name the file alike.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), LearnError> {
    let text = serde_json::to_string_pretty(value).map_err(|source| LearnError::Json {
        path: path.display().to_string(),
        source,
    })?;
    std::fs::write(path, text).map_err(|source| LearnError::Io {
        path: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_round_trips_and_marks_a_resumable_run() {
        let dir = std::env::temp_dir().join(format!("gazeflow-runfolder-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let run = RunFolder::new(&dir);
        assert!(!run.can_resume());
        assert!(matches!(run.read_progress(), Err(LearnError::Io { .. })));
        let p = Progress {
            epochs_done: 3,
            step: 171,
        };
        run.write_progress(p).expect("write");
        assert!(run.can_resume());
        assert_eq!(run.read_progress().expect("read"), p);
        // The file earlier runs wrote reads the same.
        std::fs::write(
            run.progress_file(),
            "{\n  \"epochs_done\": 2,\n  \"step\": 9\n}",
        )
        .expect("old");
        assert_eq!(run.read_progress().expect("old").step, 9);
        std::fs::write(run.progress_file(), "{\"epochs\": 2}").expect("bad");
        let e = run.read_progress().expect_err("bad file");
        assert!(matches!(e, LearnError::Json { .. }), "{e}");
        assert!(e.to_string().contains("progress.json"), "{e}");
        assert_eq!(run.last(), dir.join("last.bpk"));
        std::fs::remove_dir_all(&dir).expect("clean");
    }
}
