//! The trainer of every model that learns with AdamW over examples in shuffled batches (the
//! attention model, the policy): one implementation of starting, resuming and the epoch, with
//! each model's [`Recipe`] saying what is its own (its numbers, one batch's loss, the held-out
//! score).
//!
//! An epoch's generator is seeded by the run's seed and the epoch ([`epoch_seed`]); it orders
//! the epoch, and is then the recipe's for the augmentation, so a run stopped after any epoch
//! resumes bit for bit.

use crate::augment::{seeded, Rng};
use crate::checkpoint::OptimizerFileError;
use crate::optimise::{epoch_seed, shuffled, total_steps, EpochReport, ModelTrainer, Optimised};
use crate::schedule::Progress;
use burn::module::Module;
use burn::optim::AdamWConfig;
use burn::tensor::{Device, Tensor};
use std::path::Path;

/// The numbers of a run the loop needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunShape {
    /// Passes over the training examples.
    pub epochs: usize,
    /// Examples per step.
    pub batch: usize,
    /// Seed of every epoch's order and augmentation.
    pub seed: u64,
    /// AdamW's weight decay.
    pub weight_decay: f32,
}

/// What a model trains on and how: the rest of [`AdamW`]'s loop.
pub trait Recipe {
    /// The model trained.
    type Model: Module;
    /// One training or held-out example.
    type Example;
    /// The held-out scores of an epoch.
    type Validation;

    /// The run's numbers.
    fn shape(&self) -> RunShape;

    /// The learning rate at `step` of the run's `total`.
    fn learning_rate(&self, step: usize, total: usize) -> f64;

    /// The mean loss of the `k`-th batch of the epoch, `chunk` indexing `train`, with its
    /// inputs on `device` (the autodiff device); `rng` is the epoch's generator after the
    /// order was drawn, `seed` the epoch's seed.
    #[allow(clippy::too_many_arguments)]
    fn loss(
        &self,
        model: &Self::Model,
        train: &[Self::Example],
        chunk: &[usize],
        k: usize,
        rng: &mut Rng,
        seed: u64,
        device: &Device,
    ) -> Tensor<1>;

    /// The held-out scores of `model` (inference mode) on `val`.
    fn validate(
        &self,
        model: &Self::Model,
        val: &[Self::Example],
        device: &Device,
    ) -> Self::Validation;
}

/// A run in progress: the model being optimised (AdamW, epsilon 1e-8 as PyTorch) and its
/// recipe.
pub struct AdamW<R: Recipe> {
    run: Optimised<R::Model>,
    recipe: R,
}

impl<R: Recipe> ModelTrainer for AdamW<R> {
    type Model = R::Model;

    fn optimised(&self) -> &Optimised<R::Model> {
        &self.run
    }
}

impl<R: Recipe> AdamW<R> {
    /// Starts training `model` from its current weights; steps run on `device`'s autodiff twin.
    pub fn new(model: R::Model, recipe: R, device: &Device) -> Self {
        let optim = AdamWConfig::new()
            .with_weight_decay(recipe.shape().weight_decay)
            .with_epsilon(1e-8)
            .init();
        Self {
            run: Optimised::new(model, optim, device),
            recipe,
        }
    }

    /// Continues a run: the optimiser's state from [`ModelTrainer::save_optimizer`]'s file and
    /// where the run stood when it was written.
    pub fn resume(
        mut self,
        optimizer: &Path,
        progress: Progress,
    ) -> Result<Self, OptimizerFileError> {
        self.run = self.run.resume(optimizer, progress)?;
        Ok(self)
    }

    /// The recipe.
    pub fn recipe(&self) -> &R {
        &self.recipe
    }

    /// Steps of the whole run over `n` examples.
    pub fn total_steps(&self, n: usize) -> usize {
        let s = self.recipe.shape();
        total_steps(n, s.batch, s.epochs)
    }

    /// One pass over `train` (shuffled, augmented by the recipe), then validation on `val`;
    /// `each_step(step, total, loss)` after every optimiser step.
    pub fn epoch(
        &mut self,
        train: &[R::Example],
        val: &[R::Example],
        each_step: impl FnMut(usize, usize, f64),
    ) -> EpochReport<R::Validation> {
        let s = self.recipe.shape();
        let seed = epoch_seed(s.seed, self.run.next_epoch());
        let mut rng = seeded(seed);
        let order = shuffled(&mut rng, train.len());
        let ad = self.run.autodiff_device().clone();
        let recipe = &self.recipe;
        self.run.epoch(
            &order,
            s.batch,
            s.epochs,
            |step, total| recipe.learning_rate(step, total),
            |model, k, chunk| recipe.loss(model, train, chunk, k, &mut rng, seed, &ad),
            each_step,
            |model, device| recipe.validate(model, val, device),
        )
    }
}
