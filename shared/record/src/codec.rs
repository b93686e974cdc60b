//! Gazeflow samples to MCAP message bytes and back, losslessly.
//!
//! Every stored message carries the sample's 64-byte gazeflow header, so lineage and latency
//! survive the file: protobuf messages in the unknown field [`HEADER_FIELD`] (Foxglove and other
//! protobuf readers skip it), JSON messages as the base64 string `gazeflow_header`. Image messages
//! keep the 16-byte [`FrameInfo`] block in [`PAYLOAD_FIELD`]; annotation messages keep the whole
//! original payload there, so decoding gives back the exact bytes that were sent.

use crate::compressed::{self, ImageCodec};
pub use crate::fields::{CodecError, HEADER_FIELD, PAYLOAD_FIELD};
use crate::proto::{self, Value};
use base64::Engine;
use gazeflow_msg::payload::CLASS_NAMES;
use gazeflow_msg::{
    Detection, DriveCommand, FrameInfo, GazePoint, Header, HeaderError, MessageKind,
    FRAME_INFO_LEN, HEADER_LEN,
};

const B64: base64::engine::GeneralPurpose = base64::engine::general_purpose::STANDARD;

/// A sample read back from a recording: its header and its exact payload.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sample {
    /// The header as sent.
    pub header: Header,
    /// The payload as sent.
    pub payload: Vec<u8>,
}

/// Encodes one sample (`header` + `payload`) as its kind's MCAP message into `out` (cleared
/// first). Validates the payload against its kind's layout.
pub fn encode(header: &Header, payload: &[u8], out: &mut Vec<u8>) -> Result<(), CodecError> {
    encode_as(header, payload, ImageCodec::Raw, out)
}

/// [`encode`] with images stored by `codec` (see [`ImageCodec::handles`]).
pub fn encode_as(
    header: &Header,
    payload: &[u8],
    codec: ImageCodec,
    out: &mut Vec<u8>,
) -> Result<(), CodecError> {
    out.clear();
    let kind = header.kind().ok_or(CodecError::UnknownKind(header.kind))?;
    if matches!(kind, MessageKind::Frame | MessageKind::AttentionMap) {
        let info = FrameInfo::read_from(payload)?;
        if codec.handles(info.encoding) {
            return compressed::encode(header, info, payload, codec, out);
        }
    }
    let mut head = [0u8; HEADER_LEN];
    header.write_to(&mut head);
    let stamp = header.capture_ns;
    match kind {
        MessageKind::Frame | MessageKind::AttentionMap => {
            let info = FrameInfo::read_from(payload)?;
            proto::timestamp(out, 1, stamp);
            proto::fixed32(out, 2, info.width);
            proto::fixed32(out, 3, info.height);
            proto::bytes(out, 4, info.encoding.name().as_bytes());
            proto::fixed32(out, 5, info.stride);
            let pixels = &payload[FRAME_INFO_LEN..info.payload_len()];
            out.reserve(pixels.len() + 2 * HEADER_LEN);
            proto::bytes(out, 6, pixels);
            proto::bytes(out, 7, header.producer().as_bytes());
            proto::bytes(out, HEADER_FIELD, &head);
            proto::bytes(out, PAYLOAD_FIELD, &payload[..FRAME_INFO_LEN]);
        }
        MessageKind::GazePoints => {
            for p in GazePoint::decode_list(payload)? {
                proto::message(out, 1, |c| gaze_circle(c, stamp, &p));
            }
            annotation_tail(out, stamp, &head, payload);
        }
        MessageKind::Detections => {
            for d in Detection::decode_list(payload)? {
                proto::message(out, 2, |m| box_outline(m, stamp, &d));
                proto::message(out, 3, |m| box_text(m, stamp, &d));
            }
            annotation_tail(out, stamp, &head, payload);
        }
        MessageKind::DriveCommand => {
            let c = DriveCommand::decode(payload)?;
            let v = json_base(stamp, &head, |m| {
                m.insert("steering_rad".into(), f64::from(c.steering_rad).into());
                m.insert("speed_mps".into(), f64::from(c.speed_mps).into());
            });
            json_into(out, &v)?;
        }
        MessageKind::Tick => json_into(out, &json_base(stamp, &head, |_| {}))?,
        MessageKind::Bytes => {
            let v = json_base(stamp, &head, |m| {
                m.insert("payload".into(), B64.encode(payload).into());
            });
            json_into(out, &v)?;
        }
    }
    Ok(())
}

