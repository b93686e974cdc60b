//! A deterministic test pattern, so a sink can prove every byte of a frame arrived intact.
//!
//! Byte `i` of row `y` of frame `sequence` is `(i * 3 + y * 7 + sequence * 13) mod 256`: every
//! byte depends on its position and on the frame, so a stale, shifted or torn frame fails.

/// Fills `pixels` (rows of `stride` bytes) with the pattern of frame `sequence`.
pub fn fill(pixels: &mut [u8], stride: usize, sequence: u64) {
    let s = (sequence.wrapping_mul(13) % 256) as u8;
    for (y, row) in pixels.chunks_mut(stride.max(1)).enumerate() {
        let base = s.wrapping_add((y.wrapping_mul(7) % 256) as u8);
        for (i, b) in row.iter_mut().enumerate() {
            *b = base.wrapping_add((i.wrapping_mul(3) % 256) as u8);
        }
    }
}

/// Index of the first byte that differs from the pattern of frame `sequence`, if any.
pub fn first_mismatch(pixels: &[u8], stride: usize, sequence: u64) -> Option<usize> {
    let s = (sequence.wrapping_mul(13) % 256) as u8;
    for (y, row) in pixels.chunks(stride.max(1)).enumerate() {
        let base = s.wrapping_add((y.wrapping_mul(7) % 256) as u8);
        for (i, b) in row.iter().enumerate() {
            if *b != base.wrapping_add((i.wrapping_mul(3) % 256) as u8) {
                return Some(y * stride + i);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_any_changed_byte_and_wrong_frame() {
        let mut buf = vec![0u8; 12 * 5];
        fill(&mut buf, 12, 41);
        assert_eq!(first_mismatch(&buf, 12, 41), None);
        assert_eq!(first_mismatch(&buf, 12, 42), Some(0));
        buf[30] ^= 1;
        assert_eq!(first_mismatch(&buf, 12, 41), Some(30));
    }
}
