//! A camera frame to the policy's input, one path for training, evaluation and the node: the
//! whole frame scaled to the input size (bilinear, antialiased, by `fast_image_resize`), the
//! attention points drawn into it, and the ImageNet normalisation the ResNet expects.

use crate::config::MarkStyle;
use fast_image_resize::images::{TypedImage, TypedImageRef};
use fast_image_resize::{pixels::U8x3, FilterType, ResizeAlg, ResizeOptions, Resizer};
use gazeflow_msg::{ImageView, ViewError};
use gazeflow_nn::resnet::{MEAN, STD};

/// Why a frame cannot be the policy's input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    /// The frame's pixels do not fit its geometry.
    #[error(transparent)]
    Frame(#[from] ViewError),
    /// The frame has another pixel size than RGB8's 3 bytes.
    #[error("frame of {0} bytes a pixel, not RGB8's 3")]
    NotRgb8(usize),
    /// A side does not fit the resizer's u32.
    #[error("frame side beyond u32: {0}")]
    Side(#[from] std::num::TryFromIntError),
    /// The resizer refused a buffer for its size.
    #[error("cannot scale the frame: {0}")]
    Buffer(#[from] fast_image_resize::ImageBufferError),
    /// The resizer failed.
    #[error("cannot scale the frame: {0}")]
    Resize(#[from] fast_image_resize::ResizeError),
}

/// An RGB8 `frame` scaled to `input` (width, height), packed RGB8.
pub fn scale_frame(frame: ImageView<'_>, input: [usize; 2]) -> Result<Vec<u8>, InputError> {
    if frame.bytes_per_pixel() != 3 {
        return Err(InputError::NotRgb8(frame.bytes_per_pixel()));
    }
    let (width, height) = frame.size();
    let packed = frame.to_packed();
    let (w32, h32) = (u32::try_from(width)?, u32::try_from(height)?);
    // The typed resize: `Resizer::resize` dispatches over every pixel type at run time, and
    // its code for all thirteen is compiled into each crate that calls it.
    let src = TypedImageRef::<U8x3>::from_buffer(w32, h32, &packed)?;
    let mut out = vec![0u8; input[0] * input[1] * 3];
    let (dw, dh) = (u32::try_from(input[0])?, u32::try_from(input[1])?);
    let mut dst = TypedImage::<U8x3>::from_buffer(dw, dh, &mut out)?;
    let opts = ResizeOptions::new().resize_alg(ResizeAlg::Convolution(FilterType::Bilinear));
    Resizer::new().resize_typed(&src, &mut dst, &opts)?;
    Ok(out)
}

/// Frame pixels to input pixels.
pub fn scale_points(
    points: &[(f32, f32)],
    (width, height): (usize, usize),
    input: [usize; 2],
) -> Vec<(f32, f32)> {
    let sx = input[0] as f32 / width.max(1) as f32;
    let sy = input[1] as f32 / height.max(1) as f32;
    points.iter().map(|&(x, y)| (x * sx, y * sy)).collect()
}

/// Draws every point as an opaque disc: a pixel is marked when its centre lies within
/// `style.radius` of the point (points off the image mark only what they overlap).
pub fn draw_marks(rgb: &mut [u8], (w, h): (usize, usize), points: &[(f32, f32)], style: MarkStyle) {
    let r = style.radius;
    for &(px, py) in points {
        if !(px.is_finite() && py.is_finite()) {
            continue;
        }
        let x0 = (px - r - 0.5).floor().max(0.0) as usize;
        let y0 = (py - r - 0.5).floor().max(0.0) as usize;
        let x1 = ((px + r + 0.5).ceil().max(0.0) as usize).min(w);
        let y1 = ((py + r + 0.5).ceil().max(0.0) as usize).min(h);
        for y in y0..y1 {
            for x in x0..x1 {
                let (dx, dy) = (x as f32 + 0.5 - px, y as f32 + 0.5 - py);
                if dx * dx + dy * dy <= r * r {
                    rgb[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&style.rgb);
                }
            }
        }
    }
}

/// Packed RGB8 (`w` x `h`) into `out` as normalised CHW planes (`3 * w * h` values).
pub fn to_planes(rgb: &[u8], (w, h): (usize, usize), out: &mut [f32]) {
    let n = w * h;
    for (i, p) in rgb.chunks_exact(3).take(n).enumerate() {
        for c in 0..3 {
            out[c * n + i] = (p[c] as f32 / 255.0 - MEAN[c]) / STD[c];
        }
    }
}

/// The strongest points of an attention map (mono8, `w` x `h`): the maximum, then the maximum
/// outside `spacing` pixels of those taken, up to `count`, while at least `floor` (0..1) of the
/// first. What `predicted` marks are made of.
pub fn peaks(
    map: &[u8],
    (w, h): (usize, usize),
    count: usize,
    spacing: f32,
    floor: f32,
) -> Vec<(f32, f32)> {
    let mut taken: Vec<(f32, f32)> = Vec::new();
    let mut first = None::<u8>;
    for _ in 0..count {
        let mut best = None::<(u8, usize)>;
        for (i, &v) in map.iter().take(w * h).enumerate() {
            if v == 0 || best.is_some_and(|(b, _)| v <= b) {
                continue;
            }
            let (x, y) = ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            let near = taken
                .iter()
                .any(|&(tx, ty)| (tx - x).powi(2) + (ty - y).powi(2) < spacing * spacing);
            if !near {
                best = Some((v, i));
            }
        }
        let Some((v, i)) = best else { break };
        let top = *first.get_or_insert(v);
        if (v as f32) < floor * top as f32 {
            break;
        }
        taken.push(((i % w) as f32 + 0.5, (i / w) as f32 + 0.5));
    }
    taken
}

/// Points taken from a predicted map as `predicted` marks: up to three peaks, at least a tenth
/// of the frame's width apart, each at least half the strongest. One rule for training, the
/// node and the closed-loop evaluation.
pub fn predicted_points(map: &[u8], (w, h): (usize, usize)) -> Vec<(f32, f32)> {
    peaks(map, (w, h), 3, 0.1 * w as f32, 0.5)
}
