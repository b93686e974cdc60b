//! Training the attention model with the paper's recipe: Smooth L1 loss against the
//! aggregator's maps, AdamW (lr 3e-4, weight decay 5e-5, epsilon 1e-8 as PyTorch), a cosine
//! learning-rate schedule with a short warm-up, batch 16, horizontal flip and YOLOv7's HSV
//! jitter; validation per epoch with KLD, CC, NSS and SIM; a checkpoint per epoch.

use crate::config::Plan;
pub use crate::examples::{batch, Example, TrainParams};
use crate::model::AttentionModel;
pub use crate::validation::{validate, ScoreSum, Validation};
use burn::module::Module;
use burn::nn::loss::{Reduction, SmoothL1LossConfig};
use burn::optim::{AdamWConfig, GradientsParams};
use burn::tensor::Device;
use gazeflow_nn::augment::{below, seeded};
use std::path::Path;

/// The learning rate at `step` of `total`: linear warm-up, then cosine down to 1% of the peak.
pub fn learning_rate(p: &TrainParams, step: usize, total: usize) -> f64 {
    gazeflow_nn::schedule::warmup_cosine(p.lr, p.warmup_steps, step, total)
}

/// One epoch's outcome.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct EpochReport {
    /// Epoch number (1-based).
    pub epoch: usize,
    /// Mean training loss.
    pub train_loss: f64,
    /// Validation scores.
    pub val: Validation,
    /// Training examples per second.
    pub examples_per_s: f64,
    /// Learning rate at the epoch's end.
    pub lr: f64,
}

pub use gazeflow_nn::schedule::Progress;

type Optim = burn::optim::ModuleOptimizer;

pub use gazeflow_nn::checkpoint::OptimizerFileError;

/// A training run in progress: the model on the autodiff device, AdamW's moments and the
/// schedule position, so it can stop after any epoch and resume bit for bit (every epoch draws
/// its order and augmentation from a generator seeded by the run's seed and the epoch).
pub struct Trainer {
    model: AttentionModel,
    optim: Optim,
    params: TrainParams,
    plan: Plan,
    progress: Progress,
    device: Device,
    ad: Device,
}

impl Trainer {
    /// Starts training `model` from its current weights.
    pub fn new(model: AttentionModel, plan: &Plan, params: &TrainParams, device: &Device) -> Self {
        let ad = device.clone().autodiff();
        let optim = AdamWConfig::new()
            .with_weight_decay(params.weight_decay)
            .with_epsilon(1e-8)
            .init();
        Self {
            model: model.fork(&ad).train(),
            optim,
            params: params.clone(),
            plan: *plan,
            progress: Progress::default(),
            device: device.clone(),
            ad,
        }
    }

    /// Continues a run: the optimiser state saved by [`Trainer::save_optimizer`] and where it stood.
    pub fn resume(
        mut self,
        optimizer: &Path,
        progress: Progress,
    ) -> Result<Self, OptimizerFileError> {
        self.optim = self
            .optim
            .load(optimizer)
            .map_err(|source| OptimizerFileError {
                path: optimizer.display().to_string(),
                source,
            })?;
        self.progress = progress;
        Ok(self)
    }

    /// Where the run stands.
    pub fn progress(&self) -> Progress {
        self.progress
    }

    /// Total steps of the whole run over `n` examples.
    pub fn total_steps(&self, n: usize) -> usize {
        n.div_ceil(self.params.batch.max(1)) * self.params.epochs
    }

    /// The model as it is now, in inference mode on the plain device.
    pub fn model(&self) -> AttentionModel {
        self.model.valid()
    }

    /// Writes AdamW's state (moments and step counts) for [`Trainer::resume`].
    pub fn save_optimizer(&self, path: &Path) -> Result<(), OptimizerFileError> {
        self.optim.save(path).map_err(|source| OptimizerFileError {
            path: path.display().to_string(),
            source,
        })
    }

    /// One pass over `train` (shuffled, augmented), then validation on `val`; `each_step(step,
    /// total, loss)` after every optimiser step.
    pub fn epoch(
        &mut self,
        train: &[Example],
        val: &[Example],
        mut each_step: impl FnMut(usize, usize, f64),
    ) -> EpochReport {
        let started = std::time::Instant::now();
        let epoch = self.progress.epochs_done + 1;
        let total = self.total_steps(train.len());
        let mut rng = seeded(
            self.params
                .seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(epoch as u64),
        );
        let mut order: Vec<usize> = (0..train.len()).collect();
        for i in (1..order.len()).rev() {
            order.swap(i, below(&mut rng, i + 1));
        }
        let loss_fn = SmoothL1LossConfig::new().init();
        let mut sum = 0.0;
        let mut lr = self.params.lr;
        for chunk in order.chunks(self.params.batch.max(1)) {
            let (x, t) = batch(
                train,
                chunk,
                &self.plan,
                &self.params,
                Some(&mut rng),
                &self.ad,
            );
            let loss = loss_fn.forward_with_reduction(self.model.forward(x), t, Reduction::Mean);
            let l: f32 = loss.clone().into_scalar();
            sum += l as f64 * chunk.len() as f64;
            let grads = GradientsParams::from_grads(loss.backward(), &self.model);
            lr = learning_rate(&self.params, self.progress.step, total);
            self.model = self.optim.step(lr, self.model.clone(), grads);
            self.progress.step += 1;
            each_step(self.progress.step, total, l as f64);
        }
        let secs = started.elapsed().as_secs_f64();
        self.progress.epochs_done = epoch;
        let valid = self.model.valid();
        EpochReport {
            epoch,
            train_loss: sum / train.len().max(1) as f64,
            val: validate(&valid, val, &self.plan, &self.params, &self.device),
            examples_per_s: train.len() as f64 / secs.max(1e-9),
            lr,
        }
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
