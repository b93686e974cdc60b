//! Training the attention model with the paper's recipe: Smooth L1 loss against the
//! aggregator's maps, AdamW (lr 3e-4, weight decay 5e-5, epsilon 1e-8 as PyTorch), a cosine
//! learning-rate schedule with a short warm-up, batch 16, horizontal flip and YOLOv7's HSV
//! jitter; validation per epoch with KLD, CC, NSS and SIM; a checkpoint per epoch.

use crate::config::Plan;
pub use crate::examples::{batch, Example, TrainParams};
use crate::model::AttentionModel;
pub use crate::validation::{validate, ScoreSum, Validation};
use burn::nn::loss::{Reduction, SmoothL1LossConfig};
use burn::optim::AdamWConfig;
use burn::tensor::Device;
use gazeflow_nn::augment::seeded;
pub use gazeflow_nn::optimise::ModelTrainer;
use gazeflow_nn::optimise::{epoch_seed, shuffled, total_steps, Optimised};
use std::path::Path;

/// The learning rate at `step` of `total`: linear warm-up, then cosine down to 1% of the peak.
pub fn learning_rate(p: &TrainParams, step: usize, total: usize) -> f64 {
    gazeflow_nn::schedule::warmup_cosine(p.lr, p.warmup_steps, step, total)
}

/// One epoch's outcome: its validation scores beside the loss, speed and learning rate.
pub type EpochReport = gazeflow_nn::optimise::EpochReport<Validation>;

pub use gazeflow_nn::schedule::Progress;

pub use gazeflow_nn::checkpoint::OptimizerFileError;

/// A training run in progress: the model being optimised (AdamW) and its recipe, so it can stop
/// after any epoch and resume bit for bit (every epoch draws its order and augmentation from a
/// generator seeded by the run's seed and the epoch).
pub struct Trainer {
    run: Optimised<AttentionModel>,
    params: TrainParams,
    plan: Plan,
}

impl ModelTrainer for Trainer {
    type Model = AttentionModel;

    fn optimised(&self) -> &Optimised<AttentionModel> {
        &self.run
    }
}

impl Trainer {
    /// Starts training `model` from its current weights.
    pub fn new(model: AttentionModel, plan: &Plan, params: &TrainParams, device: &Device) -> Self {
        let optim = AdamWConfig::new()
            .with_weight_decay(params.weight_decay)
            .with_epsilon(1e-8)
            .init();
        Self {
            run: Optimised::new(model, optim, device),
            params: params.clone(),
            plan: *plan,
        }
    }

    /// Continues a run: the optimiser state saved by [`Trainer::save_optimizer`] and where it stood.
    pub fn resume(
        mut self,
        optimizer: &Path,
        progress: Progress,
    ) -> Result<Self, OptimizerFileError> {
        self.run = self.run.resume(optimizer, progress)?;
        Ok(self)
    }

    /// Total steps of the whole run over `n` examples.
    pub fn total_steps(&self, n: usize) -> usize {
        total_steps(n, self.params.batch, self.params.epochs)
    }

    /// One pass over `train` (shuffled, augmented), then validation on `val`; `each_step(step,
    /// total, loss)` after every optimiser step.
    pub fn epoch(
        &mut self,
        train: &[Example],
        val: &[Example],
        each_step: impl FnMut(usize, usize, f64),
    ) -> EpochReport {
        // One generator for the order and then the augmentation, in that order.
        let mut rng = seeded(epoch_seed(self.params.seed, self.run.next_epoch()));
        let order = shuffled(&mut rng, train.len());
        let loss_fn = SmoothL1LossConfig::new().init();
        let ad = self.run.autodiff_device().clone();
        let (plan, params) = (&self.plan, &self.params);
        self.run.epoch(
            &order,
            params.batch,
            params.epochs,
            |step, total| learning_rate(params, step, total),
            |model, _, chunk| {
                let (x, t) = batch(train, chunk, plan, params, Some(&mut rng), &ad);
                loss_fn.forward_with_reduction(model.forward(x), t, Reduction::Mean)
            },
            each_step,
            |model, device| validate(model, val, plan, params, device),
        )
    }
}

/// Trains `model` for `params.epochs`, calling `each_epoch` after every epoch (to print, save
/// a checkpoint, or stop by returning false) and `each_step(step, total, loss)` per step.
#[allow(clippy::too_many_arguments)]
pub fn train(
    model: AttentionModel,
    plan: &Plan,
    train: &[Example],
    val: &[Example],
    params: &TrainParams,
    device: &Device,
    mut each_step: impl FnMut(usize, usize, f64),
    mut each_epoch: impl FnMut(&AttentionModel, &EpochReport) -> bool,
) -> AttentionModel {
    let mut t = Trainer::new(model, plan, params, device);
    while t.progress().epochs_done < params.epochs {
        let report = t.epoch(train, val, &mut each_step);
        if !each_epoch(&t.model(), &report) {
            break;
        }
    }
    t.model()
}
