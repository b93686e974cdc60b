//! Keypoints and descriptors: FAST-9 corners (imageproc), thinned by non-maximum suppression
//! and spread over a grid, each described by a 256-bit BRIEF string on a fixed test pattern
//! so descriptors from different runs and machines compare.

use gazeflow_msg::ImageView;
use image::GrayImage;
use imageproc::binary_descriptors::brief::{brief, TestPair};
use imageproc::corners::{corners_fast9, Corner};
use imageproc::point::Point;

/// Bits per descriptor.
pub const DESCRIPTOR_BITS: usize = 256;
/// A BRIEF descriptor needs this many pixels of image on every side of its keypoint.
pub const BORDER: u32 = 18;

/// Keypoints of one image region and their descriptors.
#[derive(Debug, Clone, Default)]
pub struct Features {
    /// Pixel centres `(x + 0.5, y + 0.5)` in the full image's coordinates.
    pub points: Vec<(f64, f64)>,
    /// One descriptor per point.
    pub descriptors: Vec<[u128; 2]>,
}

impl Features {
    /// Number of keypoints.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// An axis-aligned pixel rectangle `[x0, x1) x [y0, y1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// One past the right column.
    pub x1: u32,
    /// One past the bottom row.
    pub y1: u32,
}

impl Rect {
    /// The whole of a `w` x `h` image.
    pub fn full(w: u32, h: u32) -> Self {
        Self {
            x0: 0,
            y0: 0,
            x1: w,
            y1: h,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }
}

/// Finds and describes keypoints.
#[derive(Debug, Clone)]
pub struct Detector {
    pairs: Vec<TestPair>,
    /// FAST intensity threshold.
    pub fast_threshold: u8,
    /// Grid cells per axis that keypoints are spread over.
    pub grid: (u32, u32),
}

impl Default for Detector {
    fn default() -> Self {
        Self::new(10)
    }
}

impl Detector {
    /// A detector with the given FAST threshold and the fixed BRIEF pattern.
    pub fn new(fast_threshold: u8) -> Self {
        Self {
            pairs: test_pattern(),
            fast_threshold,
            grid: (8, 6),
        }
    }

