//! The two baselines the trained model must be judged against on held-out frames: the centre
//! bias (the mean of every training target: where drivers look on average, with no image) and
//! the previous recorded map (what the aggregator showed one frame earlier: attention without a
//! model, one frame late). Scored at the model's scaled size, as the model is.

use super::data::Held;
use gazeflow_attention::train::{Example, Validation};
use gazeflow_saliency::{scores, Map};

/// The mean training target (0..1), `len` pixels.
pub fn centre_bias(train: &[Example], len: usize) -> Vec<f32> {
    let mut sum = vec![0.0f64; len];
    for ex in train {
        for (s, &v) in sum.iter_mut().zip(&ex.target) {
            *s += v as f64;
        }
    }
    let n = train.len().max(1) as f64 * 255.0;
    sum.iter().map(|s| (s / n) as f32).collect()
}

/// Mean scores of the map `map_for` gives each held-out example (examples it gives none are
/// left out), with the Smooth L1 loss (beta 1) as the training loss measures it.
pub fn score(
    val: &[Held],
    (w, h): (usize, usize),
    map_for: impl Fn(&Held) -> Option<Vec<f32>>,
) -> Validation {
    let mut v = Validation::default();
    let (mut n, mut n_nss) = (0usize, 0usize);
    for held in val {
        let Some(pred) = map_for(held) else { continue };
        let gt: Vec<f32> = held
            .example
            .target
            .iter()
            .map(|&g| g as f32 / 255.0)
            .collect();
        let (p, g) = (
            Map {
                width: w,
                height: h,
                values: &pred,
            },
            Map {
                width: w,
                height: h,
                values: &gt,
            },
        );
        let Ok(s) = scores(&p, &g, &held.example.fixations) else {
            continue;
        };
        let loss: f64 = pred
            .iter()
            .zip(&gt)
            .map(|(a, b)| {
                let d = (a - b).abs() as f64;
                if d < 1.0 {
                    0.5 * d * d
                } else {
                    d - 0.5
                }
            })
            .sum::<f64>()
            / gt.len().max(1) as f64;
        v.loss += loss;
        v.kld += s.kld;
        v.cc += s.cc;
        v.sim += s.sim;
        if let Some(x) = s.nss {
            v.nss += x;
            n_nss += 1;
        }
        n += 1;
    }
    let k = n.max(1) as f64;
    Validation {
        loss: v.loss / k,
        kld: v.kld / k,
        cc: v.cc / k,
        nss: v.nss / n_nss.max(1) as f64,
        sim: v.sim / k,
    }
}

/// The previous frame's recorded map as a prediction.
pub fn previous(held: &Held) -> Option<Vec<f32>> {
    held.previous
        .as_ref()
        .map(|m| m.iter().map(|&v| v as f32 / 255.0).collect())
}
