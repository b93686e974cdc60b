//! A model being optimised, the part of training every gazeflow model does the same way: its
//! weights on the autodiff twin of the device, burn's optimiser with its state, and where the
//! run stands. One step is a loss, its gradients and the optimiser's update at a learning rate;
//! the optimiser's file and the position are what a stopped run needs to go on bit for bit.
//!
//! What differs per model (the recipe, the batches, the seeds of each epoch, an average of the
//! weights) stays in its own crate's `train` module, around this.

use crate::augment::{below, Rng};
use crate::checkpoint::OptimizerFileError;
use crate::schedule::Progress;
use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};
use std::path::Path;

/// A model's trainer built on [`Optimised`]: where the run stands, the model as it is now and
/// the optimiser's file are answered the same way by every trainer, here once; each trainer
/// says only where its [`Optimised`] is.
pub trait ModelTrainer {
    /// The model trained.
    type Model: Module;

    /// The model and its optimiser.
    fn optimised(&self) -> &Optimised<Self::Model>;

    /// Where the run stands.
    fn progress(&self) -> Progress {
        self.optimised().progress()
    }

    /// The model as it is now (the raw weights), in inference mode on the plain device.
    fn model(&self) -> Self::Model {
        self.optimised().model()
    }

    /// Writes the optimiser's state for the trainer's `resume`.
    fn save_optimizer(&self, path: &Path) -> Result<(), OptimizerFileError> {
        self.optimised().save_optimizer(path)
    }
}

/// A model in training.
pub struct Optimised<M> {
    model: M,
    optim: ModuleOptimizer,
    progress: Progress,
    device: Device,
    ad: Device,
}

impl<M: Module> Optimised<M> {
    /// Starts optimising `model` (from its current weights) with `optim`; steps run on the
    /// autodiff twin of `device`.
    pub fn new(model: M, optim: ModuleOptimizer, device: &Device) -> Self {
        let ad = device.clone().autodiff();
        Self {
            model: model.fork(&ad).train(),
            optim,
            progress: Progress::default(),
            device: device.clone(),
            ad,
        }
    }

    /// Continues a run: the optimiser's state from [`Optimised::save_optimizer`]'s file and
    /// where the run stood when it was written.
    pub fn resume(
        mut self,
        optimizer: &Path,
        progress: Progress,
    ) -> Result<Self, OptimizerFileError> {
        self.optim = self
            .optim
            .load(optimizer)
            .map_err(|e| OptimizerFileError::new(optimizer, e))?;
        self.progress = progress;
        Ok(self)
    }

    /// Writes the optimiser's state (moments, momenta, step counts) for [`Optimised::resume`].
    pub fn save_optimizer(&self, path: &Path) -> Result<(), OptimizerFileError> {
        self.optim
            .save(path)
            .map_err(|e| OptimizerFileError::new(path, e))
    }

    /// Where the run stands.
    pub fn progress(&self) -> Progress {
        self.progress
    }

    /// The model as it is now, in inference mode on the plain device.
    pub fn model(&self) -> M {
        self.model.valid()
    }

    /// The model in training, for the forward pass of a step.
    pub fn training(&self) -> &M {
        &self.model
    }

    /// The plain device (validation).
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The autodiff device the steps run on (their batches go there).
    pub fn autodiff_device(&self) -> &Device {
        &self.ad
    }

    /// One optimiser step: the gradients of `loss` (a scalar of the training model's forward
    /// pass) applied at learning rate `lr`.
    pub fn step(&mut self, loss: Tensor<1>, lr: f64) {
        let grads = GradientsParams::from_grads(loss.backward(), &self.model);
        self.model = self.optim.step(lr, self.model.clone(), grads);
        self.progress.step += 1;
    }

    /// Changes the training weights outside the optimiser (a decoupled weight decay).
    pub fn map(&mut self, f: impl FnOnce(M) -> M) {
        self.model = f(self.model.clone());
    }

    /// Marks an epoch finished.
    pub fn end_epoch(&mut self) {
        self.progress.epochs_done += 1;
    }

    /// The epoch a pass now trains (1-based).
    pub fn next_epoch(&self) -> usize {
        self.progress.epochs_done + 1
    }