/// Decodes a stored message of `kind` back into the exact sample that was recorded.
pub fn decode(kind: MessageKind, data: &[u8]) -> Result<Sample, CodecError> {
    let (head, payload) = match kind {
        MessageKind::Frame | MessageKind::AttentionMap if compressed::is_compressed(data) => {
            compressed::decode(data)?
        }
        MessageKind::Frame | MessageKind::AttentionMap => {
            let (mut head, mut info, mut pixels) = (None, None, None);
            for f in proto::fields(data) {
                match f? {
                    (HEADER_FIELD, Value::Bytes(b)) => head = Some(b),
                    (PAYLOAD_FIELD, Value::Bytes(b)) => info = Some(b),
                    (6, Value::Bytes(b)) => pixels = Some(b),
                    _ => {}
                }
            }
            let head = head.ok_or(CodecError::NoHeader)?;
            let mut payload = Vec::with_capacity(FRAME_INFO_LEN + pixels.map_or(0, <[u8]>::len));
            payload.extend_from_slice(info.ok_or(CodecError::NoHeader)?);
            payload.extend_from_slice(pixels.unwrap_or_default());
            (head.to_vec(), payload)
        }
        MessageKind::GazePoints | MessageKind::Detections => {
            let head = proto::find_bytes(data, HEADER_FIELD)?.ok_or(CodecError::NoHeader)?;
            let payload = proto::find_bytes(data, PAYLOAD_FIELD)?.ok_or(CodecError::NoHeader)?;
            (head.to_vec(), payload.to_vec())
        }
        MessageKind::DriveCommand | MessageKind::Tick | MessageKind::Bytes => {
            decode_json(kind, data)?
        }
    };
    let mut sample = head;
    if sample.len() != HEADER_LEN {
        return Err(HeaderError::TooShort(sample.len()).into());
    }
    sample.extend_from_slice(&payload);
    let header = Header::read_from(&sample)?;
    if header.payload_len as usize != payload.len() {
        return Err(HeaderError::Truncated {
            claimed: header.payload_len as usize,
            actual: payload.len(),
        }
        .into());
    }
    Ok(Sample { header, payload })
}

/// Just the gazeflow header of a stored message: cheap (skips over pixel data), for statistics
/// over whole files.
pub fn header_only(kind: MessageKind, data: &[u8]) -> Result<Header, CodecError> {
    let head = match kind {
        MessageKind::DriveCommand | MessageKind::Tick | MessageKind::Bytes => {
            let v: serde_json::Value = serde_json::from_slice(data)?;
            let s = v["gazeflow_header"].as_str().ok_or(CodecError::NoHeader)?;
            B64.decode(s)?
        }
        _ => proto::find_bytes(data, HEADER_FIELD)?
            .ok_or(CodecError::NoHeader)?
            .to_vec(),
    };
    if head.len() != HEADER_LEN {
        return Err(HeaderError::TooShort(head.len()).into());
    }
    // The payload is not here: validate the rest with a zero length, then put the length back.
    let mut probe = head.clone();
    probe[40..44].copy_from_slice(&0u32.to_le_bytes());
    let mut h = Header::read_from(&probe)?;
    h.payload_len = u32::from_le_bytes([head[40], head[41], head[42], head[43]]);
    Ok(h)
}

fn decode_json(kind: MessageKind, data: &[u8]) -> Result<(Vec<u8>, Vec<u8>), CodecError> {
    let bad = |field: &str, what| CodecError::JsonField {
        field: field.to_string(),
        what,
    };
    let v: serde_json::Value = serde_json::from_slice(data)?;
    let field = |name: &str| v.get(name).ok_or_else(|| bad(name, "is missing"));
    let b64 = |name: &str| -> Result<Vec<u8>, CodecError> {
        let s = field(name)?
            .as_str()
            .ok_or_else(|| bad(name, "is not a string"))?;
        Ok(B64.decode(s)?)
    };
    let number = |name: &str| -> Result<f32, CodecError> {
        let x = field(name)?
            .as_f64()
            .ok_or_else(|| bad(name, "is not a number"))?;
        Ok(x as f32)
    };
    let head = b64("gazeflow_header")?;
    let payload = match kind {
        MessageKind::DriveCommand => DriveCommand {
            steering_rad: number("steering_rad")?,
            speed_mps: number("speed_mps")?,
        }
        .encode()
        .to_vec(),
        MessageKind::Bytes => b64("payload")?,
        _ => Vec::new(),
    };
    Ok((head, payload))
}

