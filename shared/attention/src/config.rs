//! Which model: encoder depth and width, decoder widths, scSE on or off, and the input
//! geometry. The paper's configurations and a small one for CPU-only machines are presets;
//! the config is saved beside every checkpoint, so a checkpoint always rebuilds its own model.

pub use gazeflow_nn::resnet::Depth;
use serde::{Deserialize, Serialize};

/// How a camera frame becomes the model's input and the output goes back.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InputGeometry {
    /// Rows cut from the top of the frame, as a fraction of its height (the paper: one third).
    pub crop_top: f32,
    /// Scale applied after cropping (1 = full resolution).
    pub scale: f32,
    /// The scaled crop is zero-padded right and bottom up to a multiple of this (U-Net++
    /// halves the size five times).
    pub multiple: usize,
}

impl InputGeometry {
    /// The paper's: upper third away, full resolution, padded to 32.
    pub const PAPER: InputGeometry = InputGeometry {
        crop_top: 1.0 / 3.0,
        scale: 1.0,
        multiple: 32,
    };

    /// For a `w` x `h` frame: first kept row, the scaled crop's size, and the padded size.
    pub fn plan(&self, w: usize, h: usize) -> Plan {
        let top = (h as f32 * self.crop_top).round() as usize;
        let crop_h = h - top.min(h);
        let sw = ((w as f32 * self.scale).round() as usize).max(1);
        let sh = ((crop_h as f32 * self.scale).round() as usize).max(1);
        let m = self.multiple.max(1);
        Plan {
            top,
            crop: (w, crop_h),
            scaled: (sw, sh),
            padded: (sw.div_ceil(m) * m, sh.div_ceil(m) * m),
        }
    }
}

/// Sizes for one frame size; `(width, height)` pairs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Plan {
    /// First row of the frame that is kept.
    pub top: usize,
    /// Size of the kept part.
    pub crop: (usize, usize),
    /// Size after scaling.
    pub scaled: (usize, usize),
    /// Size after padding: the tensor the model sees.
    pub padded: (usize, usize),
}

/// A complete model description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    /// Encoder depth.
    pub depth: Depth,
    /// Channels of the encoder's stem and first stage (64 in a standard ResNet); later stages
    /// double it.
    pub width: usize,
    /// U-Net++ decoder widths, deepest first (smp default 256, 128, 64, 32, 16).
    pub decoder: [usize; 5],
    /// scSE attention in every decoder block (the paper's choice).
    pub scse: bool,
    /// Input handling.
    pub input: InputGeometry,
    /// `[height, width]` of a learned centre prior added to the output (as DeepGaze adds a
    /// centre bias): where drivers look whatever the image shows, so a small network spends
    /// its capacity on what the image adds. `None` in the paper's configurations (smp has no
    /// such layer, so their checkpoints stay importable).
    #[serde(default)]
    pub prior: Option<[usize; 2]>,
}

impl ModelConfig {
    /// The paper's model: ResNet34, smp's decoder, scSE, full resolution (26,281,332 params).
    pub fn paper_resnet34() -> Self {
        Self {
            depth: Depth::ResNet34,
            width: 64,
            decoder: [256, 128, 64, 32, 16],
            scse: true,
            input: InputGeometry::PAPER,
            prior: None,
        }
    }

    /// The same with a ResNet18 encoder.
    pub fn paper_resnet18() -> Self {
        Self {
            depth: Depth::ResNet18,
            ..Self::paper_resnet34()
        }
    }

    /// For CPU-only cars and laptops: ResNet18 at a quarter of the width, a narrow decoder, a
    /// learned centre prior, and the crop at a quarter of the resolution (212x80, padded to
    /// 224x96): 1,047,284 parameters (21,504 of them the prior) on 1/13 of the paper's pixels.
    /// Attention maps are smooth (the aggregator's Gaussians are tens of pixels wide), so the
    /// map loses little; on flex the cost of a step follows the pixels (half resolution
    /// trained 3.5x slower).
    pub fn small() -> Self {
        Self {
            depth: Depth::ResNet18,
            width: 16,
            decoder: [64, 32, 16, 16, 8],
            scse: true,
            input: InputGeometry {
                scale: 0.25,
                ..InputGeometry::PAPER
            },
            prior: Some([96, 224]),
        }
    }

    /// A preset by name: `resnet34` (the paper's), `resnet18`, `small`.
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "resnet34" | "paper" => Some(Self::paper_resnet34()),
            "resnet18" => Some(Self::paper_resnet18()),
            "small" => Some(Self::small()),
            _ => None,
        }
    }

    /// Encoder feature channels f0..f5 (input, stem, four stages).
    pub fn encoder_channels(&self) -> [usize; 6] {
        let w = self.width;
        [3, w, w, 2 * w, 4 * w, 8 * w]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_frame_plan() {
        let p = InputGeometry::PAPER.plan(848, 480);
        assert_eq!(p.top, 160);
        assert_eq!(p.crop, (848, 320));
        assert_eq!(p.padded, (864, 320));
        let s = ModelConfig::small().input.plan(848, 480);
        assert_eq!(s.scaled, (212, 80));
        assert_eq!(s.padded, (224, 96));
    }
}
