//! One optimiser step of the paper's recipe (YOLOv7's `hyp.scratch.custom.yaml`): SGD with
//! Nesterov momentum 0.937, learning rate 1e-2 warmed up linearly over 3 epochs then on a
//! cosine down to `lrf` (0.1) of it, weight decay 5e-4 on convolution weights only (the
//! reference's parameter groups: not on biases, batch norms or the implicit terms), and an
//! exponential moving average of the weights (decay 0.9999, ramped as `1 - exp(-updates /
//! 2000)`) that is what gets validated and saved.
//!
//! Differences from the reference, on purpose: the decay is applied to the weights after each
//! step (decoupled) rather than through the momentum, because burn's SGD has one parameter
//! group; momentum and the bias learning rate are not warmed up.

use crate::assign::Target;
use crate::loss::{loss, Loss};
use crate::{Detector, DetectorConfig};
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::optim::momentum::MomentumConfig;
use burn::optim::SgdConfig;
use burn::tensor::{Device, Tensor};
use gazeflow_nn::checkpoint::OptimizerFileError;
pub use gazeflow_nn::optimise::ModelTrainer;
use gazeflow_nn::optimise::Optimised;
pub use gazeflow_nn::schedule::Progress;
use std::collections::HashMap;
use std::path::Path;

/// The recipe's numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainParams {
    /// Peak learning rate.
    pub lr: f64,
    /// Final learning rate as a fraction of the peak.
    pub lrf: f64,
    /// Nesterov momentum.
    pub momentum: f64,
    /// Weight decay of convolution weights.
    pub weight_decay: f64,
    /// Warm-up length in epochs.
    pub warmup_epochs: f64,
    /// EMA decay (before its ramp).
    pub ema_decay: f64,
}

impl Default for TrainParams {
    fn default() -> Self {
        Self {
            lr: 1e-2,
            lrf: 0.1,
            momentum: 0.937,
            weight_decay: 5e-4,
            warmup_epochs: 3.0,
            ema_decay: 0.9999,
        }
    }
}

/// The learning rate at `step` of a run of `epochs` with `steps_per_epoch`: linear warm-up
/// over `warmup_epochs` (at least 100 steps, as the reference's minimum of 1000 is more than a
/// CPU run has), then the reference's one-cycle cosine from `lr` to `lr * lrf` by epoch.
pub fn learning_rate(p: &TrainParams, step: usize, steps_per_epoch: usize, epochs: usize) -> f64 {
    let spe = steps_per_epoch.max(1);
    let epoch = (step / spe) as f64;
    let cosine = ((1.0 - (epoch * std::f64::consts::PI / epochs.max(1) as f64).cos()) / 2.0)
        * (p.lrf - 1.0)
        + 1.0;
    let target = p.lr * cosine;
    let warmup = ((p.warmup_epochs * spe as f64).round() as usize).max(100.min(spe * epochs));
    if step < warmup {
        target * (step + 1) as f64 / warmup as f64
    } else {
        target
    }
}

/// Tensors of a module by parameter id (weights and batch-norm statistics alike).
fn tensors<M: Module>(m: &M) -> HashMap<ParamId, Tensor<1>> {
    struct Collect(HashMap<ParamId, Tensor<1>>);
    impl ModuleVisitor for Collect {
        fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
            let t = p.val();
            let n = t.shape().num_elements();
            self.0.insert(p.id, t.reshape([n]));
        }
    }
    let mut c = Collect(HashMap::new());
    m.visit(&mut c);
    c.0
}

/// The averaged weights.
#[derive(Debug, Clone)]
pub struct Ema {
    model: Detector,
    updates: usize,
    decay: f64,
}

impl Ema {
    /// Starts averaging at `model`.
    pub fn new(model: Detector, decay: f64) -> Self {
        Self {
            model,
            updates: 0,
            decay,
        }
    }

    /// Moves the average towards `model` (same parameter ids, inference mode).
    pub fn update(&mut self, model: &Detector) {
        self.updates += 1;
        let d = self.decay * (1.0 - (-(self.updates as f64) / 2000.0).exp());
        struct Blend {
            current: HashMap<ParamId, Tensor<1>>,
            d: f32,
        }
        impl ModuleMapper for Blend {
            fn map_float<const D: usize>(&mut self, p: Param<Tensor<D>>) -> Param<Tensor<D>> {
                let Some(cur) = self.current.get(&p.id) else {
                    return p;
                };
                let d = self.d;
                let cur = cur.clone();
                p.map(|avg| {
                    let shape = avg.shape();
                    avg * d + cur.reshape(shape) * (1.0 - d)
                })
            }
        }
        let mut blend = Blend {
            current: tensors(model),
            d: d as f32,
        };
        self.model = self.model.clone().map(&mut blend);
    }

