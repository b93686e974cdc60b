//! A borrowed image: pixels, size and row stride checked once, so that every model input, the
//! projector and the tools read rows without checking the geometry again. A frame message, a
//! decoded recording and a test buffer all become the same view.

use crate::payload::{FrameInfo, PixelEncoding};
use std::borrow::Cow;

/// Why pixels cannot be viewed as the image their geometry describes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("image {width}x{height} ({bytes_per_pixel} bytes a pixel, stride {stride}) does not fit its {len}-byte buffer")]
pub struct ViewError {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Bytes per row.
    pub stride: usize,
    /// Bytes per pixel.
    pub bytes_per_pixel: usize,
    /// Bytes given.
    pub len: usize,
}

/// `height` rows of `width` pixels of `bytes_per_pixel` bytes, each row starting `stride`
/// bytes after the one before; the last row need not be padded.
#[derive(Debug, Clone, Copy)]
pub struct ImageView<'a> {
    pixels: &'a [u8],
    width: usize,
    height: usize,
    stride: usize,
    bytes_per_pixel: usize,
}

impl<'a> ImageView<'a> {
    /// The view, if the size is not zero, a row fits its stride and the buffer holds every row.
    pub fn new(
        pixels: &'a [u8],
        (width, height): (usize, usize),
        stride: usize,
        bytes_per_pixel: usize,
    ) -> Result<Self, ViewError> {
        let bad = || ViewError {
            width,
            height,
            stride,
            bytes_per_pixel,
            len: pixels.len(),
        };
        let row = width.checked_mul(bytes_per_pixel).ok_or_else(bad)?;
        let need = stride
            .checked_mul(height.saturating_sub(1))
            .and_then(|n| n.checked_add(row))
            .ok_or_else(bad)?;
        if width == 0 || height == 0 || bytes_per_pixel == 0 || stride < row || pixels.len() < need
        {
            return Err(bad());
        }
        Ok(Self {
            pixels,
            width,
            height,
            stride,
            bytes_per_pixel,
        })
    }

    /// An RGB8 view (3 bytes a pixel).
    pub fn rgb8(pixels: &'a [u8], size: (usize, usize), stride: usize) -> Result<Self, ViewError> {
        Self::new(pixels, size, stride, 3)
    }

    /// Packed rows (stride = width x bytes per pixel).
    pub fn packed(
        pixels: &'a [u8],
        size: (usize, usize),
        bytes_per_pixel: usize,
    ) -> Result<Self, ViewError> {
        Self::new(
            pixels,
            size,
            size.0.saturating_mul(bytes_per_pixel),
            bytes_per_pixel,
        )
    }

    /// A frame's pixels (the bytes after its [`FrameInfo`]), as its info describes them.
    pub fn of_frame(info: &FrameInfo, pixels: &'a [u8]) -> Result<Self, ViewError> {
        let size = (info.width as usize, info.height as usize);
        Self::new(
            pixels,
            size,
            info.stride as usize,
            info.encoding.bytes_per_pixel(),
        )
    }

    /// The view of a frame's pixels if they are `encoding`; the reason for a person otherwise.
    pub fn of_encoding(
        info: &FrameInfo,
        pixels: &'a [u8],
        encoding: PixelEncoding,
    ) -> Result<Self, String> {
        if info.encoding != encoding {
            return Err(format!("{}, not {}", info.encoding.name(), encoding.name()));
        }
        Self::of_frame(info, pixels).map_err(|e| e.to_string())
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// (width, height).
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Bytes from one row's start to the next's.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Bytes per pixel.
    pub fn bytes_per_pixel(&self) -> usize {
        self.bytes_per_pixel
    }

    /// Bytes of one row's pixels (no padding).
    pub fn row_len(&self) -> usize {
        self.width * self.bytes_per_pixel
    }

    /// Row `y`'s pixels, without padding.
    ///
    /// # Panics
    /// If `y` is not below the height (a caller's bug: the size is the view's own).
    pub fn row(&self, y: usize) -> &'a [u8] {
        assert!(y < self.height, "row {y} of {}", self.height);
        let start = y * self.stride;
        &self.pixels[start..start + self.row_len()]
    }

    /// Every row in order, without padding.
    pub fn rows(&self) -> impl Iterator<Item = &'a [u8]> + '_ {
        (0..self.height).map(move |y| self.row(y))
    }

    /// The pixels as packed rows: borrowed when there is no padding, copied once otherwise.
    pub fn to_packed(&self) -> Cow<'a, [u8]> {
        let n = self.row_len() * self.height;
        if self.stride == self.row_len() {
            Cow::Borrowed(&self.pixels[..n])
        } else {
            let mut out = Vec::with_capacity(n);
            for row in self.rows() {
                out.extend_from_slice(row);
            }
            Cow::Owned(out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::payload::FRAME_INFO_LEN;

    #[test]
    fn rows_skip_the_padding_and_the_last_row_need_not_be_padded() {
        // 2x2 RGB8, stride 8: two padding bytes after the first row only.
        let px: Vec<u8> = (0..14).collect();
        let v = ImageView::rgb8(&px, (2, 2), 8).expect("fits");
        assert_eq!(v.row(0), &[0, 1, 2, 3, 4, 5]);
        assert_eq!(v.row(1), &[8, 9, 10, 11, 12, 13]);
        assert_eq!(&*v.to_packed(), &[0, 1, 2, 3, 4, 5, 8, 9, 10, 11, 12, 13]);
        assert!(matches!(
            ImageView::packed(&px[..12], (2, 2), 3).map(|v| v.to_packed()),
            Ok(Cow::Borrowed(_))
        ));
    }

    #[test]
    fn geometry_that_does_not_fit_is_refused() {
        let px = vec![0u8; 16];
        assert!(ImageView::rgb8(&px, (2, 2), 5).is_err(), "stride < row");
        assert!(ImageView::rgb8(&px[..13], (2, 2), 8).is_err(), "short");
        assert!(ImageView::rgb8(&px, (0, 2), 8).is_err(), "no width");
        assert!(ImageView::rgb8(&px, (2, 0), 8).is_err(), "no height");
        assert!(
            ImageView::rgb8(&px, (usize::MAX, 2), 8).is_err(),
            "overflow"
        );
        assert!(ImageView::rgb8(&px, (2, usize::MAX), usize::MAX).is_err());
        let e = ImageView::rgb8(&px, (4, 4), 12).expect_err("short");
        assert_eq!(e.len, 16);
        assert!(e.to_string().contains("4x4"), "{e}");
    }

    #[test]
    fn a_frame_payload_is_viewed_as_its_info_says() {
        let info = FrameInfo {
            width: 2,
            height: 1,
            stride: 4,
            encoding: PixelEncoding::Mono8,
        };
        let mut payload = vec![0u8; FRAME_INFO_LEN + 4];
        info.write_to(&mut payload);
        payload[FRAME_INFO_LEN..].copy_from_slice(&[7, 8, 9, 9]);
        let v = ImageView::of_frame(&info, &payload[FRAME_INFO_LEN..]).expect("fits");
        assert_eq!(v.row(0), &[7, 8]);
        let rgb = ImageView::of_encoding(&info, &payload[FRAME_INFO_LEN..], PixelEncoding::Rgb8);
        assert_eq!(rgb.expect_err("mono8").as_str(), "mono8, not rgb8");
    }
}
