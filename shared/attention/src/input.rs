//! Camera frames to model input and model output back to attention maps, per
//! [`crate::config::InputGeometry`]: crop the upper part away, scale (area average when
//! shrinking, bilinear when growing), normalise with the ImageNet statistics smp's ResNet
//! encoders expect, zero-pad right and bottom; and the reverse for the output, whose cropped-away
//! rows are 0 (no attention predicted there).

use crate::config::Plan;

pub use gazeflow_nn::resnet::{MEAN, STD};
/// The one map resampler, shared with the metrics (re-exported where the models used it).
pub use gazeflow_saliency::resize_plane;

/// An RGB8 frame (`stride` bytes per row) as the model's CHW input of size `plan.padded`.
pub fn frame_to_input(
    rgb: &[u8],
    w: usize,
    h: usize,
    stride: usize,
    plan: &Plan,
) -> Option<Vec<f32>> {
    if stride < w * 3 || rgb.len() < stride * h.saturating_sub(1) + w * 3 || plan.crop.0 != w {
        return None;
    }
    let (cw, ch) = plan.crop;
    let (sw, sh) = plan.scaled;
    let (pw, ph) = plan.padded;
    let mut out = vec![0.0f32; 3 * pw * ph];
    for c in 0..3 {
        let mut plane = vec![0.0f32; cw * ch];
        for y in 0..ch {
            let row = &rgb[(plan.top + y) * stride..];
            for x in 0..cw {
                plane[y * cw + x] = row[x * 3 + c] as f32 / 255.0;
            }
        }
        let scaled = resize_plane(&plane, cw, ch, sw, sh);
        let dst = &mut out[c * pw * ph..(c + 1) * pw * ph];
        for y in 0..sh {
            for x in 0..sw {
                dst[y * pw + x] = (scaled[y * sw + x] - MEAN[c]) / STD[c];
            }
        }
    }
    Some(out)
}

/// A target or predicted map of the full frame (`w` x `h`, values 0..1) cut to the model's
/// padded output size, for training targets.
pub fn map_to_target(map: &[f32], w: usize, h: usize, plan: &Plan) -> Vec<f32> {
    let (cw, ch) = plan.crop;
    let (sw, sh) = plan.scaled;
    let (pw, ph) = plan.padded;
    let crop = &map[plan.top * w..(plan.top + ch).min(h) * w];
    let scaled = resize_plane(crop, cw, ch, sw, sh);
    let mut out = vec![0.0f32; pw * ph];
    for y in 0..sh {
        out[y * pw..y * pw + sw].copy_from_slice(&scaled[y * sw..(y + 1) * sw]);
    }
    out
}

/// An 8-bit image of the full frame (`channels` interleaved, tightly packed) cropped and scaled
/// to `plan.scaled`, still 8-bit: how training examples are kept in memory (a quarter of the
/// bytes of the f32 input at the small model's scale).
pub fn crop_scale_u8(
    px: &[u8],
    w: usize,
    h: usize,
    channels: usize,
    plan: &Plan,
) -> Option<Vec<u8>> {
    if px.len() < w * h * channels || plan.crop.0 != w || plan.top + plan.crop.1 > h {
        return None;
    }
    let (cw, ch) = plan.crop;
    let (sw, sh) = plan.scaled;
    let mut out = vec![0u8; sw * sh * channels];
    for c in 0..channels {
        let mut plane = vec![0.0f32; cw * ch];
        for y in 0..ch {
            let row = &px[(plan.top + y) * w * channels..];
            for x in 0..cw {
                plane[y * cw + x] = row[x * channels + c] as f32;
            }
        }
        let scaled = resize_plane(&plane, cw, ch, sw, sh);
        for (i, v) in scaled.iter().enumerate() {
            out[i * channels + c] = v.round().clamp(0.0, 255.0) as u8;
        }
    }
    Some(out)
}

