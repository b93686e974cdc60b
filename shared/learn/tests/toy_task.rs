//! A fourth model is a fourth `Task`: a toy one (one weight, gradient descent on a parabola)
//! trained through `fit` in one go and in two pieces, to show that the loop keeps the run
//! folder, the report and the best checkpoint, and that a resumed run ends where an unbroken
//! one does.

use gazeflow_learn::curves::{epoch_chart, epoch_series, Curves};
use gazeflow_learn::fit::{fit, Progress, RunState, Span, Task};
use gazeflow_learn::report::{Epoch, EpochLog};
use gazeflow_learn::run::RunFolder;
use gazeflow_learn::LearnError;
use gazeflow_plot::Chart;
use serde::{Deserialize, Serialize};
use std::ops::{Deref, DerefMut};
use std::path::{Path, PathBuf};

const STEPS: usize = 4;
const EPOCHS: usize = 6;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Row {
    loss: f64,
    val: f64,
}

#[derive(Debug, Default, Serialize, Deserialize)]
struct ToyReport {
    #[serde(flatten)]
    log: EpochLog<Row>,
}

impl Deref for ToyReport {
    type Target = EpochLog<Row>;
    fn deref(&self) -> &EpochLog<Row> {
        &self.log
    }
}

impl DerefMut for ToyReport {
    fn deref_mut(&mut self) -> &mut EpochLog<Row> {
        &mut self.log
    }
}

impl Curves for ToyReport {
    fn charts(&self) -> Vec<Chart> {
        vec![epoch_chart(
            "loss",
            "(w - 2.5)²",
            vec![epoch_series(&self.epochs, "held out", |r| r.val)],
        )]
    }
}

/// One weight `w` fitted to 3 from 0; the held-out target is 2.5, so the best epoch is one on
/// the way, not the last.
struct Toy {
    w: f64,
    progress: Progress,
}

fn write(path: PathBuf, w: f64) -> Result<(), LearnError> {
    std::fs::write(&path, w.to_string()).map_err(|source| LearnError::Io {
        path: path.display().to_string(),
        source,
    })
}

fn read(path: PathBuf) -> f64 {
    let text = std::fs::read_to_string(&path).expect("a weight file");
    text.parse().expect("a number")
}

impl RunState for Toy {
    fn progress(&self) -> Progress {
        self.progress
    }

    fn total_steps(&self) -> usize {
        EPOCHS * STEPS
    }

    fn save(&self, files: &RunFolder) -> Result<(), LearnError> {
        write(files.last(), self.w)
    }

    fn save_best(&self, files: &RunFolder) -> Result<(), LearnError> {
        write(files.best(), self.w)
    }
}

impl Task for Toy {
    type Row = Row;

    fn epoch(&mut self, each_step: &mut dyn FnMut(usize, usize, f64)) -> Result<Row, LearnError> {
        let mut loss = 0.0;
        for _ in 0..STEPS {
            loss = (self.w - 3.0).powi(2);
            self.w -= 0.1 * 2.0 * (self.w - 3.0);
            self.progress.step += 1;
            each_step(self.progress.step, self.total_steps(), loss);
        }
        self.progress.epochs_done += 1;
        Ok(Row {
            loss,
            val: (self.w - 2.5).powi(2),
        })
    }

    fn line(row: &Epoch<Row>) -> String {
        format!("epoch {} held out {:.4}", row.epoch, row.val)
    }

    fn better(new: &Row, best: &Row) -> bool {
        new.val < best.val
    }
}

/// A new run in `dir`, or its run resumed from the last finished epoch, trained for what
/// `stop_after` leaves of it.
fn run(dir: &Path, stop_after: Option<usize>) -> (Toy, ToyReport) {
    std::fs::create_dir_all(dir).expect("run folder");
    let files = RunFolder::new(dir);
    let (mut toy, mut report) = if files.can_resume() {
        let text = std::fs::read_to_string(files.report()).expect("report.json");
        let toy = Toy {
            w: read(files.last()),
            progress: files.read_progress().expect("progress.json"),
        };
        (toy, serde_json::from_str(&text).expect("report reads"))
    } else {
        let toy = Toy {
            w: 0.0,
            progress: Progress::default(),
        };
        (toy, ToyReport::default())
    };
    let span = Span {
        epochs: EPOCHS,
        stop_after,
    };
    fit(&mut toy, &files, &mut report, span).expect("fit");
    (toy, report)
}

#[test]
fn a_toy_task_trains_resumes_and_keeps_its_best_through_the_one_loop() {
    let root = std::env::temp_dir().join(format!("gazeflow-toy-task-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (whole, whole_report) = run(&root.join("whole"), None);
    let (part, part_report) = run(&root.join("pieces"), Some(2));
    assert_eq!(part.progress.epochs_done, 2);
    assert_eq!(part_report.epochs.len(), 2);
    let (resumed, resumed_report) = run(&root.join("pieces"), None);
    assert_eq!(resumed.progress.epochs_done, EPOCHS);
    assert_eq!(resumed.progress.step, EPOCHS * STEPS);
    assert_eq!(resumed.w.to_bits(), whole.w.to_bits(), "same end in pieces");
    // Rows read back from report.json may differ in the last bit (serde_json's float parsing).
    assert_eq!(resumed_report.epochs.len(), EPOCHS);
    for (a, b) in resumed_report.epochs.iter().zip(&whole_report.epochs) {
        assert_eq!(a.epoch, b.epoch);
        assert!(
            (a.val - b.val).abs() <= 1e-12 * b.val.abs().max(1.0),
            "{a:?} {b:?}"
        );
    }
    assert_eq!(resumed_report.best_epoch, whole_report.best_epoch);
    // w climbs from 0 towards 3 through 2.5: the best held-out epoch is not the last one,
    // and best.bpk holds that epoch's weight.
    let best = whole_report.best().expect("a best epoch");
    assert!(best.epoch < EPOCHS, "best epoch {}", best.epoch);
    let best_w = read(RunFolder::new(root.join("whole")).best());
    assert!(((best_w - 2.5).powi(2) - best.val).abs() < 1e-12);
    for f in ["report.json", "curves.png", "progress.json"] {
        assert!(root.join("whole").join(f).exists(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&root);
}