    /// One epoch of a run of `epochs` over `order`: the [`Optimised::pass`] at the learning
    /// rate `lr(step, total)` of the run's `total` steps (`each_step(step, total, loss)` after
    /// each), then `validate(model, device)` on the weights it leaves, in inference mode.
    #[allow(clippy::too_many_arguments)]
    pub fn epoch<V>(
        &mut self,
        order: &[usize],
        batch: usize,
        epochs: usize,
        lr: impl Fn(usize, usize) -> f64,
        loss: impl FnMut(&M, usize, &[usize]) -> Tensor<1>,
        mut each_step: impl FnMut(usize, usize, f64),
        validate: impl FnOnce(&M, &Device) -> V,
    ) -> EpochReport<V> {
        let total = total_steps(order.len(), batch, epochs);
        let pass = self.pass(
            order,
            batch,
            |s| lr(s, total),
            loss,
            |s, l| each_step(s, total, l),
        );
        let val = validate(&self.model(), &self.device);
        pass.report(val)
    }

    /// One epoch's pass over `order` in batches of `batch`: `loss(model, k, chunk)` is the
    /// mean loss of the `k`-th batch, stepped at the learning rate `lr(step)`, and
    /// `each_step(step, loss)` hears of every step; the epoch is then marked finished.
    pub fn pass(
        &mut self,
        order: &[usize],
        batch: usize,
        lr: impl Fn(usize) -> f64,
        mut loss: impl FnMut(&M, usize, &[usize]) -> Tensor<1>,
        mut each_step: impl FnMut(usize, f64),
    ) -> Pass {
        let started = std::time::Instant::now();
        let mut pass = Pass {
            loss_sum: 0.0,
            examples: order.len(),
            lr: lr(self.progress.step),
            secs: 0.0,
        };
        for (k, chunk) in order.chunks(batch.max(1)).enumerate() {
            let l = loss(&self.model, k, chunk);
            let value: f32 = l.clone().into_scalar();
            pass.loss_sum += value as f64 * chunk.len() as f64;
            pass.lr = lr(self.progress.step);
            self.step(l, pass.lr);
            each_step(self.progress.step, value as f64);
        }
        pass.secs = started.elapsed().as_secs_f64();
        self.end_epoch();
        pass
    }
}

/// Optimiser steps of a run of `epochs` over `n` examples in batches of `batch`.
pub fn total_steps(n: usize, batch: usize, epochs: usize) -> usize {
    n.div_ceil(batch.max(1)) * epochs
}

/// The seed of epoch `epoch` (1-based) of a run seeded `seed`: its order and augmentation, so
/// a resumed epoch draws what an unbroken run would.
pub fn epoch_seed(seed: u64, epoch: usize) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(epoch as u64)
}

/// What one epoch's pass over the training examples did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pass {
    /// Sum over batches of the mean loss times the batch's examples.
    pub loss_sum: f64,
    /// Examples passed.
    pub examples: usize,
    /// Learning rate of the last step.
    pub lr: f64,
    /// Seconds the pass took.
    pub secs: f64,
}

impl Pass {
    /// The epoch's row, with `val` its held-out scores.
    pub fn report<V>(&self, val: V) -> EpochReport<V> {
        EpochReport {
            train_loss: self.loss_sum / self.examples.max(1) as f64,
            val,
            examples_per_s: self.examples as f64 / self.secs.max(1e-9),
            lr: self.lr,
        }
    }
}

/// One epoch's outcome, `V` the model's held-out scores: the row of a run's report (the
/// attention model's and the policy's; the detector's adds its loss parts).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpochReport<V> {
    /// Mean training loss.
    pub train_loss: f64,
    /// Held-out scores.
    pub val: V,
    /// Training examples per second.
    pub examples_per_s: f64,
    /// Learning rate at the epoch's end.
    pub lr: f64,
}

/// `0..n` in the order `rng` shuffles it (Fisher-Yates): every model's epoch order.
pub fn shuffled(rng: &mut Rng, n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..order.len()).rev() {
        order.swap(i, below(rng, i + 1));
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::augment::seeded;

    #[test]
    fn a_shuffle_is_a_permutation_fixed_by_its_seed() {
        let a = shuffled(&mut seeded(7), 50);
        let mut sorted = a.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..50).collect::<Vec<_>>());
        assert_eq!(a, shuffled(&mut seeded(7), 50));
        assert_ne!(a, shuffled(&mut seeded(8), 50));
    }
}
