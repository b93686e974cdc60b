//! A detector's training run in epochs: each epoch draws its order and augmentation from a
//! generator seeded by the run's seed and the epoch number (so a resumed run goes on exactly as
//! an uninterrupted one), builds batches of augmented samples (Mosaic or letterbox + affine,
//! flip, HSV), steps the recipe's SGD at the schedule's learning rate, and scores the averaged
//! weights on held-out samples with COCO mAP.

use gazeflow_detect::assign::Target;
use gazeflow_detect::augment::{augment, AugmentParams, Sample};
use gazeflow_detect::decode::DecodeOptions;
use gazeflow_detect::infer::{batch, FrameDetector};
use gazeflow_detect::map::{mean_ap, ImageResult, MeanAp, Truth};
use gazeflow_detect::train::{learning_rate, TrainParams, Trainer};
use gazeflow_detect::{Detector, DetectorConfig};
use gazeflow_nn::augment::seeded;
use gazeflow_nn::optimise::shuffled;
use gazeflow_nn::optimise::ModelTrainer;
use serde::{Deserialize, Serialize};

/// How a run trains.
#[derive(Debug, Clone, PartialEq)]
pub struct RunParams {
    /// Epochs of the whole run.
    pub epochs: usize,
    /// Samples per step.
    pub batch: usize,
    /// Seed of the order and the augmentation.
    pub seed: u64,
    /// Augmentation (Mosaic on or off).
    pub augment: AugmentParams,
    /// The optimiser's recipe.
    pub recipe: TrainParams,
}

/// Where a run stands, saved after every epoch for `--resume` (the one definition every
/// trainer uses).
pub use gazeflow_nn::schedule::Progress;

/// The training loss of an epoch, averaged over its steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EpochLoss {
    /// CIoU box part.
    pub boxes: f64,
    /// Objectness part.
    pub objectness: f64,
    /// Class part.
    pub classes: f64,
    /// Their sum, times the batch size (what the optimiser saw).
    pub total: f64,
}

/// Steps of one epoch over `n` samples.
pub fn steps_per_epoch(n: usize, batch: usize) -> usize {
    n.div_ceil(batch.max(1))
}

/// The targets of a batch of samples (objects of classes the model does not have are left
/// out).
pub fn targets(samples: &[Sample], classes: usize) -> Vec<Target> {
    samples
        .iter()
        .enumerate()
        .flat_map(|(image, s)| {
            s.objects
                .iter()
                .filter(|(c, _)| *c < classes)
                .map(move |&(class, bbox)| Target { image, class, bbox })
        })
        .collect()
}

/// The augmented samples `chunk` of `pool` (positions `first..` of the epoch), on every core.
/// Each sample draws from its own generator, seeded by the epoch and its position, so the
/// result does not depend on how the work is split.
fn augment_batch(
    pool: &[Sample],
    chunk: &[usize],
    first: usize,
    epoch_seed: u64,
    size: [usize; 2],
    params: &AugmentParams,
) -> Vec<Sample> {
    let one = |k: usize, i: usize| {
        let mut rng =
            seeded(epoch_seed ^ ((first + k) as u64 + 1).wrapping_mul(0xbf58_476d_1ce4_e5b9));
        augment(pool, i, size, params, &mut rng)
    };
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(chunk.len().max(1));
    if threads <= 1 {
        return chunk.iter().enumerate().map(|(k, &i)| one(k, i)).collect();
    }
    let per = chunk.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = chunk
            .chunks(per)
            .enumerate()
            .map(|(t, part)| {
                let one = &one;
                scope.spawn(move || {
                    part.iter()
                        .enumerate()
                        .map(|(k, &i)| one(t * per + k, i))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    })
}

/// One epoch over `pool`: `each_step(step, total_steps, loss)` after every step. Returns the
/// mean loss; the trainer's progress moves on by the epoch and its steps.
pub fn train_epoch(
    trainer: &mut Trainer,
    pool: &[Sample],
    cfg: &DetectorConfig,
    run: &RunParams,
    device: &gazeflow_nn::Device,
    mut each_step: impl FnMut(usize, usize, f64),
) -> EpochLoss {
    let epoch = trainer.progress().epochs_done;
    let spe = steps_per_epoch(pool.len(), run.batch);
    let total = spe * run.epochs;
    let order = shuffled(
        &mut seeded(run.seed ^ (epoch as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15)),
        pool.len(),
    );
    let epoch_seed = run.seed ^ (epoch as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    let mut sum = EpochLoss::default();
    for (b, chunk) in order.chunks(run.batch.max(1)).enumerate() {
        let first = b * run.batch.max(1);
        let samples = augment_batch(pool, chunk, first, epoch_seed, cfg.input, &run.augment);
        let refs: Vec<&Sample> = samples.iter().collect();
        let x = batch(&refs, device);
        let lr = learning_rate(&run.recipe, trainer.progress().step, spe, run.epochs);
        let l = trainer.step(x, &targets(&samples, cfg.classes), lr);
        let total_loss = f64::from(l.total.into_scalar::<f32>());
        sum.boxes += f64::from(l.boxes);
        sum.objectness += f64::from(l.objectness);
        sum.classes += f64::from(l.classes);
        sum.total += total_loss;
        each_step(trainer.progress().step, total, total_loss);
    }
    trainer.end_epoch();
    let n = spe.max(1) as f64;
    EpochLoss {
        boxes: sum.boxes / n,
        objectness: sum.objectness / n,
        classes: sum.classes / n,
        total: sum.total / n,
    }
}

/// COCO mAP of `model` on `samples` (their objects are the truth), `batch_size` at a time,
/// with the evaluation thresholds (score 0.001, NMS IoU 0.65, 100 boxes).
pub fn score(
    model: &Detector,
    cfg: &DetectorConfig,
    samples: &[Sample],
    batch_size: usize,
    device: &gazeflow_nn::Device,
) -> Result<MeanAp, crate::LearnError> {
    let det = FrameDetector::new(
        model.clone(),
        cfg.clone(),
        device.clone(),
        DecodeOptions::EVALUATION,
    );
    let mut images = Vec::with_capacity(samples.len());
    for chunk in samples.chunks(batch_size.max(1)) {
        let refs: Vec<&Sample> = chunk.iter().collect();
        for (s, detections) in chunk.iter().zip(det.detect(&refs)?) {
            images.push(ImageResult {
                truth: s
                    .objects
                    .iter()
                    .map(|&(class, bbox)| Truth { bbox, class })
                    .collect(),
                detections,
            });
        }
    }
    Ok(mean_ap(&images, cfg.classes))
}
