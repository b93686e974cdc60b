//! Training examples and their batches: what training and validation both read (its own
//! module, so neither needs the other).

use crate::config::Plan;
use crate::input::{MEAN, STD};
use burn::tensor::{Device, Tensor, TensorData};
use gazeflow_nn::adamw::Augmentation;
use gazeflow_nn::augment::{flip_h, hsv_jitter, unit, Hsv, Rng};

/// One training example, already cropped and scaled to the model's input (`plan.scaled`).
#[derive(Debug, Clone)]
pub struct Example {
    /// Packed RGB8 at the scaled size.
    pub rgb: Vec<u8>,
    /// Target map at the scaled size, mono8.
    pub target: Vec<u8>,
    /// Fixations at the scaled size (for NSS).
    pub fixations: Vec<(usize, usize)>,
}

/// How to train: AdamW's numbers and this model's augmentation.
pub type TrainParams = gazeflow_nn::adamw::TrainParams<Augment>;

/// The attention model's augmentation.
#[derive(Debug, Clone, PartialEq)]
pub struct Augment {
    /// Colour jitter.
    pub hsv: Hsv,
    /// Flip probability.
    pub flip: f32,
}

impl Augmentation for Augment {
    /// The paper's recipe.
    fn defaults() -> TrainParams {
        TrainParams {
            epochs: 60,
            batch: 16,
            lr: 3e-4,
            weight_decay: 5e-5,
            warmup_steps: 50,
            seed: 0,
            augment: Augment {
                hsv: Hsv::default(),
                flip: 0.5,
            },
        }
    }
}

/// Examples `idx` as an input batch `[n, 3, ph, pw]` and target batch `[n, 1, ph, pw]`, with
/// augmentation when `rng` is given.
pub fn batch(
    examples: &[Example],
    idx: &[usize],
    plan: &Plan,
    params: &TrainParams,
    rng: Option<&mut Rng>,
    device: &Device,
) -> (Tensor<4>, Tensor<4>) {
    let (sw, sh) = plan.scaled;
    let (pw, ph) = plan.padded;
    let n = idx.len();
    let mut x = vec![0.0f32; n * 3 * pw * ph];
    let mut t = vec![0.0f32; n * pw * ph];
    let mut rng = rng;
    for (b, &i) in idx.iter().enumerate() {
        let ex = &examples[i];
        let mut rgb = ex.rgb.clone();
        let mut target = ex.target.clone();
        if let Some(r) = rng.as_deref_mut() {
            if unit(r) < params.augment.flip {
                flip_h(&mut rgb, sw, 3);
                flip_h(&mut target, sw, 1);
            }
            hsv_jitter(&mut rgb, 3, params.augment.hsv, r);
        }
        for c in 0..3 {
            let plane = &mut x[(b * 3 + c) * pw * ph..(b * 3 + c + 1) * pw * ph];
            for y in 0..sh {
                for xx in 0..sw {
                    let v = rgb[(y * sw + xx) * 3 + c] as f32 / 255.0;
                    plane[y * pw + xx] = (v - MEAN[c]) / STD[c];
                }
            }
        }
        let plane = &mut t[b * pw * ph..(b + 1) * pw * ph];
        for y in 0..sh {
            for xx in 0..sw {
                plane[y * pw + xx] = target[y * sw + xx] as f32 / 255.0;
            }
        }
    }
    (
        Tensor::from_data(TensorData::new(x, [n, 3, ph, pw]), device),
        Tensor::from_data(TensorData::new(t, [n, 1, ph, pw]), device),
    )
}
