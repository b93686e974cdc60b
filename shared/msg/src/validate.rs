//! The one check every received sample passes before node code sees it: the header, an exact
//! length, plausible times, and a payload that holds its kind's layout.
//!
//! Readers (the SDK, the bridge, tools) call [`check_sample`]; anything it rejects is counted as
//! malformed and dropped whole. All size arithmetic is checked, so a lying header cannot
//! overflow or make a reader index past the sample.

use crate::header::{Header, HeaderError, HEADER_LEN};
use crate::kinds::MessageKind;
use crate::payload::{FrameInfo, PayloadError, PixelEncoding, FRAME_INFO_LEN, LIST_PREFIX_LEN};
use crate::payload::{DETECTION_LEN, DRIVE_COMMAND_LEN, GAZE_POINT_LEN};

/// Largest image side a reader accepts; far beyond any camera, small enough that the checked
/// size of a frame fits every integer type on the way.
pub const MAX_IMAGE_SIDE: u32 = 1 << 15;
/// How far ahead of this machine's clock a time may be (clocks of two machines disagree a
/// little even when synchronised; a day is never plausible).
pub const MAX_FUTURE_NS: u64 = 24 * 3600 * 1_000_000_000;

/// Why a received sample is not handed to node code.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum Malformed {
    /// The header itself is broken.
    #[error(transparent)]
    Header(#[from] HeaderError),
    /// The header's `payload_len` disagrees with the sample's size.
    #[error("header says {claimed} payload bytes but the sample holds {actual}")]
    Length {
        /// Claimed payload length.
        claimed: usize,
        /// Bytes present after the header.
        actual: usize,
    },
    /// A message type other than the input's.
    #[error("type {found} where {expected} was expected")]
    Kind {
        /// The kind on the wire (name, or `unknown N`).
        found: String,
        /// The input's kind.
        expected: MessageKind,
    },
    /// `publish_ns` is 0 or far ahead of this clock.
    #[error("implausible {field} {value} ns (now {now} ns)")]
    Time {
        /// Which header field.
        field: &'static str,
        /// Its value.
        value: u64,
        /// This machine's clock.
        now: u64,
    },
    /// The payload does not hold its kind's layout.
    #[error("{kind} payload: {source}")]
    Payload {
        /// The kind checked.
        kind: MessageKind,
        /// What is wrong.
        #[source]
        source: PayloadError,
    },
}

/// Checks a whole sample (header + payload) for an input of type `expected`
/// ([`MessageKind::Bytes`] takes any kind); `now_ns` is this machine's clock.
pub fn check_sample(
    sample: &[u8],
    expected: MessageKind,
    now_ns: u64,
) -> Result<Header, Malformed> {
    let header = Header::read_from(sample)?;
    let actual = sample.len() - HEADER_LEN;
    if header.payload_len as usize != actual {
        return Err(Malformed::Length {
            claimed: header.payload_len as usize,
            actual,
        });
    }
    let kind = header.kind();
    if expected != MessageKind::Bytes && kind != Some(expected) {
        let found = kind.map_or_else(|| format!("unknown {}", header.kind), |k| k.name().into());
        return Err(Malformed::Kind { found, expected });
    }
    check_times(&header, now_ns)?;
    if let Some(kind) = kind {
        check_payload(kind, &sample[HEADER_LEN..])
            .map_err(|source| Malformed::Payload { kind, source })?;
    }
    Ok(header)
}

/// Rejects a send time of 0 (never set) and times far in the future; past times are fine
/// (replayed recordings keep theirs).
pub fn check_times(header: &Header, now_ns: u64) -> Result<(), Malformed> {
    let limit = now_ns.saturating_add(MAX_FUTURE_NS);
    for (field, value, zero_ok) in [
        ("publish_ns", header.publish_ns, false),
        ("capture_ns", header.capture_ns, true),
    ] {
        if (value == 0 && !zero_ok) || value > limit {
            return Err(Malformed::Time {
                field,
                value,
                now: now_ns,
            });
        }
    }
    Ok(())
}

