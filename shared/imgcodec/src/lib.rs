//! Encoding 8-bit images as JPEG or PNG files, in one place: the recorder's
//! `foxglove.CompressedImage`, the `jpeg`/`png` codecs of edges between machines and the live
//! view's re-encode all call these two functions, so they agree on quality and chroma
//! subsampling and share one speed-up. JPEG is `jpeg-encoder` with SIMD (3.5 times faster than
//! the `image` crate's encoder on an 848x480 camera frame); PNG is `image`'s fast setting.
//! Decoding stays with the `image` crate where it is needed.

use image::ImageEncoder;

/// The pixel layout of the rows handed in: packed, no padding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Three bytes per pixel. BGR frames pass as RGB: a decoder gives the bytes back in the
    /// order they went in (no swap).
    Rgb,
    /// One byte per pixel.
    Luma,
}

impl Layout {
    /// Bytes per pixel.
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            Layout::Rgb => 3,
            Layout::Luma => 1,
        }
    }
}

/// Why an image could not be encoded.
#[derive(Debug, thiserror::Error)]
pub enum EncodeError {
    /// The pixel buffer does not hold `width * height` pixels of its layout.
    #[error("{len} bytes are not a {width}x{height} image of {bpp} bytes per pixel")]
    Size {
        /// Bytes given.
        len: usize,
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Bytes per pixel.
        bpp: usize,
    },
    /// JPEG holds at most 65535 pixels a side.
    #[error("{width}x{height} is too large for JPEG (65535 a side)")]
    TooLarge {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// The JPEG encoder failed.
    #[error("{0}")]
    Jpeg(#[from] jpeg_encoder::EncodingError),
    /// The PNG encoder failed (boxed: the image crate's error is large).
    #[error("{0}")]
    Png(#[source] Box<image::ImageError>),
}

fn check(pixels: &[u8], width: u32, height: u32, layout: Layout) -> Result<(), EncodeError> {
    let bpp = layout.bytes_per_pixel();
    let need = (width as usize)
        .checked_mul(height as usize)
        .and_then(|n| n.checked_mul(bpp));
    if need != Some(pixels.len()) || width == 0 || height == 0 {
        return Err(EncodeError::Size {
            len: pixels.len(),
            width,
            height,
            bpp,
        });
    }
    Ok(())
}

/// Appends `pixels` as a JPEG file at `quality` (1-100; below 90 the chroma is subsampled
/// 4:2:0, from 90 on it is kept whole) to `out`.
pub fn jpeg(
    pixels: &[u8],
    width: u32,
    height: u32,
    layout: Layout,
    quality: u8,
    out: &mut Vec<u8>,
) -> Result<(), EncodeError> {
    check(pixels, width, height, layout)?;
    let (Ok(w), Ok(h)) = (u16::try_from(width), u16::try_from(height)) else {
        return Err(EncodeError::TooLarge { width, height });
    };
    let colour = match layout {
        Layout::Rgb => jpeg_encoder::ColorType::Rgb,
        Layout::Luma => jpeg_encoder::ColorType::Luma,
    };
    jpeg_encoder::Encoder::new(out, quality.clamp(1, 100))
        .encode(pixels, w, h, colour)
        .map_err(EncodeError::from)
}

/// Appends `pixels` as a PNG file (lossless, fast compression) to `out`.
pub fn png(
    pixels: &[u8],
    width: u32,
    height: u32,
    layout: Layout,
    out: &mut Vec<u8>,
) -> Result<(), EncodeError> {
    check(pixels, width, height, layout)?;
    let colour = match layout {
        Layout::Rgb => image::ExtendedColorType::Rgb8,
        Layout::Luma => image::ExtendedColorType::L8,
    };
    image::codecs::png::PngEncoder::new_with_quality(
        out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Sub,
    )
    .write_image(pixels, width, height, colour)
    .map_err(|e| EncodeError::Png(Box::new(e)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::ImageDecoder;

    fn gradient(w: u32, h: u32) -> Vec<u8> {
        (0..w * h * 3)
            .map(|i| ((i % (w * 3)) * 255 / (w * 3)) as u8)
            .collect()
    }

    #[test]
    fn jpeg_decodes_close_to_the_original_and_png_exactly() {
        let (w, h) = (64, 48);
        let px = gradient(w, h);
        let mut file = Vec::new();
        jpeg(&px, w, h, Layout::Rgb, 90, &mut file).expect("jpeg");
        let d = image::codecs::jpeg::JpegDecoder::new(std::io::Cursor::new(&file)).expect("d");
        assert_eq!(d.dimensions(), (w, h));
        let mut back = vec![0u8; px.len()];
        d.read_image(&mut back).expect("decode");
        let err: f64 = px
            .iter()
            .zip(&back)
            .map(|(a, b)| (f64::from(*a) - f64::from(*b)).abs())
            .sum::<f64>()
            / px.len() as f64;
        assert!(err < 3.0, "mean error {err}");

        let mut file = Vec::new();
        png(&px, w, h, Layout::Rgb, &mut file).expect("png");
        let d = image::codecs::png::PngDecoder::new(std::io::Cursor::new(&file)).expect("d");
        let mut back = vec![0u8; px.len()];
        d.read_image(&mut back).expect("decode");
        assert_eq!(back, px);
    }

    #[test]
    fn wrong_sizes_are_refused() {
        let mut out = Vec::new();
        assert!(jpeg(&[0u8; 10], 4, 4, Layout::Rgb, 80, &mut out).is_err());
        assert!(png(&[0u8; 16], 4, 4, Layout::Rgb, &mut out).is_err());
        assert!(jpeg(&[], 0, 0, Layout::Luma, 80, &mut out).is_err());
        assert!(jpeg(&vec![0u8; 70_000], 70_000, 1, Layout::Luma, 80, &mut out).is_err());
    }
}
