//! Rasterising primitives (filled rectangles, anti-aliased thick lines and
//! dots, bitmap text) on an `RgbImage`, so charts need no drawing library,
//! system font or C code.

use image::{Rgb, RgbImage};

/// Height in pixels of one line of text at scale 1 (the 8x8 font).
pub(crate) const GLYPH: i32 = 8;

/// An axis-aligned pixel rectangle; also used as a clip region.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rect {
    /// Left column.
    pub x: i32,
    /// Top row.
    pub y: i32,
    /// Width in pixels (may be zero).
    pub w: i32,
    /// Height in pixels (may be zero).
    pub h: i32,
}

impl Rect {
    /// First column right of the rectangle.
    pub fn right(self) -> i32 {
        self.x + self.w
    }

    /// First row below the rectangle.
    pub fn bottom(self) -> i32 {
        self.y + self.h
    }

    /// The rectangle grown by `d` pixels on every side.
    pub fn grow(self, d: i32) -> Rect {
        Rect {
            x: self.x - d,
            y: self.y - d,
            w: self.w + 2 * d,
            h: self.h + 2 * d,
        }
    }

    /// The overlap of two rectangles (empty if they do not meet).
    pub fn intersect(self, o: Rect) -> Rect {
        let x = self.x.max(o.x);
        let y = self.y.max(o.y);
        Rect {
            x,
            y,
            w: (self.right().min(o.right()) - x).max(0),
            h: (self.bottom().min(o.bottom()) - y).max(0),
        }
    }

    /// Whether a pixel lies inside.
    pub fn contains(self, x: i32, y: i32) -> bool {
        x >= self.x && x < self.right() && y >= self.y && y < self.bottom()
    }

    /// Whether a continuous point (pixel units) lies inside.
    pub fn contains_f(self, x: f64, y: f64) -> bool {
        x >= f64::from(self.x)
            && x < f64::from(self.right())
            && y >= f64::from(self.y)
            && y < f64::from(self.bottom())
    }
}

/// An image plus the region drawing may touch, so a panel never paints over
/// its neighbours and a curve never paints over the axis labels.
pub(crate) struct Canvas<'a> {
    img: &'a mut RgbImage,
    clip: Rect,
}

impl<'a> Canvas<'a> {
    /// A canvas whose clip region is the whole image.
    pub fn new(img: &'a mut RgbImage) -> Self {
        let clip = Rect {
            x: 0,
            y: 0,
            w: i32::try_from(img.width()).unwrap_or(i32::MAX),
            h: i32::try_from(img.height()).unwrap_or(i32::MAX),
        };
        Canvas { img, clip }
    }

    /// Restricts later drawing to `r` (within the image); returns the old
    /// clip so the caller can restore it.
    pub fn set_clip(&mut self, r: Rect) -> Rect {
        let full = Canvas::full(self.img);
        std::mem::replace(&mut self.clip, r.intersect(full))
    }

    fn full(img: &RgbImage) -> Rect {
        Rect {
            x: 0,
            y: 0,
            w: i32::try_from(img.width()).unwrap_or(i32::MAX),
            h: i32::try_from(img.height()).unwrap_or(i32::MAX),
        }
    }

    /// Mixes `colour` into one pixel with opacity `alpha` (0..=1).
    fn blend(&mut self, x: i32, y: i32, colour: Rgb<u8>, alpha: f64) {
        if alpha.is_nan() || alpha <= 0.0 || !self.clip.contains(x, y) {
            return;
        }
        let (Ok(ux), Ok(uy)) = (u32::try_from(x), u32::try_from(y)) else {
            return;
        };
        let a = alpha.min(1.0);
        let p = self.img.get_pixel_mut(ux, uy);
        for (dst, src) in p.0.iter_mut().zip(colour.0) {
            let mixed = f64::from(*dst) * (1.0 - a) + f64::from(src) * a;
            *dst = mixed.round().clamp(0.0, 255.0) as u8;
        }
    }

    /// Fills a rectangle with a solid colour.
    pub fn fill_rect(&mut self, r: Rect, colour: Rgb<u8>) {
        let r = r.intersect(self.clip);
        for y in r.y..r.bottom() {
            for x in r.x..r.right() {
                self.blend(x, y, colour, 1.0);
            }
        }
    }

    /// Draws a 1 px outline just inside `r`.
    pub fn stroke_rect(&mut self, r: Rect, colour: Rgb<u8>) {
        if r.w <= 0 || r.h <= 0 {
            return;
        }
        self.fill_rect(Rect { h: 1, ..r }, colour);
        self.fill_rect(
            Rect {
                y: r.bottom() - 1,
                h: 1,
                ..r
            },
            colour,
        );
        self.fill_rect(Rect { w: 1, ..r }, colour);
        self.fill_rect(
            Rect {
                x: r.right() - 1,
                w: 1,
                ..r
            },
            colour,
        );
    }

