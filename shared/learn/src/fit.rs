//! One training loop for every model. A model's trainer is a [`Task`]: it trains and validates
//! one epoch and says what its row is, which row is better, and what files hold its weights.
//! [`fit`] does the rest the same way for each: the progress bar (a plain line every 30 s when
//! there is no terminal), the epoch's printed line, the run folder after every epoch (weights,
//! optimiser, then `progress.json`, so a present progress file means a finished epoch), the
//! best checkpoint, and the report with its curves.
//!
//! The steps of an epoch stay in the task: each model's recipe (optimiser, schedule, an
//! average of the weights) and its seeds (order and augmentation per epoch) are its own, and
//! they must stay bit for bit what they were for runs and experiment cells to resume.

use crate::curves::Curves;
use crate::report::{Epoch, EpochLog};
use crate::run::RunFolder;
use crate::LearnError;
pub use gazeflow_nn::schedule::Progress;
use std::ops::DerefMut;
use std::time::Instant;

/// Where a run stands and which files keep it: the half of a [`Task`] most models answer
/// the same way (`crate::tasks::ModelTask` does it once for them).
pub trait RunState {
    /// Where the run stands.
    fn progress(&self) -> Progress;

    /// Optimiser steps of the whole run.
    fn total_steps(&self) -> usize;

    /// Writes what a resumed run needs besides `progress.json` (`last.bpk`, the optimiser).
    fn save(&self, files: &RunFolder) -> Result<(), LearnError>;

    /// Writes `best.bpk`.
    fn save_best(&self, files: &RunFolder) -> Result<(), LearnError>;
}

/// A model being trained, one epoch at a time.
pub trait Task: RunState {
    /// One epoch's row of `report.json` (beside the epoch's number, [`Epoch`]).
    type Row;

    /// Decimals of the running loss on the progress bar.
    const LOSS_DIGITS: usize = 4;

    /// Trains one epoch and validates it; `each_step(step, total, loss)` after every step. The
    /// epoch's number is where the run stands after it.
    fn epoch(
        &mut self,
        each_step: &mut dyn FnMut(usize, usize, f64),
    ) -> Result<Self::Row, LearnError>;

    /// The epoch's printed line.
    fn line(row: &Epoch<Self::Row>) -> String;

    /// Whether `new` is better held out than `best` (`best.bpk` follows it).
    fn better(new: &Self::Row, best: &Self::Row) -> bool;
}

/// How far a run goes this time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Span {
    /// Epochs of the whole run.
    pub epochs: usize,
    /// Stop after this many epochs of this invocation (`--stop-after`).
    pub stop_after: Option<usize>,
}

impl Span {
    /// Whether a run that started this invocation at `first` and has now done `done` epochs
    /// trains another.
    pub fn more(&self, first: usize, done: usize) -> bool {
        done < self.epochs && self.stop_after.is_none_or(|n| done - first.min(done) < n)
    }
}

/// Trains `task` for the epochs `span` leaves, keeping `files` and `report` up to date after
/// every epoch.
pub fn fit<T, R>(
    task: &mut T,
    files: &RunFolder,
    report: &mut R,
    span: Span,
) -> Result<(), LearnError>
where
    T: Task,
    R: Curves + DerefMut<Target = EpochLog<T::Row>>,
{
    let bar = epoch_bar(task.total_steps() as u64, task.progress().step as u64);
    let first = task.progress();
    let mut ticker = Ticker::new(first.step);
    while span.more(first.epochs_done, task.progress().epochs_done) {
        let started = Instant::now();
        bar.set_prefix(format!(
            "{}/{}",
            task.progress().epochs_done + 1,
            span.epochs
        ));
        let mut smooth = None::<f64>;
        let row = task.epoch(&mut |step, total, loss| {
            let s = smooth.map_or(loss, |s| 0.9 * s + 0.1 * loss);
            smooth = Some(s);
            let s = format!("{s:.*}", T::LOSS_DIGITS);
            bar.set_position(step as u64);
            // Not a terminal (a log file, CI): a plain line now and then instead of the bar.
            if bar.is_hidden() {
                ticker.tick(step, total, &s);
            }
            bar.set_message(s);
        })?;
        let row = Epoch {
            epoch: task.progress().epochs_done,
            row,
        };
        bar.suspend(|| println!("{}", T::line(&row)));
        task.save(files)?;
        files.write_progress(task.progress())?;
        if report.record(row.epoch, row.row, T::better) {
            task.save_best(files)?;
        }
        report.train_secs += started.elapsed().as_secs_f64();
        report.save(files.dir())?;
    }
    bar.finish_and_clear();
    Ok(())
}

/// The plain progress line of a run without a terminal, at most every 30 s.
struct Ticker {
    started: Instant,
    last: Instant,
    first_step: usize,
}

impl Ticker {
    fn new(first_step: usize) -> Self {
        let now = Instant::now();
        Self {
            started: now,
            last: now,
            first_step,
        }
    }

    fn tick(&mut self, step: usize, total: usize, loss: &str) {
        if self.last.elapsed().as_secs() < 30 {
            return;
        }
        self.last = Instant::now();
        let per_step = self.started.elapsed().as_secs_f64()
            / step.saturating_sub(self.first_step).max(1) as f64;
        tracing::info!(
            "step {step}/{total}  loss {loss}  ETA {:.0} min",
            per_step * total.saturating_sub(step) as f64 / 60.0
        );
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_span_stops_at_the_end_or_after_its_share() {
        let span = |stop_after| Span {
            epochs: 2,
            stop_after,
        };
        assert!(span(Some(1)).more(0, 0) && !span(Some(1)).more(0, 1));
        assert!(span(Some(1)).more(1, 1) && !span(None).more(1, 2));
        assert!(span(None).more(0, 1) && !span(Some(5)).more(0, 2));
    }
}
