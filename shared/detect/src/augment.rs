//! The detector's training augmentation, as the paper (YOLOv7's): Mosaic (four images in a
//! 2x2 canvas around a random centre), a random affine (scale 1 +- 0.5, translation +- 0.2 of
//! the size), horizontal flip and HSV on the colour channels only. Geometry moves every
//! channel together, so a 4th (attention) channel stays aligned with the image, and the boxes
//! move with them (cut to the image; ones left too small or too thin are dropped).

use crate::boxes::BBox;
use crate::config::Letterbox;
use gazeflow_nn::augment::{below, hsv_jitter, unit, Hsv, Rng};

/// The grey YOLO pads colour with; the attention channel pads with 0 (no attention).
pub const PAD_COLOUR: u8 = 114;

/// An image of `channels` bytes per pixel (RGB, or RGB + attention) with its objects.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Bytes per pixel: 3 or 4.
    pub channels: usize,
    /// Packed pixels, row-major.
    pub pixels: Vec<u8>,
    /// `(class, box in pixels)`.
    pub objects: Vec<(usize, BBox)>,
}

/// How strongly to augment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AugmentParams {
    /// Mosaic on (the default) or off (the paper's ablation).
    pub mosaic: bool,
    /// Scale gain range: 1 +- this.
    pub scale: f32,
    /// Translation range, as a fraction of the size.
    pub translate: f32,
    /// Probability of a horizontal flip.
    pub flip: f32,
    /// HSV gains (colour channels only).
    pub hsv: Hsv,
}

impl Default for AugmentParams {
    fn default() -> Self {
        Self {
            mosaic: true,
            scale: 0.5,
            translate: 0.2,
            flip: 0.5,
            hsv: Hsv::default(),
        }
    }
}

fn pad_of(channel: usize) -> u8 {
    if channel < 3 {
        PAD_COLOUR
    } else {
        0
    }
}

fn blank(width: usize, height: usize, channels: usize) -> Sample {
    let pad: Vec<u8> = (0..channels).map(pad_of).collect();
    let pixels = pad.repeat(width * height);
    Sample {
        width,
        height,
        channels,
        pixels,
        objects: Vec::new(),
    }
}

/// Where one output column (or row) reads in the source: the two neighbours and the weight of
/// the second, or `None` outside the source (padding).
#[derive(Clone, Copy)]
struct Tap {
    i0: usize,
    i1: usize,
    a: f32,
}

/// Bilinear taps (pixel centres at +0.5) of outputs `from..to` mapped by `out = src * scale +
/// offset` into a source of `len` pixels.
fn taps(from: usize, to: usize, scale: f32, offset: f32, len: usize) -> Vec<Option<Tap>> {
    (from..to)
        .map(|d| {
            let f = (d as f32 + 0.5 - offset) / scale - 0.5;
            if f < -0.5 || f > len as f32 - 0.5 {
                return None;
            }
            let f0 = f.floor();
            let idx = |v: f32| (v.max(0.0) as usize).min(len - 1);
            Some(Tap {
                i0: idx(f0),
                i1: idx(f0 + 1.0),
                a: f - f0,
            })
        })
        .collect()
}

/// `src` mapped by `out = src * scale + offset` into `dst`, only inside the rectangle
/// `x0..x1` x `y0..y1`; boxes follow, cut to that rectangle, and those left under 2 pixels a
/// side, under 10% of their area, or thinner than 1:20 are dropped (the reference's rule).
fn warp_into(dst: &mut Sample, src: &Sample, scale: f32, offset: (f32, f32), rect: [usize; 4]) {
    let [x0, y0, x1, y1] = rect;
    if src.width == 0 || src.height == 0 || scale <= 0.0 {
        return;
    }
    let (x1, y1) = (x1.min(dst.width), y1.min(dst.height));
    // The warp is separable: columns and rows have their taps computed once.
    let xs = taps(x0, x1.max(x0), scale, offset.0, src.width);
    let ys = taps(y0, y1.max(y0), scale, offset.1, src.height);
    let rows = (y0..y1).zip(&ys);
    let cols = (x0, x1.max(x0));
    match (dst.channels, src.channels) {
        (3, 3) => warp_pixels::<3>(dst, src, cols, rows, &xs),
        (4, 4) => warp_pixels::<4>(dst, src, cols, rows, &xs),
        _ => warp_pixels_any(dst, src, cols, rows, &xs),
    }
    move_objects(dst, src, scale, offset, [x0, y0, x1, y1]);
}