    /// The averaged detector.
    pub fn model(&self) -> &Detector {
        &self.model
    }

    /// Averages taken so far.
    pub fn updates(&self) -> usize {
        self.updates
    }
}

/// Decoupled weight decay on the convolution weights (4-D tensors named `weight`).
fn decay_conv_weights(model: Detector, factor: f32) -> Detector {
    struct Decay {
        path: Vec<String>,
        factor: f32,
    }
    impl ModuleMapper for Decay {
        fn enter_module(&mut self, name: &str, _c: &str) {
            self.path.push(name.to_string());
        }
        fn exit_module(&mut self, _name: &str, _c: &str) {
            self.path.pop();
        }
        fn map_float<const D: usize>(&mut self, p: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let in_conv = self.path.iter().rev().nth(1).is_some_and(|s| s == "conv");
            if D == 4 && in_conv && self.path.last().is_some_and(|s| s == "weight") {
                let f = self.factor;
                // Outside the autodiff graph: the decayed weight is a fresh leaf, not an op
                // the next step's backward would walk into.
                p.map(|w| (w.inner() * f).autodiff().require_grad())
            } else {
                p
            }
        }
    }
    model.map(&mut Decay {
        path: Vec::new(),
        factor,
    })
}

/// A detector being trained: the model being optimised (SGD with Nesterov momentum), the
/// average of its weights and the recipe.
pub struct Trainer {
    run: Optimised<Detector>,
    ema: Ema,
    params: TrainParams,
    cfg: DetectorConfig,
}

impl ModelTrainer for Trainer {
    type Model = Detector;

    fn optimised(&self) -> &Optimised<Detector> {
        &self.run
    }
}

impl Trainer {
    /// Starts from `model`'s weights on `device` (its autodiff twin runs the steps).
    pub fn new(
        model: Detector,
        cfg: &DetectorConfig,
        params: &TrainParams,
        device: &Device,
    ) -> Self {
        let optim = SgdConfig::new()
            .with_momentum(Some(
                MomentumConfig::new()
                    .with_momentum(params.momentum)
                    .with_dampening(0.0)
                    .with_nesterov(true),
            ))
            .init();
        Self {
            ema: Ema::new(model.valid(), params.ema_decay),
            run: Optimised::new(model, optim, device),
            params: params.clone(),
            cfg: cfg.clone(),
        }
    }

    /// One step on the batch `x` (`[n, channels, h, w]` on any device) with its objects.
    pub fn step(&mut self, x: Tensor<4>, targets: &[Target], lr: f64) -> Loss {
        let x = x.to_device(self.run.autodiff_device());
        let out = self.run.training().forward(x);
        let l = loss(&out, targets, &self.cfg);
        let total = l.total.clone().detach();
        self.run.step(l.total, lr);
        let factor = 1.0 - (lr * self.params.weight_decay) as f32;
        self.run.map(|m| decay_conv_weights(m, factor));
        self.ema.update(&self.run.model());
        Loss { total, ..l }
    }

    /// The averaged weights, in inference mode: what is validated and saved.
    pub fn ema(&self) -> &Detector {
        self.ema.model()
    }

    /// Updates the EMA has taken (one per step).
    pub fn ema_updates(&self) -> usize {
        self.ema.updates()
    }

    /// Marks an epoch finished.
    pub fn end_epoch(&mut self) {
        self.run.end_epoch();
    }

    /// Continues a run that stopped at `progress`: `self` was made from the raw weights saved
    /// then; `ema` is the average saved beside them (one update a step) and `optimizer` the file
    /// [`Trainer::save_optimizer`] wrote.
    pub fn resume(
        mut self,
        ema: Detector,
        optimizer: &Path,
        progress: Progress,
    ) -> Result<Self, OptimizerFileError> {
        self.run = self.run.resume(optimizer, progress)?;
        // The average blends parameters by id, and the two files were loaded apart: its values
        // go into a copy of the raw model, so both share the raw model's ids.
        let ema = self.run.training().clone().load_record(ema.into_record());
        self.ema = Ema {
            model: ema.valid(),
            updates: progress.step,
            decay: self.params.ema_decay,
        };
        Ok(self)
    }
}
