//! A deterministic test pattern, so a sink can prove every byte of a frame arrived intact.
//!
//! Byte `i` of row `y` of frame `sequence` is `(i * 3 + y * 7 + sequence * 13) mod 256`: every
//! byte depends on its position and on the frame, so a stale, shifted or torn frame fails.

/// Byte `i` of every row before the row's and the frame's offsets: `i * 3 mod 256`. Rows then
/// differ by one added constant, which the compiler turns into wide vector adds (a 1.2 MB
/// frame is filled or checked at memory speed, so a flood measures the link, not the source).
fn ramp(stride: usize) -> Vec<u8> {
    (0..stride)
        .map(|i| (i.wrapping_mul(3) % 256) as u8)
        .collect()
}

/// The offset of row `y` of frame `sequence`.
fn row_base(sequence: u64, y: usize) -> u8 {
    ((sequence.wrapping_mul(13) % 256) as u8).wrapping_add((y.wrapping_mul(7) % 256) as u8)
}

/// Fills `pixels` (rows of `stride` bytes) with the pattern of frame `sequence`.
pub fn fill(pixels: &mut [u8], stride: usize, sequence: u64) {
    let ramp = ramp(stride.max(1));
    for (y, row) in pixels.chunks_mut(stride.max(1)).enumerate() {
        let base = row_base(sequence, y);
        for (b, r) in row.iter_mut().zip(&ramp) {
            *b = r.wrapping_add(base);
        }
    }
}

/// Index of the first byte that differs from the pattern of frame `sequence`, if any.
pub fn first_mismatch(pixels: &[u8], stride: usize, sequence: u64) -> Option<usize> {
    let ramp = ramp(stride.max(1));
    for (y, row) in pixels.chunks(stride.max(1)).enumerate() {
        let base = row_base(sequence, y);
        // Whole rows are compared without an early exit (vectorised); only a row that
        // differs is searched byte by byte.
        let diff = row
            .iter()
            .zip(&ramp)
            .fold(0u8, |acc, (b, r)| acc | (b ^ r.wrapping_add(base)));
        if diff != 0 {
            let at = row
                .iter()
                .zip(&ramp)
                .position(|(b, r)| *b != r.wrapping_add(base));
            return at.map(|i| y * stride.max(1) + i);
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
        // The formula of the module doc, byte for byte (what older recordings hold).
        let mut fresh = vec![0u8; 12 * 5];
        fill(&mut fresh, 12, 300);
        for (k, b) in fresh.iter().enumerate() {
            let (y, i) = (k / 12, k % 12);
            assert_eq!(*b as usize, (i * 3 + y * 7 + 300 * 13) % 256, "byte {k}");
        }
    }
}
