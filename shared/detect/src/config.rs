//! What network a detector is: input channels, classes, a width multiplier for every layer,
//! the letterboxed input size and the anchors. Stored beside every checkpoint (JSON), so a
//! checkpoint rebuilds the network it was trained as.

use serde::{Deserialize, Serialize};

/// The reference anchors (pixels at a 640-pixel input), three per level at strides 8, 16, 32.
pub const REFERENCE_ANCHORS: [[[f32; 2]; 3]; 3] = [
    [[10.0, 13.0], [16.0, 30.0], [33.0, 23.0]],
    [[30.0, 61.0], [62.0, 45.0], [59.0, 119.0]],
    [[116.0, 90.0], [156.0, 198.0], [373.0, 326.0]],
];

/// The strides of the three detection levels.
pub const STRIDES: [usize; 3] = [8, 16, 32];

/// Anchors per cell and level.
pub const ANCHORS_PER_LEVEL: usize = 3;

/// A detector's shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectorConfig {
    /// 3 (RGB: YOLOv7) or 4 (RGB + attention map: Att-YOLOv7).
    pub in_channels: usize,
    /// Object classes (the simulator's: 0 box, 1 car).
    pub classes: usize,
    /// Every layer's channels are the reference's times this (1.0 = YOLOv7-tiny), rounded to a
    /// multiple of 8.
    pub width: f32,
    /// Network input `[width, height]` in pixels, multiples of 32; frames are letterboxed into
    /// it (scaled to fit, padded right and bottom).
    pub input: [usize; 2],
    /// Anchor sizes in input pixels per level (`[w, h]`).
    pub anchors: [[[f32; 2]; 3]; 3],
}

impl DetectorConfig {
    /// YOLOv7-tiny as the reference: 640x384 input (an 848x480 frame letterboxed), the
    /// reference anchors; 6,017,982 parameters with 4 channels and 2 classes.
    pub fn tiny(in_channels: usize, classes: usize) -> Self {
        Self {
            in_channels,
            classes,
            width: 1.0,
            input: [640, 384],
            anchors: REFERENCE_ANCHORS,
        }
    }

    /// The CPU preset: a quarter of the channels at half the resolution (320x192), anchors
    /// halved with the image, so the shipped model keeps up with a 30 FPS camera on one core.
    pub fn small(in_channels: usize, classes: usize) -> Self {
        let mut anchors = REFERENCE_ANCHORS;
        for level in &mut anchors {
            for a in level.iter_mut() {
                a[0] *= 0.5;
                a[1] *= 0.5;
            }
        }
        Self {
            in_channels,
            classes,
            width: 0.25,
            input: [320, 192],
            anchors,
        }
    }

    /// A preset by name (`tiny` or `small`).
    pub fn preset(name: &str, in_channels: usize, classes: usize) -> Option<Self> {
        match name {
            "tiny" => Some(Self::tiny(in_channels, classes)),
            "small" => Some(Self::small(in_channels, classes)),
            _ => None,
        }
    }

    /// `c` reference channels at this width.
    pub fn ch(&self, c: usize) -> usize {
        (((c as f32 * self.width) / 8.0).round() as usize).max(1) * 8
    }

    /// Outputs per anchor: box (4), objectness (1) and one score per class.
    pub fn outputs_per_anchor(&self) -> usize {
        5 + self.classes
    }

    /// Why this configuration cannot be built, if it cannot.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check().map_err(ConfigError)
    }

    fn check(&self) -> Result<(), String> {
        if !(1..=4).contains(&self.in_channels) {
            return Err(format!("in_channels {} (3 or 4)", self.in_channels));
        }
        if self.classes == 0 || self.classes > 1000 {
            return Err(format!("classes {} (1 to 1000)", self.classes));
        }
        if !(self.width > 0.0 && self.width <= 4.0) {
            return Err(format!("width {} (0 to 4)", self.width));
        }
        if self
            .input
            .iter()
            .any(|&s| s == 0 || s % 32 != 0 || s > 4096)
        {
            return Err(format!(
                "input {:?} (multiples of 32, at most 4096)",
                self.input
            ));
        }
        let bad = |a: &[f32; 2]| !a.iter().all(|v| v.is_finite() && *v > 0.0);
        if self.anchors.iter().flatten().any(bad) {
            return Err("anchors must be positive".into());
        }
        Ok(())
    }
}

/// A configuration that cannot be built (from a hand-edited or foreign JSON file).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("detector configuration: {0}")]
pub struct ConfigError(pub String);

/// Where a frame sits in the network input: scaled by `scale`, at the top-left corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Letterbox {
    /// Input pixels per frame pixel.
    pub scale: f32,
    /// The scaled frame's size in input pixels (the rest is padding).
    pub size: [usize; 2],
}

impl Letterbox {
    /// How a `frame` (`[width, height]`) fits into `input`.
    pub fn fit(frame: [usize; 2], input: [usize; 2]) -> Self {
        let scale = (input[0] as f32 / frame[0].max(1) as f32)
            .min(input[1] as f32 / frame[1].max(1) as f32);
        let size = [
            ((frame[0] as f32 * scale).round() as usize).clamp(1, input[0]),
            ((frame[1] as f32 * scale).round() as usize).clamp(1, input[1]),
        ];
        Self { scale, size }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_an_848x480_frame_fills_the_width() {
        for cfg in [DetectorConfig::tiny(4, 2), DetectorConfig::small(3, 2)] {
            assert_eq!(cfg.validate(), Ok(()));
            let lb = Letterbox::fit([848, 480], cfg.input);
            assert_eq!(lb.size[0], cfg.input[0]);
            assert!(lb.size[1] <= cfg.input[1] && lb.size[1] + 32 > cfg.input[1]);
        }
        assert_eq!(DetectorConfig::tiny(4, 2).ch(32), 32);
        assert_eq!(DetectorConfig::small(4, 2).ch(32), 8);
        assert_eq!(DetectorConfig::small(4, 2).ch(512), 128);
        let mut bad = DetectorConfig::small(4, 2);
        bad.input = [330, 192];
        assert!(bad.validate().is_err());
    }
}
