//! Training examples and their batches, shared by training and validation: a frame already
//! scaled to the input size with its attention points and the expert's command, and the
//! label-true augmentation (a horizontal flip mirrors the marks and negates steering; the
//! colour jitter runs before the marks are drawn, so a mark keeps its colour).

use crate::config::{MarkSource, PolicyConfig};
use crate::input::{draw_marks, scale_frame, scale_points, to_planes, InputError};
use burn::tensor::{Device, Tensor, TensorData};
use gazeflow_msg::ImageView;
use gazeflow_nn::augment::{flip_h, hsv_jitter, seeded, unit, Hsv, Rng};

/// One example at the policy's input size.
#[derive(Debug, Clone, PartialEq)]
pub struct Example {
    /// Packed RGB8, unmarked, `cfg.input` in size.
    pub rgb: Vec<u8>,
    /// Attention points in input pixels (drawn only when the model uses marks).
    pub points: Vec<(f32, f32)>,
    /// The expert's steering, radians, positive left.
    pub steering: f32,
    /// The expert's speed, m/s.
    pub speed: f32,
}

impl Example {
    /// An RGB8 frame with its points in frame pixels and the command at that frame.
    pub fn from_frame(
        frame: ImageView<'_>,
        points: &[(f32, f32)],
        (steering, speed): (f32, f32),
        cfg: &PolicyConfig,
    ) -> Result<Self, InputError> {
        Ok(Self {
            rgb: scale_frame(frame, cfg.input)?,
            points: scale_points(points, frame.size(), cfg.input),
            steering,
            speed,
        })
    }

    /// The horizontally mirrored example: mirrored image and points, steering negated.
    pub fn flipped(&self, width: usize) -> Self {
        let mut rgb = self.rgb.clone();
        flip_h(&mut rgb, width, 3);
        Self {
            rgb,
            points: self
                .points
                .iter()
                .map(|&(x, y)| (width as f32 - x, y))
                .collect(),
            steering: -self.steering,
            speed: self.speed,
        }
    }
}

/// Label-true augmentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Augment {
    /// Probability of the horizontal flip.
    pub flip: f32,
    /// Colour jitter (YOLOv7's HSV gains).
    pub hsv: Hsv,
}

impl Default for Augment {
    fn default() -> Self {
        Self {
            flip: 0.5,
            hsv: Hsv::default(),
        }
    }
}

/// The normalised input planes of one example (marks drawn when `cfg.marks` says so).
pub fn planes(ex: &Example, cfg: &PolicyConfig, out: &mut [f32]) {
    let size = (cfg.input[0], cfg.input[1]);
    if cfg.marks == MarkSource::None || ex.points.is_empty() {
        to_planes(&ex.rgb, size, out);
        return;
    }
    let mut rgb = ex.rgb.clone();
    draw_marks(&mut rgb, size, &ex.points, cfg.mark_style);
    to_planes(&rgb, size, out);
}

/// Examples `idx` as inputs `[n, 3, H, W]` and normalised targets `[n, 2]`; augmented when
/// `augment` is given, each example from its own generator seeded by `seed` and its index,
/// so a batch is the same however it is split.
pub fn batch(
    examples: &[Example],
    idx: &[usize],
    cfg: &PolicyConfig,
    augment: Option<(Augment, u64)>,
    device: &Device,
) -> (Tensor<4>, Tensor<2>) {
    let [w, h] = cfg.input;
    let n = idx.len();
    let mut x = vec![0.0f32; n * 3 * w * h];
    let mut t = Vec::with_capacity(n * 2);
    for (b, &i) in idx.iter().enumerate() {
        let ex = &examples[i];
        let ex = match augment {
            Some((a, seed)) => {
                let mut rng = seeded(seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
                augmented(ex, w, a, &mut rng)
            }
            None => ex.clone(),
        };
        planes(&ex, cfg, &mut x[b * 3 * w * h..(b + 1) * 3 * w * h]);
        t.extend(cfg.output.normalise(ex.steering, ex.speed));
    }
    (
        Tensor::from_data(TensorData::new(x, [n, 3, h, w]), device),
        Tensor::from_data(TensorData::new(t, [n, 2]), device),
    )
}

fn augmented(ex: &Example, width: usize, a: Augment, rng: &mut Rng) -> Example {
    let mut ex = if unit(rng) < a.flip {
        ex.flipped(width)
    } else {
        ex.clone()
    };
    hsv_jitter(&mut ex.rgb, 3, a.hsv, rng);
    ex
}

/// The first `fraction` of a seeded order of `n` examples, in index order: a budget's training
/// subset. Subsets of one seed are nested (a larger budget holds every example of a smaller
/// one), so budgets differ only in how much data they see.
pub fn budget_subset(n: usize, fraction: f64, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut rng = seeded(seed.wrapping_mul(0xD1B5_4A32_D192_ED03).wrapping_add(17));
    for i in (1..n).rev() {
        order.swap(i, gazeflow_nn::augment::below(&mut rng, i + 1));
    }
    let k = ((fraction.clamp(0.0, 1.0) * n as f64).round() as usize).clamp(n.min(1), n);
    let mut subset = order[..k].to_vec();
    subset.sort_unstable();
    subset
}