    /// Draws an anti-aliased line of the given width between two points in
    /// pixel coordinates (pixel `(i, j)` has its centre at `(i+0.5, j+0.5)`).
    /// Pixels within half a pixel of the centre line get the exact colour.
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), width: f64, colour: Rgb<u8>) {
        if ![a.0, a.1, b.0, b.1, width].iter().all(|v| v.is_finite()) {
            return;
        }
        let half = width / 2.0;
        let reach = half + 1.0;
        let (x0, x1) = (a.0.min(b.0) - reach, a.0.max(b.0) + reach);
        let (y0, y1) = (a.1.min(b.1) - reach, a.1.max(b.1) + reach);
        let clip = self.clip;
        // Clamp in f64 first so far-away points cannot overflow an i32.
        let span = |lo: f64, hi: f64, from: i32, to: i32| {
            let lo = lo.floor().max(f64::from(from)).min(f64::from(to));
            let hi = hi.ceil().max(f64::from(from)).min(f64::from(to));
            (lo as i32, hi as i32)
        };
        let (bx0, bx1) = span(x0, x1, clip.x, clip.right());
        let (by0, by1) = span(y0, y1, clip.y, clip.bottom());
        let bound = Rect {
            x: bx0,
            y: by0,
            w: bx1 - bx0,
            h: by1 - by0,
        };
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        for py in bound.y..bound.bottom() {
            for px in bound.x..bound.right() {
                let (cx, cy) = (f64::from(px) + 0.5, f64::from(py) + 0.5);
                let t = if len2 > 0.0 {
                    (((cx - a.0) * dx + (cy - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (qx, qy) = (a.0 + t * dx - cx, a.1 + t * dy - cy);
                let dist = (qx * qx + qy * qy).sqrt();
                self.blend(px, py, colour, (half + 0.5 - dist).clamp(0.0, 1.0));
            }
        }
    }

    /// Draws an anti-aliased filled disc, used to mark individual points.
    pub fn dot(&mut self, c: (f64, f64), radius: f64, colour: Rgb<u8>) {
        self.line(c, c, radius * 2.0, colour);
    }

    /// Draws `text` with its top-left corner at `(x, y)`, each font pixel
    /// blown up to `scale x scale` pixels.
    pub fn text(&mut self, x: i32, y: i32, text: &str, scale: i32, colour: Rgb<u8>) {
        let mut pen = x;
        for ch in text.chars() {
            let rows = glyph(ch);
            for (gy, row) in (0..).zip(rows) {
                for gx in 0..8 {
                    if row & (1 << gx) != 0 {
                        let r = Rect {
                            x: pen + gx * scale,
                            y: y + gy * scale,
                            w: scale,
                            h: scale,
                        };
                        self.fill_rect(r, colour);
                    }
                }
            }
            pen += GLYPH * scale;
        }
    }

    /// Draws `text` at scale 1 turned a quarter turn anticlockwise (reading
    /// bottom to top), for the y-axis label; `(x, y)` is the bottom-left
    /// corner of the turned text.
    pub fn text_up(&mut self, x: i32, y: i32, text: &str, colour: Rgb<u8>) {
        let mut pen = y;
        for ch in text.chars() {
            for (gy, row) in (0..).zip(glyph(ch)) {
                for gx in 0..8 {
                    if row & (1 << gx) != 0 {
                        self.blend(x + gy, pen - 1 - gx, colour, 1.0);
                    }
                }
            }
            pen -= GLYPH;
        }
    }
}

/// The 8x8 bitmap for a character; characters outside ASCII draw as `?`.
fn glyph(ch: char) -> [u8; 8] {
    let table = &font8x8::legacy::BASIC_LEGACY;
    let index = if ch.is_ascii() {
        ch as usize
    } else {
        '?' as usize
    };
    table.get(index).copied().unwrap_or([0; 8])
}

/// Width in pixels of `text` drawn at `scale`.
pub(crate) fn text_width(text: &str, scale: i32) -> i32 {
    i32::try_from(text.chars().count())
        .unwrap_or(i32::MAX / 64)
        .saturating_mul(GLYPH * scale)
}

/// Shortens `text` with a trailing ".." so it fits in `max_width` pixels,
/// so long titles and series names never run into neighbouring elements.
pub(crate) fn fit_text(text: &str, max_width: i32, scale: i32) -> String {
    if text_width(text, scale) <= max_width {
        return text.to_owned();
    }
    let room = usize::try_from(max_width / (GLYPH * scale)).unwrap_or(0);
    if room <= 2 {
        return text.chars().take(room).collect();
    }
    let mut short: String = text.chars().take(room - 2).collect();
    short.push_str("..");
    short
}

#[cfg(test)]
mod tests {
    use super::*;

    const RED: Rgb<u8> = Rgb([255, 0, 0]);

    #[test]
    fn line_has_exact_colour_on_its_centre_and_respects_clip() {
        let mut img = RgbImage::from_pixel(20, 20, Rgb([255, 255, 255]));
        let mut c = Canvas::new(&mut img);
        c.set_clip(Rect {
            x: 0,
            y: 0,
            w: 10,
            h: 20,
        });
        c.line((0.5, 10.5), (19.5, 10.5), 2.0, RED);
        assert_eq!(*img.get_pixel(5, 10), RED);
        assert_eq!(*img.get_pixel(15, 10), Rgb([255, 255, 255]));
        assert_eq!(*img.get_pixel(5, 2), Rgb([255, 255, 255]));
    }

    #[test]
    fn text_marks_pixels_and_fit_text_shortens() {
        let mut img = RgbImage::from_pixel(40, 10, Rgb([255, 255, 255]));
        Canvas::new(&mut img).text(0, 0, "A1", 1, RED);
        assert!(img.pixels().filter(|p| **p == RED).count() > 10);
        assert_eq!(text_width("abc", 2), 48);
        assert_eq!(fit_text("validation loss", 48, 1), "vali..");
        assert_eq!(fit_text("loss", 48, 1), "loss");
    }

    #[test]
    fn drawing_off_the_image_does_not_panic() {
        let mut img = RgbImage::new(4, 4);
        let mut c = Canvas::new(&mut img);
        c.line((-100.0, -5.0), (300.0, 2.0), 2.0, RED);
        c.text(-20, -3, "offscreen", 2, RED);
        c.text_up(-2, 100, "up", RED);
        c.fill_rect(
            Rect {
                x: 2,
                y: 2,
                w: 100,
                h: 100,
            },
            RED,
        );
        assert_eq!(*img.get_pixel(3, 3), RED);
    }
}
