//! The one resampler of single-channel `f32` planes: attention maps, model inputs and outputs.
//! Area averaging when shrinking (no aliasing: a downscaled map keeps its mass where it was),
//! bilinear on pixel centres when growing, separable (rows, then columns).
//!
//! Why not `fast_image_resize` (a dependency of the projector and the policy input): measured
//! on random planes (2026-12-24), its `Box` filter weighs whole source pixels by their centres
//! rather than by their overlap, so at a non-integer factor (848x480 to 64x36) it differs from
//! the area average by up to 1.3e-2 (no output value equal; 1,316 of 2,304 mono8 values
//! differ), which moves the saliency metrics; at integer factors it agrees within 1.2e-7 but
//! not bit for bit (`Bilinear` 212x80 to 848x320: 8 of 271,360 mono8 pixels move by one),
//! which would change the attention maps of experiment cells already run.

/// Resamples a `sw` x `sh` single-channel plane to `dw` x `dh`.
pub fn resize_plane(src: &[f32], sw: usize, sh: usize, dw: usize, dh: usize) -> Vec<f32> {
    if (sw, sh) == (dw, dh) {
        return src.to_vec();
    }
    let axis = |s: usize, d: usize| -> Vec<Vec<(usize, f32)>> {
        let ratio = s as f32 / d as f32;
        (0..d)
            .map(|o| {
                if ratio > 1.0 {
                    // Area: the source interval [o*r, (o+1)*r) with fractional ends.
                    let (a, b) = (o as f32 * ratio, (o + 1) as f32 * ratio);
                    let mut taps = Vec::new();
                    let mut i = a.floor() as usize;
                    while (i as f32) < b && i < s {
                        let w = (b.min(i as f32 + 1.0) - a.max(i as f32)).max(0.0);
                        taps.push((i, w / ratio));
                        i += 1;
                    }
                    taps
                } else {
                    // Bilinear on pixel centres.
                    let c = ((o as f32 + 0.5) * ratio - 0.5).clamp(0.0, (s - 1) as f32);
                    let i = c.floor() as usize;
                    let f = c - i as f32;
                    if i + 1 < s {
                        vec![(i, 1.0 - f), (i + 1, f)]
                    } else {
                        vec![(i, 1.0)]
                    }
                }
            })
            .collect()
    };
    let (xs, ys) = (axis(sw, dw), axis(sh, dh));
    // Rows first into a dw x sh buffer, then columns.
    let mut tmp = vec![0.0f32; dw * sh];
    for y in 0..sh {
        let row = &src[y * sw..(y + 1) * sw];
        for (x, taps) in xs.iter().enumerate() {
            tmp[y * dw + x] = taps.iter().map(|&(i, w)| row[i] * w).sum();
        }
    }
    let mut out = vec![0.0f32; dw * dh];
    for (y, taps) in ys.iter().enumerate() {
        for x in 0..dw {
            out[y * dw + x] = taps.iter().map(|&(i, w)| tmp[i * dw + x] * w).sum();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_downscale_keeps_the_mean_and_bilinear_upscale_keeps_constants() {
        let src: Vec<f32> = (0..16 * 8).map(|i| (i % 7) as f32).collect();
        let down = resize_plane(&src, 16, 8, 8, 4);
        let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
        assert!((mean(&src) - mean(&down)).abs() < 1e-4);
        let flat = vec![0.25f32; 6 * 4];
        assert!(resize_plane(&flat, 6, 4, 13, 9)
            .iter()
            .all(|&v| (v - 0.25).abs() < 1e-6));
    }
}
