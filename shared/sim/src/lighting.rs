//! Exposure and colour cast of the camera image: the knob experiments turn to test robustness
//! to lighting, applied through per-channel lookup tables at no cost per pixel.

use rand::RngExt;

/// Lighting of one drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    /// Overall gain (1 = as painted).
    pub brightness: f32,
    /// Per-channel gain (R, G, B) on top of `brightness`.
    pub tint: [f32; 3],
    /// Random variation per drive: brightness varies by up to this fraction, tint by half.
    pub jitter: f32,
}

impl Default for Lighting {
    fn default() -> Self {
        Self {
            brightness: 1.0,
            tint: [1.0, 1.0, 1.0],
            jitter: 0.15,
        }
    }
}

/// Per-channel lookup tables for one frame's lighting.
#[derive(Debug, Clone)]
pub struct Lut {
    /// Red table.
    pub r: [u8; 256],
    /// Green table.
    pub g: [u8; 256],
    /// Blue table.
    pub b: [u8; 256],
    gain: [f32; 3],
}

impl Lighting {
    /// Draws this drive's actual gains from the configured ones and the jitter.
    pub fn draw(&self, rng: &mut impl RngExt) -> [f32; 3] {
        let j = self.jitter.clamp(0.0, 0.9);
        let mut vary = |amount: f32| {
            if amount > 0.0 {
                rng.random_range(1.0 - amount..1.0 + amount)
            } else {
                1.0
            }
        };
        let b = self.brightness * vary(j);
        [
            b * self.tint[0] * vary(j / 2.0),
            b * self.tint[1] * vary(j / 2.0),
            b * self.tint[2] * vary(j / 2.0),
        ]
    }
}

impl Lut {
    /// Tables for the given channel gains.
    pub fn new(gain: [f32; 3]) -> Self {
        let table = |g: f32| {
            let mut t = [0u8; 256];
            for (i, v) in t.iter_mut().enumerate() {
                *v = (i as f32 * g).clamp(0.0, 255.0) as u8;
            }
            t
        };
        Self {
            r: table(gain[0]),
            g: table(gain[1]),
            b: table(gain[2]),
            gain,
        }
    }

    /// Writes a lit colour into an RGB pixel.
    #[inline]
    pub fn write(&self, px: &mut [u8], rgb: [f32; 3]) {
        px[0] = (rgb[0] * self.gain[0]).clamp(0.0, 255.0) as u8;
        px[1] = (rgb[1] * self.gain[1]).clamp(0.0, 255.0) as u8;
        px[2] = (rgb[2] * self.gain[2]).clamp(0.0, 255.0) as u8;
    }
}