    /// Up to `max` keypoints inside `roi` of `img`, best FAST score per grid cell first;
    /// `keep(x, y)` (pixel centre, full-image coordinates) can veto points.
    pub fn detect(
        &self,
        img: &GrayImage,
        roi: Rect,
        max: usize,
        keep: &dyn Fn(f64, f64) -> bool,
    ) -> Features {
        let roi = Rect {
            x0: roi.x0.min(img.width()),
            y0: roi.y0.min(img.height()),
            x1: roi.x1.min(img.width()),
            y1: roi.y1.min(img.height()),
        };
        if roi.width() <= 2 * BORDER + 2 || roi.height() <= 2 * BORDER + 2 || max == 0 {
            return Features::default();
        }
        let crop =
            image::imageops::crop_imm(img, roi.x0, roi.y0, roi.width(), roi.height()).to_image();
        let corners = corners_fast9(&crop, self.fast_threshold);
        let corners = imageproc::suppress::local_maxima(&corners, 3);
        let (w, h) = (crop.width(), crop.height());
        let inside = |c: &Corner| {
            c.x > BORDER && c.y > BORDER && c.x + BORDER < w && c.y + BORDER < h && {
                let (x, y) = ((c.x + roi.x0) as f64 + 0.5, (c.y + roi.y0) as f64 + 0.5);
                keep(x, y)
            }
        };
        let mut kept: Vec<Corner> = corners.into_iter().filter(inside).collect();
        spread(&mut kept, w, h, self.grid, max);
        let pts: Vec<Point<u32>> = kept.iter().map(|c| Point::new(c.x, c.y)).collect();
        let Ok((descs, _)) = brief(&crop, &pts, DESCRIPTOR_BITS, Some(&self.pairs)) else {
            // Only reachable if a point were too close to the edge, which `inside` rules out.
            return Features::default();
        };
        Features {
            points: kept
                .iter()
                .map(|c| ((c.x + roi.x0) as f64 + 0.5, (c.y + roi.y0) as f64 + 0.5))
                .collect(),
            descriptors: descs.iter().map(|d| [d.bits[0], d.bits[1]]).collect(),
        }
    }
}

/// Keeps at most `max` corners, the strongest of each grid cell first so all parts of the
/// image contribute (RANSAC and the fitted map do better with spread-out matches).
fn spread(corners: &mut Vec<Corner>, w: u32, h: u32, grid: (u32, u32), max: usize) {
    if corners.len() <= max {
        return;
    }
    let cell = |c: &Corner| {
        let gx = (c.x * grid.0 / w.max(1)).min(grid.0 - 1);
        let gy = (c.y * grid.1 / h.max(1)).min(grid.1 - 1);
        gy * grid.0 + gx
    };
    corners.sort_by(|a, b| cell(a).cmp(&cell(b)).then(b.score.total_cmp(&a.score)));
    // Rank within the cell, then take rank 0 of every cell, rank 1, ...
    let mut ranked: Vec<(u32, usize)> = Vec::with_capacity(corners.len());
    let mut prev = u32::MAX;
    let mut rank = 0;
    for (i, c) in corners.iter().enumerate() {
        let k = cell(c);
        rank = if k == prev { rank + 1 } else { 0 };
        prev = k;
        ranked.push((rank, i));
    }
    ranked.sort_by_key(|&(r, i)| (r, std::cmp::Reverse((corners[i].score * 1000.0) as i64)));
    let keep: Vec<Corner> = ranked.iter().take(max).map(|&(_, i)| corners[i]).collect();
    *corners = keep;
}

/// The BRIEF test pairs: Gaussian around the patch centre (sigma 6.6 in a 32-pixel patch, as
/// Calonder et al.), drawn once from a fixed seed.
fn test_pattern() -> Vec<TestPair> {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0x0123_4567_89AB_CDEF);
    let mut uniform = move || rng.random::<f64>();
    let mut gauss = move || {
        // Box-Muller.
        let (u1, u2) = (uniform().max(1e-12), uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let mut pairs = Vec::with_capacity(DESCRIPTOR_BITS);
    while pairs.len() < DESCRIPTOR_BITS {
        let mut c = || 16.0 + 6.6 * gauss();
        let (x0, y0, x1, y1) = (c(), c(), c(), c());
        let ok = |v: f64| (0.0..31.0).contains(&v);
        if ok(x0) && ok(y0) && ok(x1) && ok(y1) {
            pairs.push(TestPair {
                p0: Point::new(x0 as u32, y0 as u32),
                p1: Point::new(x1 as u32, y1 as u32),
            });
        }
    }
    pairs
}

/// Luma of RGB8 pixels as a gray image; `None` for another pixel size or a side beyond u32.
pub fn gray_from_rgb8(frame: &ImageView<'_>) -> Option<GrayImage> {
    let (w, h) = frame.size();
    if frame.bytes_per_pixel() != 3 {
        return None;
    }
    let mut out = GrayImage::new(u32::try_from(w).ok()?, u32::try_from(h).ok()?);
    for (dst, src) in out.chunks_exact_mut(w).zip(frame.rows()) {
        for (d, p) in dst.iter_mut().zip(src.chunks_exact(3)) {
            *d = ((77 * p[0] as u32 + 150 * p[1] as u32 + 29 * p[2] as u32 + 128) >> 8) as u8;
        }
    }
    Some(out)
}

/// `img` resized to `w` x `h` with a bilinear (triangle) filter: antialiased when shrinking.
pub fn resize(img: &GrayImage, w: u32, h: u32) -> GrayImage {
    use fast_image_resize::images::{TypedImage, TypedImageRef};
    use fast_image_resize::{pixels::U8, FilterType, ResizeAlg, ResizeOptions, Resizer};
    let fallback = || image::imageops::resize(img, w, h, image::imageops::FilterType::Triangle);
    // The typed resize: `Resizer::resize` compiles its code for all thirteen pixel types here.
    let Ok(src) = TypedImageRef::<U8>::from_buffer(img.width(), img.height(), img.as_raw()) else {
        return fallback();
    };
    let mut out = vec![0u8; w as usize * h as usize];
    let Ok(mut dst) = TypedImage::<U8>::from_buffer(w, h, &mut out) else {
        return fallback();
    };
    let opts = ResizeOptions::new().resize_alg(ResizeAlg::Convolution(FilterType::Bilinear));
    if Resizer::new().resize_typed(&src, &mut dst, &opts).is_err() {
        return fallback();
    }
    GrayImage::from_raw(w, h, out).unwrap_or_else(fallback)
}

/// A gray image the size of `roi` whose pixel `(i, j)` shows `src` at `map(roi.x0 + i + 0.5,
/// roi.y0 + j + 0.5)` (bilinear); black where that falls outside `src`.
pub fn warp_into_roi(src: &GrayImage, roi: Rect, map: &crate::Homography) -> GrayImage {
    let (sw, sh) = (src.width() as usize, src.height() as usize);
    let px = src.as_raw();
    let mut out = GrayImage::new(roi.width(), roi.height());
    let h = &map.0;
    let w_out = roi.width() as usize;
    for (j, row) in out.chunks_exact_mut(w_out.max(1)).enumerate() {
        let y = (roi.y0 as usize + j) as f64 + 0.5;
        let x0 = roi.x0 as f64 + 0.5;
        // Homogeneous coordinates step linearly along a row.
        let (mut a, mut b, mut c) = (
            h[0] * x0 + h[1] * y + h[2],
            h[3] * x0 + h[4] * y + h[5],
            h[6] * x0 + h[7] * y + h[8],
        );
        // Exact projections every SPAN pixels, linear in between: the screen's perspective
        // bends a 16-pixel span by far less than a hundredth of a pixel.
        const SPAN: usize = 16;
        let (mut u0, mut v0) = (a / c - 0.5, b / c - 0.5);
        let (mut du, mut dv) = (0.0, 0.0);
        for (i, d) in row.iter_mut().enumerate() {
            if i % SPAN == 0 {
                let (a1, b1, c1) = (
                    a + h[0] * SPAN as f64,
                    b + h[3] * SPAN as f64,
                    c + h[6] * SPAN as f64,
                );
                let (u1, v1) = (a1 / c1 - 0.5, b1 / c1 - 0.5);
                du = (u1 - u0) / SPAN as f64;
                dv = (v1 - v0) / SPAN as f64;
                (a, b, c) = (a1, b1, c1);
            }
            let (u, v) = (u0, v0);
            u0 += du;
            v0 += dv;
            if !(u >= 0.0 && v >= 0.0 && u < (sw - 1) as f64 && v < (sh - 1) as f64) {
                continue;
            }
            let (xi, yi) = (u as usize, v as usize);
            let (fx, fy) = ((u - xi as f64) as f32, (v - yi as f64) as f32);
            let i = yi * sw + xi;
            let (p00, p01, p10, p11) = (
                px[i] as f32,
                px[i + 1] as f32,
                px[i + sw] as f32,
                px[i + sw + 1] as f32,
            );
            let top = p00 + (p01 - p00) * fx;
            let bottom = p10 + (p11 - p10) * fx;
            *d = (top + (bottom - top) * fy + 0.5) as u8;
        }
    }
    out
}
