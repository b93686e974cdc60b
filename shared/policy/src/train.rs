//! Training the policy: MSE on the normalised (steering, speed), AdamW (lr 1e-3, weight decay
//! 1e-4, epsilon 1e-8) with a linear warm-up and a cosine decay to 1% of the peak, batch 32,
//! flip and colour jitter; validation per epoch with the error of each output in its own unit.
//! The recipe is ours: the paper names only the loss.

use crate::config::PolicyConfig;
pub use crate::examples::{batch, budget_subset, Augment, Example};
use crate::model::PolicyModel;
use burn::nn::loss::{MseLoss, Reduction};
use burn::tensor::{Device, Tensor};
use gazeflow_nn::adamw::{AdamW, Augmentation, Recipe};
use gazeflow_nn::augment::Rng;
pub use gazeflow_nn::checkpoint::OptimizerFileError;
pub use gazeflow_nn::optimise::ModelTrainer;

/// How to train: AdamW's numbers and the policy's augmentation.
pub type TrainParams = gazeflow_nn::adamw::TrainParams<Augment>;

impl Augmentation for Augment {
    /// Our recipe (the paper names only the loss).
    fn defaults() -> TrainParams {
        TrainParams {
            epochs: 30,
            batch: 32,
            lr: 1e-3,
            weight_decay: 1e-4,
            warmup_steps: 100,
            seed: 0,
            augment: Augment::default(),
        }
    }
}

/// The learning rate at `step` of `total`: linear warm-up (at most a quarter of the run, for
/// the short runs of small budgets), then cosine down to 1% of the peak.
pub fn learning_rate(p: &TrainParams, step: usize, total: usize) -> f64 {
    gazeflow_nn::schedule::warmup_cosine(p.lr, p.warmup_steps.min(total / 4), step, total)
}

/// Prediction error on held-out examples.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Validation {
    /// MSE of both outputs in training units (the loss; the paper's measure).
    pub mse: f64,
    /// MSE of steering, rad².
    pub steering_mse: f64,
    /// MSE of speed, (m/s)².
    pub speed_mse: f64,
}

/// The error of `model` on `examples` (no augmentation), in batches of `batch`.
pub fn validate(
    model: &PolicyModel,
    cfg: &PolicyConfig,
    examples: &[Example],
    batch_size: usize,
    device: &Device,
) -> Validation {
    let (mut norm, mut steer, mut speed) = (0.0f64, 0.0f64, 0.0f64);
    let idx: Vec<usize> = (0..examples.len()).collect();
    for chunk in idx.chunks(batch_size.max(1)) {
        let (x, _) = batch(examples, chunk, cfg, None, device);
        let out: Vec<f32> = model
            .forward(x)
            .into_data()
            .try_to_vec::<f32>()
            .unwrap_or_default();
        for (k, &i) in chunk.iter().enumerate() {
            let ex = &examples[i];
            let y = [out[2 * k], out[2 * k + 1]];
            let t = cfg.output.normalise(ex.steering, ex.speed);
            norm += ((y[0] - t[0]).powi(2) + (y[1] - t[1]).powi(2)) as f64 / 2.0;
            let (s, v) = cfg.output.denormalise(y);
            steer += ((s - ex.steering) as f64).powi(2);
            speed += ((v - ex.speed) as f64).powi(2);
        }
    }
    let n = examples.len().max(1) as f64;
    Validation {
        mse: norm / n,
        steering_mse: steer / n,
        speed_mse: speed / n,
    }
}

/// One epoch's outcome: its held-out error beside the loss, speed and learning rate.
pub type EpochReport = gazeflow_nn::optimise::EpochReport<Validation>;

pub use gazeflow_nn::schedule::Progress;

/// The policy's recipe is its configuration (input size, marks, output scale) with MSE.
impl Recipe for PolicyConfig {
    type Model = PolicyModel;
    type Example = Example;
    type Validation = Validation;
    type Augment = Augment;

    fn learning_rate(&self, p: &TrainParams, step: usize, total: usize) -> f64 {
        learning_rate(p, step, total)
    }

    /// MSE on the normalised outputs; each batch's augmentation has its own seed from the
    /// epoch's and its place in the epoch.
    fn loss(
        &self,
        p: &TrainParams,
        model: &PolicyModel,
        train: &[Example],
        chunk: &[usize],
        (k, seed): (usize, u64),
        _: &mut Rng,
        device: &Device,
    ) -> Tensor<1> {
        let aug = Some((p.augment, seed ^ ((k as u64) << 40)));
        let (x, t) = batch(train, chunk, self, aug, device);
        MseLoss::new().forward(model.forward(x), t, Reduction::Mean)
    }

    fn validate(
        &self,
        p: &TrainParams,
        model: &PolicyModel,
        val: &[Example],
        device: &Device,
    ) -> Validation {
        validate(model, self, val, p.batch, device)
    }
}

/// A run in progress: the policy being optimised (AdamW) with its recipe; every epoch draws
/// its order and augmentation from the run's seed and the epoch, so a run stopped after any
/// epoch resumes bit for bit.
pub type Trainer = AdamW<PolicyConfig>;