/// Checks that `payload` is exactly one valid `kind` payload.
pub fn check_payload(kind: MessageKind, payload: &[u8]) -> Result<(), PayloadError> {
    match kind {
        MessageKind::Bytes => Ok(()),
        MessageKind::Tick => exact(payload, 0),
        MessageKind::Frame => check_image(payload, None).map(|_| ()),
        MessageKind::AttentionMap => {
            let info = check_image(
                payload,
                Some(&[PixelEncoding::Mono8, PixelEncoding::Mono32f]),
            )?;
            if info.encoding == PixelEncoding::Mono32f {
                check_f32_image(&info, &payload[FRAME_INFO_LEN..])?;
            }
            Ok(())
        }
        MessageKind::GazePoints => check_list(payload, GAZE_POINT_LEN, &[0, 4]),
        MessageKind::Detections => check_list(payload, DETECTION_LEN, &[4, 8, 12, 16, 20]),
        MessageKind::DriveCommand => {
            exact(payload, DRIVE_COMMAND_LEN)?;
            finite_at(payload, &[0, 4])
        }
    }
}

/// Exact length of an image payload with `height` rows of `stride` bytes, `None` when it
/// overflows.
pub fn image_len(height: u32, stride: u32) -> Option<usize> {
    (stride as usize)
        .checked_mul(height as usize)?
        .checked_add(FRAME_INFO_LEN)
}

fn check_image(
    payload: &[u8],
    allowed: Option<&[PixelEncoding]>,
) -> Result<FrameInfo, PayloadError> {
    let info = FrameInfo::parse(payload)?;
    if let Some(allowed) = allowed {
        if !allowed.contains(&info.encoding) {
            return Err(PayloadError::Encoding(info.encoding as u32));
        }
    }
    let size = PayloadError::Size {
        width: info.width,
        height: info.height,
    };
    let sides = [info.width, info.height];
    if sides.iter().any(|&s| s == 0 || s > MAX_IMAGE_SIDE) {
        return Err(size);
    }
    let needed = image_len(info.height, info.stride).ok_or(size)?;
    exact(payload, needed)?;
    Ok(info)
}

fn check_f32_image(info: &FrameInfo, pixels: &[u8]) -> Result<(), PayloadError> {
    let row = info.width as usize * 4;
    for (r, line) in pixels.chunks(info.stride as usize).enumerate() {
        for (c, v) in line[..row].chunks_exact(4).enumerate() {
            let x = f32::from_le_bytes([v[0], v[1], v[2], v[3]]);
            if !x.is_finite() {
                return Err(PayloadError::NotFinite {
                    at: r * info.width as usize + c,
                });
            }
        }
    }
    Ok(())
}

fn check_list(payload: &[u8], record: usize, floats: &[usize]) -> Result<(), PayloadError> {
    if payload.len() < LIST_PREFIX_LEN {
        return Err(PayloadError::TooShort {
            needed: LIST_PREFIX_LEN,
            actual: payload.len(),
        });
    }
    let n = u32::from_le_bytes([payload[0], payload[1], payload[2], payload[3]]) as usize;
    let needed = n
        .checked_mul(record)
        .and_then(|b| b.checked_add(LIST_PREFIX_LEN))
        .ok_or(PayloadError::Count(n))?;
    exact(payload, needed)?;
    for (i, rec) in payload[LIST_PREFIX_LEN..].chunks_exact(record).enumerate() {
        finite_at(rec, floats).map_err(|_| PayloadError::NotFinite { at: i })?;
    }
    Ok(())
}

fn finite_at(bytes: &[u8], offsets: &[usize]) -> Result<(), PayloadError> {
    for &o in offsets {
        let x = f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
        if !x.is_finite() {
            return Err(PayloadError::NotFinite { at: o / 4 });
        }
    }
    Ok(())
}

fn exact(payload: &[u8], needed: usize) -> Result<(), PayloadError> {
    match payload.len() {
        n if n < needed => Err(PayloadError::TooShort { needed, actual: n }),
        n if n > needed => Err(PayloadError::TooLong { needed, actual: n }),
        _ => Ok(()),
    }
}
