//! Training the policy: MSE on the normalised (steering, speed), AdamW (lr 1e-3, weight decay
//! 1e-4, epsilon 1e-8) with a linear warm-up and a cosine decay to 1% of the peak, batch 32,
//! flip and colour jitter; validation per epoch with the error of each output in its own unit.
//! The recipe is ours: the paper names only the loss.

use crate::config::PolicyConfig;
pub use crate::examples::{batch, budget_subset, Augment, Example};
use crate::model::PolicyModel;
use burn::nn::loss::{MseLoss, Reduction};
use burn::optim::AdamWConfig;
use burn::tensor::Device;
use gazeflow_nn::augment::seeded;
pub use gazeflow_nn::checkpoint::OptimizerFileError;
pub use gazeflow_nn::optimise::ModelTrainer;
use gazeflow_nn::optimise::{epoch_seed, shuffled, total_steps, Optimised};
use std::path::Path;

/// How to train.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainParams {
    /// Passes over the training examples.
    pub epochs: usize,
    /// Examples per step.
    pub batch: usize,
    /// Peak learning rate.
    pub lr: f64,
    /// AdamW weight decay.
    pub weight_decay: f32,
    /// Steps of linear warm-up.
    pub warmup_steps: usize,
    /// Seed of the order and the augmentation.
    pub seed: u64,
    /// Augmentation.
    pub augment: Augment,
}

impl Default for TrainParams {
    fn default() -> Self {
        Self {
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

/// A run in progress: the model being optimised (AdamW) and its recipe; every epoch draws its
/// order and augmentation from the run's seed and the epoch, so a run stopped after any epoch
/// resumes bit for bit.
pub struct Trainer {
    run: Optimised<PolicyModel>,
    cfg: PolicyConfig,
    params: TrainParams,
}

impl ModelTrainer for Trainer {
    type Model = PolicyModel;

    fn optimised(&self) -> &Optimised<PolicyModel> {
        &self.run
    }
}

impl Trainer {
    /// Starts training `model` from its current weights.
    pub fn new(
        model: PolicyModel,
        cfg: &PolicyConfig,
        params: &TrainParams,
        device: &Device,
    ) -> Self {
        let optim = AdamWConfig::new()
            .with_weight_decay(params.weight_decay)
            .with_epsilon(1e-8)
            .init();
        Self {
            run: Optimised::new(model, optim, device),
            cfg: cfg.clone(),
            params: params.clone(),
        }
    }

    /// Continues a run from the optimiser state of [`Trainer::save_optimizer`].
    pub fn resume(
        mut self,
        optimizer: &Path,
        progress: Progress,
    ) -> Result<Self, OptimizerFileError> {
        self.run = self.run.resume(optimizer, progress)?;
        Ok(self)
    }

    /// Steps of the whole run over `n` examples.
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
        // The epoch's seed orders it; each batch's augmentation has a seed of its own from it.
        let seed = epoch_seed(self.params.seed, self.run.next_epoch());
        let order = shuffled(&mut seeded(seed), train.len());
        let ad = self.run.autodiff_device().clone();
        let (cfg, params) = (&self.cfg, &self.params);
        self.run.epoch(
            &order,
            params.batch,
            params.epochs,
            |step, total| learning_rate(params, step, total),
            |model, k, chunk| {
                let aug = Some((params.augment, seed ^ ((k as u64) << 40)));
                let (x, t) = batch(train, chunk, cfg, aug, &ad);
                MseLoss::new().forward(model.forward(x), t, Reduction::Mean)
            },
            each_step,
            |model, device| validate(model, cfg, val, params.batch, device),
        )
    }
}
