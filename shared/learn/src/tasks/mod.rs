//! The three models' trainers as [`crate::fit::Task`]s: each wraps its crate's `Trainer` with
//! the examples of its run, turns an epoch into its report row, and names the files its
//! weights go to. A fourth model is a fourth file here.
//!
//! A model whose trainer is a plain [`ModelTrainer`] (the attention model, the policy) is a
//! [`ModelTask`]: where it stands and how its files are written are answered here once, from
//! its [`Trains`]; its file says only its epoch's row. The detector's task keeps averaged
//! weights beside the raw ones, so it answers those itself.

mod attention;
mod detector;
mod policy;

use crate::fit::{Progress, RunState};
use crate::run::RunFolder;
use crate::LearnError;
pub use attention::AttentionTask;
pub use detector::DetectorTask;
use gazeflow_nn::optimise::ModelTrainer;
pub use policy::PolicyTask;
use std::path::Path;

/// A run of a model on its examples.
pub struct ModelTask<'a, T: Trains> {
    /// The run's trainer.
    pub trainer: T,
    /// The model's configuration (saved beside its weights).
    pub cfg: T::Config,
    /// Training examples.
    pub train: &'a [T::Example],
    /// Held-out examples.
    pub val: &'a [T::Example],
}

/// What a [`ModelTask`] needs of its model's trainer: its examples, the run's length and the
/// model's checkpoint.
pub trait Trains: ModelTrainer {
    /// The configuration saved beside the weights.
    type Config;
    /// One training example.
    type Example;

    /// Optimiser steps of the whole run over `n` examples.
    fn steps(&self, n: usize) -> usize;

    /// Writes `model` with `cfg` to `path` (the model crate's checkpoint format).
    fn save_weights(model: &Self::Model, cfg: &Self::Config, path: &Path)
        -> Result<(), LearnError>;
}

impl<T: Trains> RunState for ModelTask<'_, T> {
    fn progress(&self) -> Progress {
        self.trainer.progress()
    }

    fn total_steps(&self) -> usize {
        self.trainer.steps(self.train.len())
    }

    fn save(&self, files: &RunFolder) -> Result<(), LearnError> {
        T::save_weights(&self.trainer.model(), &self.cfg, &files.last())?;
        Ok(self.trainer.save_optimizer(&files.optimizer())?)
    }

    fn save_best(&self, files: &RunFolder) -> Result<(), LearnError> {
        T::save_weights(&self.trainer.model(), &self.cfg, &files.best())
    }
}
