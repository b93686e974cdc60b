//! Image augmentation every model trains with, YOLOv7's: horizontal flip, and HSV jitter with
//! YOLOv7's magnitudes (hue 0.015, saturation 0.7, value 0.4: gains drawn in 1 +- magnitude,
//! hue shifted by the gain's fraction of a turn). Randomness comes from one seeded generator,
//! [`Rng`] (rand_pcg's PCG), so a run repeats for its seed.

use rand::{RngExt as _, SeedableRng};

/// The seeded generator of every model's shuffling and augmentation.
pub type Rng = rand_pcg::Pcg64Mcg;

/// A generator from a seed.
pub fn seeded(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

/// Uniform in [0, 1).
pub fn unit(rng: &mut Rng) -> f32 {
    rng.random::<f32>()
}

/// Uniform index below `n` (0 when `n` is 0).
pub fn below(rng: &mut Rng, n: usize) -> usize {
    if n == 0 {
        0
    } else {
        rng.random_range(0..n)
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

/// Jitters the RGB of packed pixels of `channels` bytes (3, or 4 with an attention channel that
/// is left as it is) in HSV space, with gains drawn from `rng`.
pub fn hsv_jitter(px: &mut [u8], channels: usize, m: Hsv, rng: &mut Rng) {
    let gain = |mag: f32, rng: &mut Rng| 1.0 + mag * (2.0 * unit(rng) - 1.0);
    let (gh, gs, gv) = (gain(m.h, rng), gain(m.s, rng), gain(m.v, rng));
    if channels < 3 {
        return;
    }
    for p in px.chunks_exact_mut(channels) {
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
            3,
            Hsv {
                h: 0.0,
                s: 0.0,
                v: 0.0,
            },
            &mut seeded(1),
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
            hsv_jitter(&mut px, 3, v, &mut seeded(seed));
            // Read the gain off the grey pixel (120 cannot clip at a gain up to 1.4).
            let gain = px[3] as f32 / orig[3] as f32;
            assert!((0.59..=1.41).contains(&gain), "gain {gain}");
            // Each pixel's value (its brightest channel) scales by the gain up to 255; hue and
            // saturation stay, so every channel scales by what the value did.
            for (p, o) in px.chunks(3).zip(orig.chunks(3)) {
                let v = *o.iter().max().unwrap_or(&0) as f32;
                let scale = if v > 0.0 {
                    (v * gain).min(255.0) / v
                } else {
                    1.0
                };
                for (a, b) in p.iter().zip(o) {
                    let want = *b as f32 * scale;
                    assert!((*a as f32 - want).abs() <= 2.5, "{a} vs {b} x {scale}");
                }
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
            hsv_jitter(&mut px, 3, h, &mut seeded(seed));
            assert_eq!(&px[3..6], &[128, 128, 128]);
            assert_eq!(px[0].max(px[1]).max(px[2]), 255);
            changed |= px[..3] != [0, 255, 0];
        }
        assert!(changed, "hue gains never moved a colour");
    }

    #[test]
    fn a_fourth_channel_is_left_alone_and_seeds_repeat() {
        let orig: Vec<u8> = vec![200, 100, 50, 7, 10, 60, 30, 9];
        let mut a = orig.clone();
        hsv_jitter(&mut a, 4, Hsv::default(), &mut seeded(3));
        assert_eq!((a[3], a[7]), (7, 9));
        assert_ne!(a[..3], orig[..3]);
        let mut b = orig.clone();
        hsv_jitter(&mut b, 4, Hsv::default(), &mut seeded(3));
        assert_eq!(a, b);
        assert!((0..100).all(|_| below(&mut seeded(5), 7) < 7));
    }
}
