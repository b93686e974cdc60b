//! The one resampler of single-channel `f32` planes: attention maps, model inputs and outputs.
//! Area averaging when shrinking (no aliasing: a downscaled map keeps its mass where it was),
//! bilinear on pixel centres when growing, separable (rows, then columns).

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
