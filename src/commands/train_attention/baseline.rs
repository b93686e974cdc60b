//! The two baselines the trained model must be judged against on held-out frames: the centre
//! bias (the mean of every training target: where drivers look on average, with no image) and
//! the previous recorded map (what the aggregator showed one frame earlier: attention without a
//! model, one frame late). Scored at the model's scaled size, as the model is.

use super::data::Held;
use gazeflow_attention::train::{Example, ScoreSum, Validation};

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
/// left out), through the same sums as the model's validation.
pub fn score(
    val: &[Held],
    size: (usize, usize),
    map_for: impl Fn(&Held) -> Option<Vec<f32>>,
) -> Validation {
    let mut sums = ScoreSum::default();
    for held in val {
        let Some(pred) = map_for(held) else { continue };
        let gt: Vec<f32> = held
            .example
            .target
            .iter()
            .map(|&g| g as f32 / 255.0)
            .collect();
        sums.add(&pred, &gt, size, &held.example.fixations);
    }
    sums.mean()
}

/// The previous frame's recorded map as a prediction.
pub fn previous(held: &Held) -> Option<Vec<f32>> {
    held.previous
        .as_ref()
        .map(|m| m.iter().map(|&v| v as f32 / 255.0).collect())
}
