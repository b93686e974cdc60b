//! Training the attention model with the paper's recipe: Smooth L1 loss against the
//! aggregator's maps, AdamW (lr 3e-4, weight decay 5e-5, epsilon 1e-8 as PyTorch), a cosine
//! learning-rate schedule with a short warm-up, batch 16, horizontal flip and YOLOv7's HSV
//! jitter; validation per epoch with KLD, CC, NSS and SIM; a checkpoint per epoch.

use crate::config::Plan;
pub use crate::examples::{batch, Example, TrainParams};
use crate::model::AttentionModel;
pub use crate::validation::{validate, ScoreSum, Validation};
use burn::nn::loss::{Reduction, SmoothL1LossConfig};
use burn::tensor::{Device, Tensor};
use gazeflow_nn::adamw::{AdamW, Recipe, RunShape};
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

/// The attention model's recipe: its crop and map sizes and its numbers.
#[derive(Debug, Clone)]
pub struct AttentionRecipe {
    /// The input and map sizes.
    pub plan: Plan,
    /// The numbers and the augmentation.
    pub params: TrainParams,
}

impl Recipe for AttentionRecipe {
    type Model = AttentionModel;
    type Example = Example;
    type Validation = Validation;

    fn shape(&self) -> RunShape {
        let p = &self.params;
        RunShape {
            epochs: p.epochs,
            batch: p.batch,
            seed: p.seed,
            weight_decay: p.weight_decay,
        }
    }

    fn learning_rate(&self, step: usize, total: usize) -> f64 {
        learning_rate(&self.params, step, total)
    }

    /// Smooth L1 against the maps; the epoch's generator, after the order, flips and jitters
    /// each example in turn.
    fn loss(
        &self,
        model: &AttentionModel,
        train: &[Example],
        chunk: &[usize],
        _: usize,
        rng: &mut Rng,
        _: u64,
        device: &Device,
    ) -> Tensor<1> {
        let (x, t) = batch(train, chunk, &self.plan, &self.params, Some(rng), device);
        let loss = SmoothL1LossConfig::new().init();
        loss.forward_with_reduction(model.forward(x), t, Reduction::Mean)
    }

    fn validate(&self, model: &AttentionModel, val: &[Example], device: &Device) -> Validation {
        validate(model, val, &self.plan, &self.params, device)
    }
}

/// A training run in progress: the attention model being optimised (AdamW) with its recipe.
pub type Trainer = AdamW<AttentionRecipe>;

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
    let recipe = AttentionRecipe {
        plan: *plan,
        params: params.clone(),
    };
    let mut t = Trainer::new(model, recipe, device);
    while t.progress().epochs_done < params.epochs {
        let report = t.epoch(train, val, &mut each_step);
        if !each_epoch(&t.model(), &report) {
            break;
        }
    }
    t.model()
}
