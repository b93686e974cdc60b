//! The fixed 64-byte header at the start of every sample.
//!
//! Field order and sizes are part of the protocol. Compatibility rule: a reader accepts a sample
//! whose `magic` matches and whose `version` equals [`WIRE_VERSION`]; any layout change bumps the
//! version. All integers are little-endian. The layout is the `#[repr(C)]` struct [`Header`]:
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 4 | magic `GZFL` |
//! | 4 | 2 | version |
//! | 6 | 2 | kind ([`crate::MessageKind`]) |
//! | 8 | 8 | sequence (per output, starts at 0, +1 per sample) |
//! | 16 | 8 | capture_ns: capture time of the source frame this derives from |
//! | 24 | 8 | publish_ns: when the producer sent it |
//! | 32 | 8 | source_sequence: sequence of that source frame |
//! | 40 | 4 | payload_len in bytes (after the header) |
//! | 44 | 4 | flags (reserved, 0) |
//! | 48 | 16 | producer node id, UTF-8, NUL-padded (truncated) |

use crate::kinds::MessageKind;

/// Bytes in front of every payload.
pub const HEADER_LEN: usize = 64;
/// Current header layout version.
pub const WIRE_VERSION: u16 = 1;
/// Marks a gazeflow sample, so foreign bytes are rejected instead of misread.
pub const MAGIC: [u8; 4] = *b"GZFL";
/// Bytes reserved for the producer's node id.
pub const PRODUCER_LEN: usize = 16;

/// Lineage and timing carried by every message, so any node and the logger can tell end-to-end
/// latency and which source frame a result belongs to.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// Always [`MAGIC`].
    pub magic: [u8; 4],
    /// Always [`WIRE_VERSION`] for samples this crate writes.
    pub version: u16,
    /// What the payload is.
    pub kind: u16,
    /// Per-output counter; a gap tells a reader how many samples it lost.
    pub sequence: u64,
    /// Capture time (ns, Unix epoch) of the source frame the message derives from.
    pub capture_ns: u64,
    /// Send time (ns, Unix epoch).
    pub publish_ns: u64,
    /// Sequence number of the source frame the message derives from.
    pub source_sequence: u64,
    /// Length of the payload after the header.
    pub payload_len: u32,
    /// Reserved for future use; 0.
    pub flags: u32,
    /// Producing node id, NUL-padded.
    pub producer: [u8; PRODUCER_LEN],
}

const _: () = assert!(std::mem::size_of::<Header>() == HEADER_LEN);

/// Why a byte buffer is not a valid gazeflow sample.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum HeaderError {
    /// Fewer bytes than a header.
    #[error("sample of {0} bytes is shorter than the {HEADER_LEN}-byte header")]
    TooShort(usize),
    /// Not written by gazeflow.
    #[error("sample does not start with the gazeflow magic bytes")]
    BadMagic,
    /// Written by an incompatible gazeflow.
    #[error("sample has wire version {found}, this build reads version {WIRE_VERSION}")]
    Version {
        /// The version found.
        found: u16,
    },
    /// The header claims more payload than the sample holds.
    #[error("header says {claimed} payload bytes but the sample holds {actual}")]
    Truncated {
        /// Claimed payload length.
        claimed: usize,
        /// Bytes present after the header.
        actual: usize,
    },
}

impl Header {
    /// A header for a new message of `kind` from `producer`; times and sequence are set by the
    /// sender.
    pub fn new(kind: MessageKind, producer: &str) -> Self {
        let mut name = [0u8; PRODUCER_LEN];
        let bytes = producer.as_bytes();
        let n = bytes.len().min(PRODUCER_LEN);
        name[..n].copy_from_slice(&bytes[..n]);
        Self {
            magic: MAGIC,
            version: WIRE_VERSION,
            kind: kind as u16,
            sequence: 0,
            capture_ns: 0,
            publish_ns: 0,
            source_sequence: 0,
            payload_len: 0,
            flags: 0,
            producer: name,
        }
    }

    /// The producer id as text.
    pub fn producer(&self) -> &str {
        let end = self
            .producer
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(PRODUCER_LEN);
        std::str::from_utf8(&self.producer[..end]).unwrap_or("?")
    }

