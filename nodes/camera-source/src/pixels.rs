//! Pixel conversions for camera formats that are not RGB (YUYV from V4L2 cameras).

/// Converts packed YUYV 4:2:2 (BT.601, limited range, as UVC webcams send it) to RGB8.
/// `src_stride` is the bytes per source row; `dst` is tightly packed `width * 3` per row.
pub fn yuyv_to_rgb(src: &[u8], src_stride: usize, width: usize, height: usize, dst: &mut [u8]) {
    let clamp = |v: i32| v.clamp(0, 255) as u8;
    for y in 0..height {
        let row = &src[y * src_stride..y * src_stride + width * 2];
        let out = &mut dst[y * width * 3..(y + 1) * width * 3];
        for (pair, rgb) in row.chunks_exact(4).zip(out.chunks_exact_mut(6)) {
            let (u, v) = (i32::from(pair[1]) - 128, i32::from(pair[3]) - 128);
            // Fixed-point BT.601: R = 1.164(Y-16) + 1.596 V, G = ... - 0.392 U - 0.813 V,
            // B = ... + 2.017 U, all times 256.
            let r_off = 409 * v + 128;
            let g_off = -100 * u - 208 * v + 128;
            let b_off = 516 * u + 128;
            for (k, luma) in [pair[0], pair[2]].into_iter().enumerate() {
                let c = 298 * (i32::from(luma) - 16);
                rgb[k * 3] = clamp((c + r_off) >> 8);
                rgb[k * 3 + 1] = clamp((c + g_off) >> 8);
                rgb[k * 3 + 2] = clamp((c + b_off) >> 8);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yuyv_greys_and_primaries_convert() {
        // Two pixels per 4 bytes: black/white (no chroma), then pure red's YUV (81, 90, 240).
        let src = [16, 128, 235, 128, 81, 90, 81, 240];
        let mut dst = [0u8; 12];
        yuyv_to_rgb(&src, 8, 4, 1, &mut dst);
        assert_eq!(&dst[0..6], &[0, 0, 0, 255, 255, 255]);
        for px in dst[6..].chunks(3) {
            assert!(px[0] >= 250 && px[1] <= 5 && px[2] <= 5, "{px:?}");
        }
    }

    #[test]
    fn row_padding_is_skipped() {
        let src = [235, 128, 235, 128, 0xAA, 0xAA, 16, 128, 16, 128, 0xAA, 0xAA];
        let mut dst = [7u8; 12];
        yuyv_to_rgb(&src, 6, 2, 2, &mut dst);
        assert_eq!(dst, [255, 255, 255, 255, 255, 255, 0, 0, 0, 0, 0, 0]);
    }
}
