//! Training augmentation as the paper: horizontal flip of image and target together, and HSV
//! jitter with YOLOv7's magnitudes (hue 0.015, saturation 0.7, value 0.4: gains drawn in
//! 1 +- magnitude, hue shifted by the gain's fraction of a turn).

/// A tiny seeded generator, so augmented runs repeat for a seed.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform index below `n`.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f32) as usize).min(n.saturating_sub(1))
    }
}

/// YOLOv7's HSV magnitudes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hsv {
    /// Hue gain magnitude.
    pub h: f32,
    /// Saturation gain magnitude.
    pub s: f32,
    /// Value gain magnitude.
    pub v: f32,
}

impl Default for Hsv {
    fn default() -> Self {
        Self {
            h: 0.015,
            s: 0.7,
            v: 0.4,
        }
    }
}

/// Flips a packed image of `channels` bytes per pixel left-right in place.
pub fn flip_h(px: &mut [u8], w: usize, channels: usize) {
    for row in px.chunks_exact_mut(w * channels) {
        for x in 0..w / 2 {
            for c in 0..channels {
                row.swap(x * channels + c, (w - 1 - x) * channels + c);
            }
        }
    }
}

/// Jitters packed RGB8 in HSV space with gains drawn from `rng`.
pub fn hsv_jitter(rgb: &mut [u8], m: Hsv, rng: &mut Rng) {
    let gain = |mag: f32, rng: &mut Rng| 1.0 + mag * (2.0 * rng.unit() - 1.0);
    let (gh, gs, gv) = (gain(m.h, rng), gain(m.s, rng), gain(m.v, rng));
    for p in rgb.chunks_exact_mut(3) {
        let (r, g, b) = (
            p[0] as f32 / 255.0,
            p[1] as f32 / 255.0,
            p[2] as f32 / 255.0,
        );
        let max = r.max(g).max(b);
        let min = r.min(g).min(b);
        let d = max - min;
        let mut h = if d == 0.0 {
            0.0
        } else if max == r {
            ((g - b) / d).rem_euclid(6.0)
        } else if max == g {
            (b - r) / d + 2.0
        } else {
            (r - g) / d + 4.0
        } / 6.0;
        let s = if max == 0.0 { 0.0 } else { d / max };
        h = (h * gh).rem_euclid(1.0);
        let s = (s * gs).clamp(0.0, 1.0);
        let v = (max * gv).clamp(0.0, 1.0);
        let c = v * s;
        let hp = h * 6.0;
        let x = c * (1.0 - (hp.rem_euclid(2.0) - 1.0).abs());
        let (r1, g1, b1) = match hp as u32 {
            0 => (c, x, 0.0),
            1 => (x, c, 0.0),
            2 => (0.0, c, x),
            3 => (0.0, x, c),
            4 => (x, 0.0, c),
            _ => (c, 0.0, x),
        };
        let m0 = v - c;
        p[0] = ((r1 + m0) * 255.0).round() as u8;
        p[1] = ((g1 + m0) * 255.0).round() as u8;
        p[2] = ((b1 + m0) * 255.0).round() as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flip_twice_is_identity_and_unit_gains_keep_colours() {
        let orig: Vec<u8> = (0..4 * 2 * 3).map(|i| i as u8 * 9).collect();
        let mut px = orig.clone();
        flip_h(&mut px, 4, 3);
        assert_eq!(&px[0..3], &orig[9..12]);
        flip_h(&mut px, 4, 3);
        assert_eq!(px, orig);
        let mut rgb = orig.clone();
        hsv_jitter(
            &mut rgb,
            Hsv {
                h: 0.0,
                s: 0.0,
                v: 0.0,
            },
            &mut Rng::new(1),
        );
        for (a, b) in rgb.iter().zip(&orig) {
            assert!((*a as i32 - *b as i32).abs() <= 1, "{a} vs {b}");
        }
    }

    #[test]
    fn nonzero_gains_scale_value_and_shift_hue_as_drawn() {
        // Value only: every channel of every pixel is scaled by one drawn gain in 1 +- 0.4.
        let orig: Vec<u8> = vec![200, 100, 50, 120, 120, 120, 10, 60, 30, 90, 0, 180];
        let mut moved = 0;
        for seed in 1..20 {
            let mut px = orig.clone();
            let v = Hsv {
                h: 0.0,
                s: 0.0,
                v: 0.4,
            };
            hsv_jitter(&mut px, v, &mut Rng::new(seed));
            let gain = px[0] as f32 / orig[0] as f32;
            assert!((0.59..=1.41).contains(&gain), "gain {gain}");
            for (a, b) in px.iter().zip(&orig) {
                let want = (*b as f32 * gain).min(255.0);
                assert!((*a as f32 - want).abs() <= 2.5, "{a} vs {b} x {gain}");
            }
            moved += usize::from((gain - 1.0).abs() > 0.05);
        }
        assert!(moved > 10, "value gains were nearly all 1");
        // Hue only: a pure green moves off green, a grey stays grey, brightness stays.
        let mut changed = false;
        for seed in 1..20 {
            let mut px = vec![0u8, 255, 0, 128, 128, 128];
            let h = Hsv {
                h: 0.5,
                s: 0.0,
                v: 0.0,
            };
            hsv_jitter(&mut px, h, &mut Rng::new(seed));
            assert_eq!(&px[3..6], &[128, 128, 128]);
            assert_eq!(px[0].max(px[1]).max(px[2]), 255);
            changed |= px[..3] != [0, 255, 0];
        }
        assert!(changed, "hue gains never moved a colour");
    }
}