/// The bilinear warp's pixels for `C` channels on both sides (the training path): the same
/// arithmetic as [`warp_pixels_any`], with each row's two source rows and each pixel's
/// neighbours found once.
fn warp_pixels<'a, const C: usize>(
    dst: &mut Sample,
    src: &Sample,
    (x0, x1): (usize, usize),
    rows: impl Iterator<Item = (usize, &'a Option<Tap>)>,
    xs: &[Option<Tap>],
) {
    let pad: [u8; C] = std::array::from_fn(pad_of);
    let (sw, dw) = (src.width, dst.width);
    for (y, ty) in rows {
        let row = &mut dst.pixels[(y * dw + x0) * C..(y * dw + x1) * C];
        let Some(ty) = ty else {
            for out in row.chunks_exact_mut(C) {
                out.copy_from_slice(&pad);
            }
            continue;
        };
        let r0 = &src.pixels[ty.i0 * sw * C..(ty.i0 + 1) * sw * C];
        let r1 = &src.pixels[ty.i1 * sw * C..(ty.i1 + 1) * sw * C];
        let (ay, nay) = (ty.a, 1.0 - ty.a);
        for (out, tx) in row.chunks_exact_mut(C).zip(xs) {
            let Some(tx) = tx else {
                out.copy_from_slice(&pad);
                continue;
            };
            let (ax, nax) = (tx.a, 1.0 - tx.a);
            let (a0, a1) = (tx.i0 * C, tx.i1 * C);
            let (p00, p10) = (&r0[a0..a0 + C], &r0[a1..a1 + C]);
            let (p01, p11) = (&r1[a0..a0 + C], &r1[a1..a1 + C]);
            for c in 0..C {
                let top = f32::from(p00[c]) * nax + f32::from(p10[c]) * ax;
                let bottom = f32::from(p01[c]) * nax + f32::from(p11[c]) * ax;
                // Values are 0..255: adding 0.5 and truncating rounds to nearest.
                out[c] = (top * nay + bottom * ay + 0.5) as u8;
            }
        }
    }
}

/// The bilinear warp's pixels for any channel counts (the shared ones are written).
fn warp_pixels_any<'a>(
    dst: &mut Sample,
    src: &Sample,
    (x0, x1): (usize, usize),
    rows: impl Iterator<Item = (usize, &'a Option<Tap>)>,
    xs: &[Option<Tap>],
) {
    let ch = dst.channels.min(src.channels);
    let (sw, sc, dc) = (src.width, src.channels, dst.channels);
    for (y, ty) in rows {
        let row = &mut dst.pixels[y * dst.width * dc..(y + 1) * dst.width * dc];
        for (x, tx) in (x0..x1).zip(xs) {
            let out = &mut row[x * dc..x * dc + ch];
            let (Some(tx), Some(ty)) = (tx, ty) else {
                for (c, v) in out.iter_mut().enumerate() {
                    *v = pad_of(c);
                }
                continue;
            };
            let p = |yi: usize, xi: usize| (yi * sw + xi) * sc;
            let (p00, p10, p01, p11) = (
                p(ty.i0, tx.i0),
                p(ty.i0, tx.i1),
                p(ty.i1, tx.i0),
                p(ty.i1, tx.i1),
            );
            for (c, v) in out.iter_mut().enumerate() {
                let px = |o: usize| f32::from(src.pixels[o + c]);
                let top = px(p00) * (1.0 - tx.a) + px(p10) * tx.a;
                let bottom = px(p01) * (1.0 - tx.a) + px(p11) * tx.a;
                *v = (top * (1.0 - ty.a) + bottom * ty.a + 0.5) as u8;
            }
        }
    }
}