fn json_base(
    stamp: u64,
    head: &[u8],
    fill: impl FnOnce(&mut serde_json::Map<String, serde_json::Value>),
) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    m.insert(
        "timestamp".into(),
        serde_json::json!({"sec": stamp / 1_000_000_000, "nsec": stamp % 1_000_000_000}),
    );
    fill(&mut m);
    m.insert("gazeflow_header".into(), B64.encode(head).into());
    serde_json::Value::Object(m)
}

fn json_into(out: &mut Vec<u8>, v: &serde_json::Value) -> Result<(), CodecError> {
    Ok(serde_json::to_writer(out, v)?)
}

fn annotation_tail(out: &mut Vec<u8>, stamp: u64, head: &[u8], payload: &[u8]) {
    proto::timestamp(out, 5, stamp);
    proto::bytes(out, HEADER_FIELD, head);
    proto::bytes(out, PAYLOAD_FIELD, payload);
}

fn point2(m: &mut Vec<u8>, field: u32, x: f32, y: f32) {
    proto::message(m, field, |p| {
        proto::double(p, 1, f64::from(x));
        proto::double(p, 2, f64::from(y));
    });
}

fn color(m: &mut Vec<u8>, field: u32, [r, g, b, a]: [f64; 4]) {
    proto::message(m, field, |c| {
        for (i, v) in [r, g, b, a].into_iter().enumerate() {
            proto::double(c, i as u32 + 1, v);
        }
    });
}

const GAZE_COLOUR: [f64; 4] = [1.0, 0.15, 0.15, 1.0];

fn class_colour(class_id: u32) -> [f64; 4] {
    match class_id {
        0 => [1.0, 0.6, 0.0, 1.0],
        1 => [0.0, 0.8, 1.0, 1.0],
        _ => [0.8, 0.8, 0.8, 1.0],
    }
}

/// `CircleAnnotation`: timestamp 1, position 2, diameter 3, thickness 4, fill 5, outline 6.
fn gaze_circle(c: &mut Vec<u8>, stamp: u64, p: &GazePoint) {
    proto::timestamp(c, 1, stamp);
    point2(c, 2, p.x_px, p.y_px);
    proto::double(c, 3, 24.0);
    proto::double(c, 4, 3.0);
    color(c, 6, GAZE_COLOUR);
}

/// `PointsAnnotation` LINE_LOOP (type 2): timestamp 1, type 2, points 3, outline 4, thickness 7.
fn box_outline(m: &mut Vec<u8>, stamp: u64, d: &Detection) {
    proto::timestamp(m, 1, stamp);
    proto::uint(m, 2, 2);
    let (x0, y0) = (d.x_px, d.y_px);
    let (x1, y1) = (d.x_px + d.width_px, d.y_px + d.height_px);
    for (x, y) in [(x0, y0), (x1, y0), (x1, y1), (x0, y1)] {
        point2(m, 3, x, y);
    }
    color(m, 4, class_colour(d.class_id));
    proto::double(m, 7, 2.0);
}

/// `TextAnnotation`: timestamp 1, position 2, text 3, font size 4, text colour 5, background 6.
fn box_text(m: &mut Vec<u8>, stamp: u64, d: &Detection) {
    let name = CLASS_NAMES
        .get(d.class_id as usize)
        .map_or_else(|| format!("class {}", d.class_id), |n| (*n).to_string());
    proto::timestamp(m, 1, stamp);
    point2(m, 2, d.x_px, d.y_px - 2.0);
    proto::bytes(m, 3, format!("{name} {:.2}", d.score).as_bytes());
    proto::double(m, 4, 14.0);
    color(m, 5, [0.0, 0.0, 0.0, 1.0]);
    color(m, 6, class_colour(d.class_id));
}

#[cfg(test)]
mod tests {
    use super::*;
    use gazeflow_msg::PixelEncoding;

    fn header(kind: MessageKind, payload_len: usize) -> Header {
        let mut h = Header::new(kind, "camera");
        h.sequence = 41;
        h.capture_ns = 1_700_000_000_123_456_789;
        h.publish_ns = 1_700_000_000_200_000_000;
        h.source_sequence = 40;
        h.payload_len = payload_len as u32;
        h
    }