    /// The message kind, if this build knows it.
    pub fn kind(&self) -> Option<MessageKind> {
        MessageKind::from_u16(self.kind)
    }

    /// Writes the header little-endian into the first [`HEADER_LEN`] bytes of `out`.
    ///
    /// # Panics
    /// If `out` is shorter than [`HEADER_LEN`]; senders always allocate at least that.
    pub fn write_to(&self, out: &mut [u8]) {
        let o = &mut out[..HEADER_LEN];
        o[0..4].copy_from_slice(&self.magic);
        o[4..6].copy_from_slice(&self.version.to_le_bytes());
        o[6..8].copy_from_slice(&self.kind.to_le_bytes());
        o[8..16].copy_from_slice(&self.sequence.to_le_bytes());
        o[16..24].copy_from_slice(&self.capture_ns.to_le_bytes());
        o[24..32].copy_from_slice(&self.publish_ns.to_le_bytes());
        o[32..40].copy_from_slice(&self.source_sequence.to_le_bytes());
        o[40..44].copy_from_slice(&self.payload_len.to_le_bytes());
        o[44..48].copy_from_slice(&self.flags.to_le_bytes());
        o[48..64].copy_from_slice(&self.producer);
    }

    /// Reads and validates a header from the start of a sample.
    pub fn read_from(sample: &[u8]) -> Result<Self, HeaderError> {
        if sample.len() < HEADER_LEN {
            return Err(HeaderError::TooShort(sample.len()));
        }
        let u16_at = |i: usize| u16::from_le_bytes([sample[i], sample[i + 1]]);
        let u32_at =
            |i: usize| u32::from_le_bytes([sample[i], sample[i + 1], sample[i + 2], sample[i + 3]]);
        let u64_at = |i: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&sample[i..i + 8]);
            u64::from_le_bytes(b)
        };
        let mut magic = [0u8; 4];
        magic.copy_from_slice(&sample[0..4]);
        if magic != MAGIC {
            return Err(HeaderError::BadMagic);
        }
        let version = u16_at(4);
        if version != WIRE_VERSION {
            return Err(HeaderError::Version { found: version });
        }
        let mut producer = [0u8; PRODUCER_LEN];
        producer.copy_from_slice(&sample[48..64]);
        let header = Self {
            magic,
            version,
            kind: u16_at(6),
            sequence: u64_at(8),
            capture_ns: u64_at(16),
            publish_ns: u64_at(24),
            source_sequence: u64_at(32),
            payload_len: u32_at(40),
            flags: u32_at(44),
            producer,
        };
        let actual = sample.len() - HEADER_LEN;
        if header.payload_len as usize > actual {
            return Err(HeaderError::Truncated {
                claimed: header.payload_len as usize,
                actual,
            });
        }
        Ok(header)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_every_field() {
        let mut h = Header::new(MessageKind::Frame, "camera-front-left-extra");
        h.sequence = 7;
        h.capture_ns = 11;
        h.publish_ns = 13;
        h.source_sequence = 5;
        h.payload_len = 3;
        let mut buf = vec![0u8; HEADER_LEN + 3];
        h.write_to(&mut buf);
        let back = Header::read_from(&buf).expect("valid header");
        assert_eq!(back, h);
        assert_eq!(back.producer(), "camera-front-lef");
        assert_eq!(back.kind(), Some(MessageKind::Frame));
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(
            Header::read_from(&[0u8; 10]),
            Err(HeaderError::TooShort(10))
        );
        assert_eq!(Header::read_from(&[0u8; 64]), Err(HeaderError::BadMagic));
        let mut buf = vec![0u8; HEADER_LEN];
        let mut h = Header::new(MessageKind::Bytes, "n");
        h.payload_len = 1;
        h.write_to(&mut buf);
        assert!(matches!(
            Header::read_from(&buf),
            Err(HeaderError::Truncated {
                claimed: 1,
                actual: 0
            })
        ));
        h.payload_len = 0;
        h.version = 9;
        h.write_to(&mut buf);
        assert_eq!(
            Header::read_from(&buf),
            Err(HeaderError::Version { found: 9 })
        );
    }
}
