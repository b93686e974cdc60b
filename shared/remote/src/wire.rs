//! The 16-byte zenoh attachment every bridged message carries: which codec packed it, whether
//! it ends the stream, and the sending bridge's own counter for the stream, by which the
//! receiving bridge counts what the link lost.
//!
//! Layout (little-endian): `GZR1`, codec id (u8), flags (u8, bit 0 = end of stream), 2 bytes
//! zero, link sequence (u64).

/// Bytes of an attachment.
pub const ATTACHMENT_LEN: usize = 16;
const MAGIC: &[u8; 4] = b"GZR1";
const FLAG_END: u8 = 1;

/// A decoded attachment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    /// Codec id (see `gazeflow_graph::remote::Codec::id`).
    pub codec: u8,
    /// The writer finished: no more messages on this stream.
    pub end: bool,
    /// The sending bridge's counter for this stream, +1 per message it accepted.
    pub link_seq: u64,
}

impl Attachment {
    /// The 16 bytes on the wire.
    pub fn to_bytes(&self) -> [u8; ATTACHMENT_LEN] {
        let mut b = [0u8; ATTACHMENT_LEN];
        b[..4].copy_from_slice(MAGIC);
        b[4] = self.codec;
        b[5] = if self.end { FLAG_END } else { 0 };
        b[8..16].copy_from_slice(&self.link_seq.to_le_bytes());
        b
    }

    /// Reads an attachment; `None` if it is not one of ours.
    pub fn parse(b: &[u8]) -> Option<Self> {
        if b.len() != ATTACHMENT_LEN || &b[..4] != MAGIC {
            return None;
        }
        let mut seq = [0u8; 8];
        seq.copy_from_slice(&b[8..16]);
        Some(Self {
            codec: b[4],
            end: b[5] & FLAG_END != 0,
            link_seq: u64::from_le_bytes(seq),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_rejects_foreign_bytes() {
        let a = Attachment {
            codec: 3,
            end: true,
            link_seq: 1 << 40,
        };
        assert_eq!(Attachment::parse(&a.to_bytes()), Some(a));
        assert_eq!(Attachment::parse(b"GZR1"), None);
        let mut b = a.to_bytes();
        b[0] = b'X';
        assert_eq!(Attachment::parse(&b), None);
    }
}