    fn round_trip(kind: MessageKind, payload: Vec<u8>) -> Vec<u8> {
        let h = header(kind, payload.len());
        let mut out = Vec::new();
        encode(&h, &payload, &mut out).expect("encodes");
        let back = decode(kind, &out).expect("decodes");
        assert_eq!(back.header, h, "{kind:?}");
        assert_eq!(header_only(kind, &out).expect("header"), h, "{kind:?}");
        assert_eq!(back.payload, payload, "{kind:?}");
        out
    }

    #[test]
    fn every_kind_round_trips_exactly() {
        let info = FrameInfo::packed(5, 3, PixelEncoding::Rgb8);
        let mut frame = vec![0u8; info.payload_len()];
        info.write_to(&mut frame);
        for (i, b) in frame[FRAME_INFO_LEN..].iter_mut().enumerate() {
            *b = (i * 7) as u8;
        }
        round_trip(MessageKind::Frame, frame);
        let map = FrameInfo::packed(4, 2, PixelEncoding::Mono8);
        let mut m = vec![9u8; map.payload_len()];
        map.write_to(&mut m);
        round_trip(MessageKind::AttentionMap, m);
        let g = GazePoint {
            x_px: 100.25,
            y_px: -3.5,
            stamp_ns: 77,
        };
        round_trip(MessageKind::GazePoints, GazePoint::encode_list(&[g, g]));
        round_trip(MessageKind::GazePoints, GazePoint::encode_list(&[]));
        let d = Detection {
            class_id: 1,
            score: 0.875,
            x_px: 10.0,
            y_px: 20.0,
            width_px: 30.0,
            height_px: 40.0,
        };
        let out = round_trip(MessageKind::Detections, Detection::encode_list(&[d]));
        assert!(out.windows(8).any(|w| w == b"car 0.88"));
        let c = DriveCommand {
            steering_rad: -0.1234567,
            speed_mps: 1.5,
        };
        let json = round_trip(MessageKind::DriveCommand, c.encode().to_vec());
        let v: serde_json::Value = serde_json::from_slice(&json).expect("json");
        assert_eq!(v["speed_mps"], 1.5);
        assert_eq!(v["timestamp"]["nsec"], 123_456_789);
        round_trip(MessageKind::Tick, Vec::new());
        round_trip(MessageKind::Bytes, b"\x00\x01 any bytes".to_vec());
    }

    #[test]
    fn png_is_lossless_and_jpeg_is_close() {
        let info = FrameInfo::packed(32, 24, PixelEncoding::Rgb8);
        let mut frame = vec![0u8; info.payload_len()];
        info.write_to(&mut frame);
        for (i, b) in frame[FRAME_INFO_LEN..].iter_mut().enumerate() {
            *b = ((i / 3) % 32 * 8) as u8;
        }
        let h = header(MessageKind::Frame, frame.len());
        let mut out = Vec::new();
        encode_as(&h, &frame, ImageCodec::Png, &mut out).expect("png");
        assert!(out.windows(3).any(|w| w == b"png"));
        let back = decode(MessageKind::Frame, &out).expect("decodes");
        assert_eq!(back.header, h);
        assert_eq!(back.payload, frame);
        encode_as(&h, &frame, ImageCodec::Jpeg(95), &mut out).expect("jpeg");
        let back = decode(MessageKind::Frame, &out).expect("decodes");
        assert_eq!(back.payload.len(), frame.len());
        let worst = back
            .payload
            .iter()
            .zip(&frame)
            .skip(FRAME_INFO_LEN)
            .map(|(a, b)| a.abs_diff(*b))
            .max();
        assert!(worst.is_some_and(|d| d < 40), "{worst:?}");
        assert_eq!(header_only(MessageKind::Frame, &out).expect("header"), h);
    }

    #[test]
    fn malformed_payload_is_refused() {
        let h = header(MessageKind::Frame, 10);
        let mut out = Vec::new();
        assert!(encode(&h, &[0u8; 10], &mut out).is_err());
    }

    #[test]
    fn foreign_message_is_refused() {
        let mut m = Vec::new();
        proto::fixed32(&mut m, 2, 848);
        assert!(matches!(
            decode(MessageKind::Frame, &m),
            Err(CodecError::NoHeader)
        ));
        assert!(decode(MessageKind::DriveCommand, b"{\"speed_mps\": 1}").is_err());
        assert!(decode(MessageKind::GazePoints, &[0xff, 0xff]).is_err());
    }
}
