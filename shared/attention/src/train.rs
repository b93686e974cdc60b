//! Training the attention model with the paper's recipe: Smooth L1 loss against the
//! aggregator's maps, AdamW (lr 3e-4, weight decay 5e-5, epsilon 1e-8 as PyTorch), a cosine
//! learning-rate schedule with a short warm-up, batch 16, horizontal flip and YOLOv7's HSV
//! jitter; validation per epoch with KLD, CC, NSS and SIM; a checkpoint per epoch.

use crate::config::Plan;
pub use crate::examples::{batch, Augment, Example, TrainParams};
use crate::model::AttentionModel;
pub use crate::validation::{validate, ScoreSum, Validation};
use burn::nn::loss::{Reduction, SmoothL1LossConfig};
use burn::tensor::{Device, Tensor};
use gazeflow_nn::adamw::{AdamW, Recipe};
use gazeflow_nn::augment::Rng;
pub use gazeflow_nn::checkpoint::OptimizerFileError;
pub use gazeflow_nn::optimise::ModelTrainer;
pub use gazeflow_nn::schedule::Progress;

/// The learning rate at `step` of `total`: linear warm-up, then cosine down to 1% of the peak.
pub fn learning_rate(p: &TrainParams, step: usize, total: usize) -> f64 {
    gazeflow_nn::schedule::warmup_cosine(p.lr, p.warmup_steps, step, total)
}

/// One epoch's outcome: its validation scores beside the loss, speed and learning rate.
pub type EpochReport = gazeflow_nn::optimise::EpochReport<Validation>;

/// The attention model's recipe is its plan (the crop and map sizes) with the paper's loss.
impl Recipe for Plan {
    type Model = AttentionModel;
    type Example = Example;
    type Validation = Validation;
    type Augment = Augment;

    fn learning_rate(&self, p: &TrainParams, step: usize, total: usize) -> f64 {
        learning_rate(p, step, total)
    }

    /// Smooth L1 against the maps; the epoch's generator, after the order, flips and jitters
    /// each example in turn.
    fn loss(
        &self,
        p: &TrainParams,
        model: &AttentionModel,
        train: &[Example],
        chunk: &[usize],
        _: (usize, u64),
        rng: &mut Rng,
        device: &Device,
    ) -> Tensor<1> {
        let (x, t) = batch(train, chunk, self, p, Some(rng), device);
        let loss = SmoothL1LossConfig::new().init();
        loss.forward_with_reduction(model.forward(x), t, Reduction::Mean)
    }

    fn validate(
        &self,
        p: &TrainParams,
        model: &AttentionModel,
        val: &[Example],
        device: &Device,
    ) -> Validation {
        validate(model, val, self, p, device)
    }
}

/// A training run in progress: the attention model being optimised (AdamW) with its recipe.
pub type Trainer = AdamW<Plan>;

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
    let mut t = Trainer::new(model, *plan, params.clone(), device);
    while t.progress().epochs_done < params.epochs {
        let report = t.epoch(train, val, &mut each_step);
        if !each_epoch(&t.model(), &report) {
            break;
        }
    }
    t.model()
}