/// `src`'s boxes mapped like its pixels into `dst`, cut to `rect`; those left under 2 pixels
/// a side, under 10% of their area, or thinner than 1:20 are dropped.
fn move_objects(dst: &mut Sample, src: &Sample, scale: f32, offset: (f32, f32), rect: [usize; 4]) {
    let [x0, y0, x1, y1] = rect;
    for &(class, b) in &src.objects {
        let moved = BBox {
            x0: b.x0 * scale + offset.0,
            y0: b.y0 * scale + offset.1,
            x1: b.x1 * scale + offset.0,
            y1: b.y1 * scale + offset.1,
        };
        let cut = BBox {
            x0: moved.x0.clamp(x0 as f32, x1 as f32),
            y0: moved.y0.clamp(y0 as f32, y1 as f32),
            x1: moved.x1.clamp(x0 as f32, x1 as f32),
            y1: moved.y1.clamp(y0 as f32, y1 as f32),
        };
        let (w, h) = (cut.width(), cut.height());
        let aspect = (w / h.max(1e-6)).max(h / w.max(1e-6));
        if w > 2.0 && h > 2.0 && cut.area() > 0.1 * moved.area() && aspect < 20.0 {
            dst.objects.push((class, cut));
        }
    }
}

/// `src` mapped by `out = src * scale + offset` into a new `width` x `height` sample.
pub fn warp(src: &Sample, width: usize, height: usize, scale: f32, offset: (f32, f32)) -> Sample {
    let mut out = blank(width, height, src.channels);
    warp_into(&mut out, src, scale, offset, [0, 0, width, height]);
    out
}

/// `frame` scaled to fit `input` (`[width, height]`) at the top-left, padded right and bottom:
/// the network's view of a frame, for training as at inference.
pub fn letterbox(frame: &Sample, input: [usize; 2]) -> Sample {
    let lb = Letterbox::fit([frame.width, frame.height], input);
    warp(frame, input[0], input[1], lb.scale, (0.0, 0.0))
}

/// Four samples in a 2x2 mosaic of `size`: a canvas twice the size, split at a random centre
/// in its middle half, each sample scaled to fit its quarter's input size and placed against
/// the centre; then the random affine crops the middle `size` back out.
pub fn mosaic(parts: [&Sample; 4], size: [usize; 2], p: &AugmentParams, rng: &mut Rng) -> Sample {
    let [w, h] = size;
    let channels = parts[0].channels;
    let (cw, ch) = (2 * w, 2 * h);
    let xc = w as f32 * (0.5 + unit(rng));
    let yc = h as f32 * (0.5 + unit(rng));
    let mut canvas = blank(cw, ch, channels);
    for (k, part) in parts.iter().enumerate() {
        let lb = Letterbox::fit([part.width, part.height], size);
        let (pw, ph) = (lb.size[0] as f32, lb.size[1] as f32);
        // Quarter k: 0 top-left, 1 top-right, 2 bottom-left, 3 bottom-right of the centre.
        let ox = if k % 2 == 0 { xc - pw } else { xc };
        let oy = if k < 2 { yc - ph } else { yc };
        let (x0, x1) = (ox.max(0.0) as usize, ((ox + pw).max(0.0) as usize).min(cw));
        let (y0, y1) = (oy.max(0.0) as usize, ((oy + ph).max(0.0) as usize).min(ch));
        warp_into(&mut canvas, part, lb.scale, (ox, oy), [x0, y0, x1, y1]);
    }
    // The random affine about the canvas centre: its middle `size` (at scale 1) is the output.
    random_affine(&canvas, size, p, rng)
}

/// A random scale about the centre of `src` and a random translation, into `size`.
fn random_affine(src: &Sample, size: [usize; 2], p: &AugmentParams, rng: &mut Rng) -> Sample {
    let s = 1.0 + p.scale * (2.0 * unit(rng) - 1.0);
    let [w, h] = size;
    let (cx, cy) = (src.width as f32 / 2.0, src.height as f32 / 2.0);
    let tx = w as f32 * (0.5 + p.translate * (2.0 * unit(rng) - 1.0));
    let ty = h as f32 * (0.5 + p.translate * (2.0 * unit(rng) - 1.0));
    // Centre the source at the origin, scale, then put it at (tx, ty) of the output.
    warp(src, w, h, s, (tx - cx * s, ty - cy * s))
}