/// A point of the full frame in the scaled crop's pixels, or `None` when it lies in the rows
/// cropped away or outside.
pub fn point_to_scaled(x: f32, y: f32, plan: &Plan) -> Option<(usize, usize)> {
    let (cw, ch) = plan.crop;
    let (sw, sh) = plan.scaled;
    let yc = y - plan.top as f32;
    if x < 0.0 || yc < 0.0 || x >= cw as f32 || yc >= ch as f32 {
        return None;
    }
    let sx = ((x * sw as f32 / cw as f32) as usize).min(sw - 1);
    let sy = ((yc * sh as f32 / ch as f32) as usize).min(sh - 1);
    Some((sx, sy))
}

/// The model's output plane (`plan.padded`, logits) as a mono8 map of the full `w` x `h` frame.
pub fn output_to_mono8(out: &[f32], w: usize, h: usize, plan: &Plan, dst: &mut [u8]) {
    let (pw, _) = plan.padded;
    let (sw, sh) = plan.scaled;
    let mut valid = vec![0.0f32; sw * sh];
    for y in 0..sh {
        valid[y * sw..(y + 1) * sw].copy_from_slice(&out[y * pw..y * pw + sw]);
    }
    let (cw, ch) = plan.crop;
    let full = resize_plane(&valid, sw, sh, cw, ch);
    dst[..w * h].fill(0);
    for y in 0..ch.min(h - plan.top) {
        for x in 0..cw.min(w) {
            let v = full[y * cw + x].clamp(0.0, 1.0);
            dst[(plan.top + y) * w + x] = (v * 255.0).round() as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::InputGeometry;

    #[test]
    fn a_frame_goes_in_and_a_map_comes_back_in_the_right_rows() {
        let plan = InputGeometry::PAPER.plan(848, 480);
        let mut rgb = vec![0u8; 848 * 480 * 3];
        // Mark one pixel below the crop line.
        let (x, y) = (100usize, 300usize);
        rgb[(y * 848 + x) * 3] = 255;
        let input = frame_to_input(&rgb, 848, 480, 848 * 3, &plan).expect("input");
        assert_eq!(input.len(), 3 * 864 * 320);
        let at = |c: usize, x: usize, y: usize| input[c * 864 * 320 + y * 864 + x];
        assert!((at(0, x, y - 160) - (1.0 - MEAN[0]) / STD[0]).abs() < 1e-5);
        assert_eq!(at(0, 860, 10), 0.0, "padding is zero");
        // An output of 1 everywhere: the cropped-away rows stay 0.
        let out = vec![1.0f32; 864 * 320];
        let mut map = vec![7u8; 848 * 480];
        output_to_mono8(&out, 848, 480, &plan, &mut map);
        assert!(map[..160 * 848].iter().all(|&v| v == 0));
        assert!(map[160 * 848..].iter().all(|&v| v == 255));
        assert!(frame_to_input(&rgb[..100], 848, 480, 848 * 3, &plan).is_none());
    }

    #[test]
    fn examples_are_cropped_and_scaled_in_eight_bits() {
        let half = InputGeometry {
            scale: 0.5,
            ..InputGeometry::PAPER
        };
        let plan = half.plan(848, 480);
        let mut mono = vec![0u8; 848 * 480];
        mono[..160 * 848].fill(200); // cropped away
        mono[(300 * 848)..(302 * 848)].fill(100); // rows 140..142 of the crop: row 70 scaled
        let s = crop_scale_u8(&mono, 848, 480, 1, &plan).expect("scaled");
        assert_eq!(s.len(), 424 * 160);
        assert!(
            s.iter().all(|&v| v == 0 || v == 100),
            "no crop rows leak in"
        );
        assert!(s[70 * 424..71 * 424].iter().all(|&v| v == 100));
        assert_eq!(point_to_scaled(100.0, 300.0, &plan), Some((50, 70)));
        assert_eq!(point_to_scaled(100.0, 100.0, &plan), None);
        assert!(crop_scale_u8(&mono[..10], 848, 480, 1, &plan).is_none());
    }
}
