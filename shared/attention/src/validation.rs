//! Held-out scores: the four metrics and the loss, averaged over examples. The model and the
//! baselines (any map at all) go through the same sums, so their numbers compare.

use crate::config::Plan;
use crate::examples::{batch, Example, TrainParams};
use crate::model::AttentionModel;
use burn::tensor::Device;
use gazeflow_saliency::{scores, Map};

/// Mean validation scores.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Validation {
    /// Mean Smooth L1 loss (beta 1) of the map in 0..1 over the frame's pixels.
    pub loss: f64,
    /// Mean KLD.
    pub kld: f64,
    /// Mean CC.
    pub cc: f64,
    /// Mean NSS over examples with fixations.
    pub nss: f64,
    /// Mean SIM.
    pub sim: f64,
}

/// Running sums over examples; [`ScoreSum::mean`] gives the [`Validation`].
#[derive(Debug, Clone, Default)]
pub struct ScoreSum {
    sum: Validation,
    n: usize,
    n_nss: usize,
}

impl ScoreSum {
    /// Adds one predicted map (0..1) against its recorded map (0..1), both `size` (width,
    /// height), with the recording's fixations. Pairs the metrics cannot score (a map of the
    /// wrong size) are left out of every mean.
    pub fn add(
        &mut self,
        pred: &[f32],
        gt: &[f32],
        (width, height): (usize, usize),
        fixations: &[(usize, usize)],
    ) {
        let map = |values| Map {
            width,
            height,
            values,
        };
        let Ok(s) = scores(&map(pred), &map(gt), fixations) else {
            return;
        };
        self.sum.loss += smooth_l1(pred, gt);
        self.sum.kld += s.kld;
        self.sum.cc += s.cc;
        self.sum.sim += s.sim;
        if let Some(x) = s.nss {
            self.sum.nss += x;
            self.n_nss += 1;
        }
        self.n += 1;
    }

    /// The means (zeros before anything was added).
    pub fn mean(&self) -> Validation {
        let k = self.n.max(1) as f64;
        Validation {
            loss: self.sum.loss / k,
            kld: self.sum.kld / k,
            cc: self.sum.cc / k,
            nss: self.sum.nss / self.n_nss.max(1) as f64,
            sim: self.sum.sim / k,
        }
    }
}

/// Mean Smooth L1 (beta 1), as the training loss measures a pixel.
fn smooth_l1(pred: &[f32], gt: &[f32]) -> f64 {
    let sum: f64 = pred
        .iter()
        .zip(gt)
        .map(|(a, b)| {
            let d = (a - b).abs() as f64;
            if d < 1.0 {
                0.5 * d * d
            } else {
                d - 0.5
            }
        })
        .sum();
    sum / gt.len().max(1) as f64
}

/// Scores `model` on `examples` (no augmentation, inference mode): its output clamped to 0..1
/// and cut to the frame's part of the padded input, as the node publishes it.
pub fn validate(
    model: &AttentionModel,
    examples: &[Example],
    plan: &Plan,
    params: &TrainParams,
    device: &Device,
) -> Validation {
    let (sw, sh) = plan.scaled;
    let (pw, _) = plan.padded;
    let mut sums = ScoreSum::default();
    let idx: Vec<usize> = (0..examples.len()).collect();
    for chunk in idx.chunks(params.batch.max(1)) {
        let (x, _) = batch(examples, chunk, plan, params, None, device);
        let Ok(out) = model.forward(x).into_data().try_to_vec::<f32>() else {
            continue;
        };
        let per = out.len() / chunk.len();
        for (b, &i) in chunk.iter().enumerate() {
            let plane = &out[b * per..(b + 1) * per];
            let pred: Vec<f32> = (0..sh)
                .flat_map(|y| plane[y * pw..y * pw + sw].iter().map(|p| p.clamp(0.0, 1.0)))
                .collect();
            let gt: Vec<f32> = examples[i]
                .target
                .iter()
                .map(|&g| g as f32 / 255.0)
                .collect();
            sums.add(&pred, &gt, plan.scaled, &examples[i].fixations);
        }
    }
    sums.mean()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_average_and_leave_out_what_cannot_be_scored() {
        let mut s = ScoreSum::default();
        let gt = [0.0, 1.0, 0.0, 0.0];
        s.add(&gt, &gt, (2, 2), &[(1, 0)]);
        // A map of the wrong size cannot be scored: not counted.
        s.add(&gt, &[0.0; 3], (2, 2), &[]);
        let v = s.mean();
        assert!((v.cc - 1.0).abs() < 1e-9, "identical maps: CC {}", v.cc);
        assert!(v.loss.abs() < 1e-12);
        assert!(v.nss > 1.0);
        let mut off = ScoreSum::default();
        off.add(&[1.0, 0.0, 0.0, 0.0], &gt, (2, 2), &[(1, 0)]);
        let w = off.mean();
        assert!(w.cc < 0.0, "disjoint maps correlate negatively: {}", w.cc);
        assert!((w.loss - 0.5 * 2.0 / 4.0).abs() < 1e-12, "loss {}", w.loss);
    }
}