/// One training sample at `size` from `pool` (mosaic of `first` and three random others when
/// on, else `first` letterboxed), then affine (without mosaic), flip and HSV.
pub fn augment(
    pool: &[Sample],
    first: usize,
    size: [usize; 2],
    p: &AugmentParams,
    rng: &mut Rng,
) -> Sample {
    let mut s = if p.mosaic && !pool.is_empty() {
        let pick = |rng: &mut Rng| &pool[below(rng, pool.len())];
        let (b, c, d) = (pick(rng), pick(rng), pick(rng));
        mosaic([&pool[first], b, c, d], size, p, rng)
    } else {
        let boxed = letterbox(&pool[first], size);
        random_affine(&boxed, size, p, rng)
    };
    if unit(rng) < p.flip {
        flip(&mut s);
    }
    hsv_jitter(&mut s.pixels, s.channels, p.hsv, rng);
    s
}

/// Mirrors a sample left-right, its boxes with it.
pub fn flip(s: &mut Sample) {
    gazeflow_nn::augment::flip_h(&mut s.pixels, s.width, s.channels);
    let w = s.width as f32;
    for (_, b) in &mut s.objects {
        *b = BBox {
            x0: w - b.x1,
            x1: w - b.x0,
            ..*b
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gazeflow_nn::augment::seeded;

    /// A 4-channel sample whose boxes are bright (255) in red and in the attention channel,
    /// on a dark (10) background.
    fn marked(width: usize, height: usize, boxes: &[BBox]) -> Sample {
        let mut pixels = vec![10u8; width * height * 4];
        for b in boxes {
            for y in b.y0 as usize..b.y1 as usize {
                for x in b.x0 as usize..b.x1 as usize {
                    let at = (y * width + x) * 4;
                    pixels[at] = 255;
                    pixels[at + 3] = 255;
                }
            }
        }
        Sample {
            width,
            height,
            channels: 4,
            pixels,
            objects: boxes.iter().map(|b| (0, *b)).collect(),
        }
    }

    fn px(s: &Sample, x: usize, y: usize, c: usize) -> u8 {
        s.pixels[(y * s.width + x) * s.channels + c]
    }

    fn b(x0: f32, y0: f32, x1: f32, y1: f32) -> BBox {
        BBox { x0, y0, x1, y1 }
    }

    #[test]
    fn letterbox_scales_frame_and_boxes_alike() {
        let frame = marked(848, 480, &[b(100.0, 100.0, 300.0, 200.0)]);
        let s = letterbox(&frame, [320, 192]);
        let scale = 320.0 / 848.0;
        let (_, got) = s.objects[0];
        assert!((got.x0 - 100.0 * scale).abs() < 1e-3 && (got.y1 - 200.0 * scale).abs() < 1e-3);
        // Below the scaled frame (181 rows) is padding: grey colour, no attention.
        assert_eq!((px(&s, 10, 190, 0), px(&s, 10, 190, 3)), (PAD_COLOUR, 0));
        let (cx, cy) = got.centre();
        assert_eq!(
            (
                px(&s, cx as usize, cy as usize, 0),
                px(&s, cx as usize, cy as usize, 3)
            ),
            (255, 255)
        );
    }

    #[test]
    fn mosaic_moves_boxes_image_and_attention_together() {
        let pool: Vec<Sample> = (0..4)
            .map(|k| {
                let o = 40.0 * k as f32;
                marked(
                    424,
                    240,
                    &[
                        b(50.0 + o, 40.0, 120.0 + o, 110.0),
                        b(300.0, 150.0 - o / 2.0, 380.0, 200.0 - o / 2.0),
                    ],
                )
            })
            .collect();
        let p = AugmentParams {
            hsv: Hsv {
                h: 0.0,
                s: 0.0,
                v: 0.0,
            },
            flip: 0.5,
            ..AugmentParams::default()
        };
        let mut seen = 0;
        for seed in 0..12 {
            let s = augment(&pool, seed as usize % 4, [320, 192], &p, &mut seeded(seed));
            assert_eq!((s.width, s.height, s.channels), (320, 192, 4));
            for &(_, bb) in &s.objects {
                assert!(
                    bb.x0 >= 0.0 && bb.y0 >= 0.0 && bb.x1 <= 320.0 && bb.y1 <= 192.0,
                    "{bb:?}"
                );
                // The box's inside is the bright mark, in the colour and the attention channel.
                let (cx, cy) = bb.centre();
                if bb.width() > 6.0 && bb.height() > 6.0 {
                    assert!(
                        px(&s, cx as usize, cy as usize, 0) > 200,
                        "seed {seed}: {bb:?}"
                    );
                    assert!(
                        px(&s, cx as usize, cy as usize, 3) > 200,
                        "seed {seed}: {bb:?}"
                    );
                    seen += 1;
                }
            }
            // Everywhere, the attention channel is bright exactly where the colour mark is.
            for y in 0..192 {
                for x in 0..320 {
                    let (r, a) = (px(&s, x, y, 0) as i32, px(&s, x, y, 3) as i32);
                    if r > 230 || a > 230 {
                        assert!(
                            (r - a).abs() < 40,
                            "seed {seed} at ({x}, {y}): red {r}, attention {a}"
                        );
                    }
                }
            }
        }
        assert!(seen > 12, "too few boxes survived the mosaics: {seen}");
    }

    #[test]
    fn flip_mirrors_boxes() {
        let mut s = marked(100, 50, &[b(10.0, 5.0, 30.0, 20.0)]);
        flip(&mut s);
        assert_eq!(s.objects[0].1, b(70.0, 5.0, 90.0, 20.0));
        assert_eq!(px(&s, 80, 10, 3), 255);
    }

    /// The warp through the path for any channel counts, the code every warp took before the
    /// fast path (pixels only), which training must match bit for bit: cells of a running
    /// experiment mix binaries from before and after.
    fn warp_reference(
        dst: &mut Sample,
        src: &Sample,
        scale: f32,
        offset: (f32, f32),
        rect: [usize; 4],
    ) {
        let [x0, y0, x1, y1] = rect;
        let (x1, y1) = (x1.min(dst.width), y1.min(dst.height));
        let xs = taps(x0, x1.max(x0), scale, offset.0, src.width);
        let ys = taps(y0, y1.max(y0), scale, offset.1, src.height);
        warp_pixels_any(dst, src, (x0, x1.max(x0)), (y0..y1).zip(&ys), &xs);
    }

    #[test]
    fn fast_warp_matches_the_reference_bit_for_bit() {
        let mut rng = seeded(7);
        for round in 0..60 {
            let (sc, dc) = match round % 5 {
                0 | 1 => (3, 3),
                2 | 3 => (4, 4),
                _ => (4, 3),
            };
            let (sw, sh) = (7 + below(&mut rng, 90), 5 + below(&mut rng, 60));
            let src = Sample {
                width: sw,
                height: sh,
                channels: sc,
                pixels: (0..sw * sh * sc)
                    .map(|_| below(&mut rng, 256) as u8)
                    .collect(),
                objects: Vec::new(),
            };
            let (dw, dh) = (5 + below(&mut rng, 120), 5 + below(&mut rng, 80));
            let scale = 0.2 + 3.0 * unit(&mut rng);
            let offset = (80.0 * unit(&mut rng) - 40.0, 60.0 * unit(&mut rng) - 30.0);
            let x0 = below(&mut rng, dw);
            let y0 = below(&mut rng, dh);
            let rect = [
                x0,
                y0,
                x0 + below(&mut rng, dw + 5),
                y0 + below(&mut rng, dh + 5),
            ];
            let mut fast = blank(dw, dh, dc);
            let mut reference = fast.clone();
            warp_into(&mut fast, &src, scale, offset, rect);
            warp_reference(&mut reference, &src, scale, offset, rect);
            assert_eq!(fast.pixels, reference.pixels, "round {round}");
        }
    }
}
