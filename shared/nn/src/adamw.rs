//! The trainer of every model that learns with AdamW over examples in shuffled batches (the
//! attention model, the policy): one implementation of starting, resuming and the epoch, one
//! [`TrainParams`] of the numbers they share with the model's own augmentation in it, and each
//! model's [`Recipe`] (its configuration: the schedule, one batch's loss, the held-out score).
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

/// How a run trains: the numbers every AdamW model has, and the model's own augmentation `A`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainParams<A> {
    /// Passes over the training examples.
    pub epochs: usize,
    /// Examples per step.
    pub batch: usize,
    /// Peak learning rate.
    pub lr: f64,
    /// AdamW's weight decay.
    pub weight_decay: f32,
    /// Steps of linear warm-up before the cosine decay.
    pub warmup_steps: usize,
    /// Seed of every epoch's order and augmentation.
    pub seed: u64,
    /// The model's augmentation.
    pub augment: A,
}

/// A model's augmentation, which also names the model's default recipe (a model crate cannot
/// implement `Default` for this crate's [`TrainParams`] itself).
pub trait Augmentation: Sized {
    /// The model's default numbers with this augmentation.
    fn defaults() -> TrainParams<Self>;
}

impl<A: Augmentation> Default for TrainParams<A> {
    fn default() -> Self {
        A::defaults()
    }
}

/// What a model trains on and how: the rest of [`AdamW`]'s loop.
pub trait Recipe {
    /// The model trained.
    type Model: Module;
    /// One training or held-out example.
    type Example;
    /// The held-out scores of an epoch.
    type Validation;
    /// The model's augmentation.
    type Augment;

    /// The learning rate at `step` of the run's `total`.
    fn learning_rate(&self, p: &TrainParams<Self::Augment>, step: usize, total: usize) -> f64;

    /// The mean loss of one batch of the epoch, `chunk` indexing `train`, with its inputs on
    /// `device` (the autodiff device); `place` is the batch's index in the epoch and the
    /// epoch's seed, `rng` the epoch's generator after the order was drawn.
    #[allow(clippy::too_many_arguments)]
    fn loss(
        &self,
        p: &TrainParams<Self::Augment>,
        model: &Self::Model,
        train: &[Self::Example],
        chunk: &[usize],
        place: (usize, u64),
        rng: &mut Rng,
        device: &Device,
    ) -> Tensor<1>;

    /// The held-out scores of `model` (inference mode) on `val`.
    fn validate(
        &self,
        p: &TrainParams<Self::Augment>,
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
    params: TrainParams<R::Augment>,
}

impl<R: Recipe> ModelTrainer for AdamW<R> {
    type Model = R::Model;

    fn optimised(&self) -> &Optimised<R::Model> {
        &self.run
    }
}

impl<R: Recipe> AdamW<R> {
    /// Starts training `model` from its current weights; steps run on `device`'s autodiff twin.
    pub fn new(
        model: R::Model,
        recipe: R,
        params: TrainParams<R::Augment>,
        device: &Device,
    ) -> Self {
        let optim = AdamWConfig::new()
            .with_weight_decay(params.weight_decay)
            .with_epsilon(1e-8)
            .init();
        Self {
            run: Optimised::new(model, optim, device),
            recipe,
            params,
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

    /// The run's numbers.
    pub fn params(&self) -> &TrainParams<R::Augment> {
        &self.params
    }

    /// Steps of the whole run over `n` examples.
    pub fn total_steps(&self, n: usize) -> usize {
        total_steps(n, self.params.batch, self.params.epochs)
    }

    /// One pass over `train` (shuffled, augmented by the recipe), then validation on `val`;
    /// `each_step(step, total, loss)` after every optimiser step.
    pub fn epoch(
        &mut self,
        train: &[R::Example],
        val: &[R::Example],
        each_step: impl FnMut(usize, usize, f64),
    ) -> EpochReport<R::Validation> {
        let p = &self.params;
        let seed = epoch_seed(p.seed, self.run.next_epoch());
        let mut rng = seeded(seed);
        let order = shuffled(&mut rng, train.len());
        let ad = self.run.autodiff_device().clone();
        let recipe = &self.recipe;
        self.run.epoch(
            &order,
            p.batch,
            p.epochs,
            |step, total| recipe.learning_rate(p, step, total),
            |model, k, chunk| recipe.loss(p, model, train, chunk, (k, seed), &mut rng, &ad),
            each_step,
            |model, device| recipe.validate(p, model, val, device),
        )
    }
}
