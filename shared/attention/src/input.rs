//! Camera frames to model input and model output back to attention maps, per
//! [`crate::config::InputGeometry`]: crop the upper part away, scale (area average when
//! shrinking, bilinear when growing), normalise with the ImageNet statistics smp's ResNet
//! encoders expect, zero-pad right and bottom; and the reverse for the output, whose cropped-away
//! rows are 0 (no attention predicted there).

use crate::config::Plan;
use gazeflow_msg::ImageView;

pub use gazeflow_nn::resnet::{MEAN, STD};
/// The one map resampler, shared with the metrics (re-exported where the models used it).
pub use gazeflow_saliency::resize_plane;

/// An RGB8 frame as the model's CHW input of size `plan.padded`; `None` when it is not RGB8
/// or not the size `plan` was made for.
pub fn frame_to_input(frame: &ImageView<'_>, plan: &Plan) -> Option<Vec<f32>> {
    if frame.bytes_per_pixel() != 3 || !fits(frame, plan) {
        return None;
    }
    let (sw, sh) = plan.scaled;
    let (pw, ph) = plan.padded;
    let mut out = vec![0.0f32; 3 * pw * ph];
    for (c, scaled) in scaled_planes(frame, plan).iter().enumerate() {
        let dst = &mut out[c * pw * ph..(c + 1) * pw * ph];
        for y in 0..sh {
            for x in 0..sw {
                dst[y * pw + x] = (scaled[y * sw + x] / 255.0 - MEAN[c]) / STD[c];
            }
        }
    }
    Some(out)
}

/// Whether `plan` was made for an image of this size (the crop is the full width and lies
/// within the rows).
fn fits(img: &ImageView<'_>, plan: &Plan) -> bool {
    plan.crop.0 == img.width() && plan.top + plan.crop.1 <= img.height()
}

/// Each channel of the crop of an interleaved 8-bit image scaled to `plan.scaled`, in
/// 0..255: the one scaling of model inputs, for inference and for training examples alike.
/// The caller has checked that `plan` [`fits`] the image.
fn scaled_planes(img: &ImageView<'_>, plan: &Plan) -> Vec<Vec<f32>> {
    let (cw, ch) = plan.crop;
    let (sw, sh) = plan.scaled;
    let channels = img.bytes_per_pixel();
    if sw > 0 && sh > 0 && cw % sw == 0 && ch % sh == 0 {
        return box_planes(img, plan, (cw / sw, ch / sh));
    }
    (0..channels)
        .map(|c| {
            let mut plane = vec![0.0f32; cw * ch];
            for y in 0..ch {
                let row = img.row(plan.top + y);
                for x in 0..cw {
                    plane[y * cw + x] = f32::from(row[x * channels + c]);
                }
            }
            resize_plane(&plane, cw, ch, sw, sh)
        })
        .collect()
}

/// [`scaled_planes`] for a crop `kx` x `ky` times the scaled size: the mean of each block
/// (what `resize_plane`'s area average is at such a factor, bit for bit when the factors are
/// powers of two, as the small preset's 4), summed in integers straight from the 8-bit rows.
/// The general path's float plane of the whole crop per channel was most of the input's cost.
fn box_planes(img: &ImageView<'_>, plan: &Plan, (kx, ky): (usize, usize)) -> Vec<Vec<f32>> {
    let (cw, _) = plan.crop;
    let channels = img.bytes_per_pixel();
    let (sw, sh) = plan.scaled;
    let mut planes = vec![vec![0.0f32; sw * sh]; channels];
    let mut sums = vec![0u32; cw * channels];
    let norm = 1.0 / (kx * ky) as f32;
    for y in 0..sh {
        sums.fill(0);
        for r in 0..ky {
            let row = img.row(plan.top + y * ky + r);
            for (s, &v) in sums.iter_mut().zip(row) {
                *s += u32::from(v);
            }
        }
        for (x, block) in sums.chunks_exact(kx * channels).enumerate() {
            for (c, plane) in planes.iter_mut().enumerate() {
                let total: u32 = block.iter().skip(c).step_by(channels).sum();
                plane[y * sw + x] = total as f32 * norm;
            }
        }
    }
    planes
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

/// An 8-bit image of the full frame (its channels interleaved) cropped and scaled to
/// `plan.scaled`, still 8-bit: how training examples are kept in memory (a quarter of the
/// bytes of the f32 input at the small model's scale). `None` when `plan` is for another size.
pub fn crop_scale_u8(img: &ImageView<'_>, plan: &Plan) -> Option<Vec<u8>> {
    if !fits(img, plan) {
        return None;
    }
    let (sw, sh) = plan.scaled;
    let channels = img.bytes_per_pixel();
    let mut out = vec![0u8; sw * sh * channels];
    for (c, scaled) in scaled_planes(img, plan).iter().enumerate() {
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
        let view = ImageView::packed(&rgb, (848, 480), 3).expect("view");
        let input = frame_to_input(&view, &plan).expect("input");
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
        let other = InputGeometry::PAPER.plan(640, 480);
        assert!(
            frame_to_input(&view, &other).is_none(),
            "a plan for another size"
        );
        let mono = ImageView::packed(&rgb[..848 * 480], (848, 480), 1).expect("view");
        assert!(frame_to_input(&mono, &plan).is_none(), "not RGB8");
    }

    #[test]
    fn the_block_mean_is_the_area_average() {
        let mut rng = gazeflow_nn::augment::seeded(7);
        // The small preset's factor 4 and 2 (bit for bit), and 5, where 1/5 rounds.
        for (w, scale, tolerance) in [(848, 0.25, 0.0), (848, 0.5, 0.0), (900, 0.2, 1e-3)] {
            let h = 480;
            let px: Vec<u8> = (0..w * h * 3)
                .map(|_| gazeflow_nn::augment::below(&mut rng, 256) as u8)
                .collect();
            let plan = InputGeometry {
                scale,
                ..InputGeometry::PAPER
            }
            .plan(w, h);
            let (cw, ch) = plan.crop;
            let (sw, sh) = plan.scaled;
            assert_eq!((cw % sw, ch % sh), (0, 0), "an integer factor at {scale}");
            let view = ImageView::packed(&px, (w, h), 3).expect("view");
            let fast = box_planes(&view, &plan, (cw / sw, ch / sh));
            for (c, fast) in fast.iter().enumerate() {
                let plane: Vec<f32> = (0..cw * ch)
                    .map(|i| f32::from(px[(plan.top * w + i) * 3 + c]))
                    .collect();
                let general = resize_plane(&plane, cw, ch, sw, sh);
                let diff = fast
                    .iter()
                    .zip(&general)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0f32, f32::max);
                assert!(diff <= tolerance, "scale {scale}, channel {c}: {diff}");
            }
        }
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
        let view = ImageView::packed(&mono, (848, 480), 1).expect("view");
        let s = crop_scale_u8(&view, &plan).expect("scaled");
        assert_eq!(s.len(), 424 * 160);
        assert!(
            s.iter().all(|&v| v == 0 || v == 100),
            "no crop rows leak in"
        );
        assert!(s[70 * 424..71 * 424].iter().all(|&v| v == 100));
        assert_eq!(point_to_scaled(100.0, 300.0, &plan), Some((50, 70)));
        assert_eq!(point_to_scaled(100.0, 100.0, &plan), None);
        let other = half.plan(424, 480);
        assert!(
            crop_scale_u8(&view, &other).is_none(),
            "a plan for another size"
        );
    }
}
