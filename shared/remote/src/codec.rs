//! Packing a message for the wire and back. A wire message is the 64-byte gazeflow header
//! (with `payload_len` = the decoded length) followed by the payload as the codec packs it:
//! raw as it is, lz4/zstd as one compressed frame, jpeg/png as the 16-byte frame info plus an
//! image file. Images a codec cannot carry (a padded stride, 16-bit pixels) go raw instead, so
//! nothing is ever dropped for its format; the attachment says which codec was used.

use gazeflow_graph::remote::Codec;
use gazeflow_msg::{FrameInfo, Header, MessageKind, PixelEncoding, FRAME_INFO_LEN, HEADER_LEN};
use image::ImageDecoder;
use std::io::{Read, Write};

/// Why a wire message cannot be turned back into the message it was.
#[derive(Debug, thiserror::Error)]
pub enum CodecError {
    /// The bytes are not what the codec makes.
    #[error("{codec}: {reason}")]
    Corrupt {
        /// Codec name.
        codec: &'static str,
        /// What was wrong.
        reason: String,
    },
    /// Encoding failed (I/O inside the encoder).
    #[error("cannot encode with {codec}: {reason}")]
    Encode {
        /// Codec name.
        codec: &'static str,
        /// What failed.
        reason: String,
    },
}

fn corrupt(codec: &'static str, reason: impl ToString) -> CodecError {
    CodecError::Corrupt {
        codec,
        reason: reason.to_string(),
    }
}

/// The image in `payload` if `codec` can carry it: packed rows of 8-bit pixels.
fn packed_image(payload: &[u8]) -> Option<(FrameInfo, &[u8])> {
    let info = FrameInfo::read_from(payload).ok()?;
    let packed = info.stride as usize == info.width as usize * info.encoding.bytes_per_pixel();
    let ok_enc = matches!(
        info.encoding,
        PixelEncoding::Rgb8 | PixelEncoding::Bgr8 | PixelEncoding::Mono8
    );
    (packed && ok_enc && info.width > 0 && info.height > 0)
        .then(|| (info, &payload[FRAME_INFO_LEN..info.payload_len()]))
}

fn layout(enc: PixelEncoding) -> gazeflow_imgcodec::Layout {
    // BGR is packed as if it were RGB: the decoder undoes exactly what the encoder did, so
    // the bytes come back in the order they left (no channel swap, no extra copy).
    match enc {
        PixelEncoding::Mono8 => gazeflow_imgcodec::Layout::Luma,
        _ => gazeflow_imgcodec::Layout::Rgb,
    }
}

/// Packs `message` (header + payload, as in shared memory). Returns the codec actually used
/// (raw when `codec` cannot carry this message) and the wire bytes.
pub fn encode(codec: Codec, message: &[u8]) -> Result<(Codec, Vec<u8>), CodecError> {
    let payload = &message[HEADER_LEN..];
    let mut out = Vec::with_capacity(match codec {
        Codec::Raw => message.len(),
        _ => HEADER_LEN + payload.len() / 4 + 1024,
    });
    out.extend_from_slice(&message[..HEADER_LEN]);
    let enc_err = |codec: &'static str| {
        move |e: std::io::Error| CodecError::Encode {
            codec,
            reason: e.to_string(),
        }
    };
    match codec {
        Codec::Raw => out.extend_from_slice(payload),
        Codec::Lz4 => {
            let mut enc = lz4::EncoderBuilder::new()
                .level(1)
                .build(out)
                .map_err(enc_err("lz4"))?;
            enc.write_all(payload).map_err(enc_err("lz4"))?;
            let (o, r) = enc.finish();
            r.map_err(enc_err("lz4"))?;
            out = o;
        }
        Codec::Zstd { level } => {
            let mut enc = zstd::stream::Encoder::new(out, level as i32).map_err(enc_err("zstd"))?;
            enc.write_all(payload).map_err(enc_err("zstd"))?;
            out = enc.finish().map_err(enc_err("zstd"))?;
        }
        Codec::Jpeg { quality } => {
            let Some((info, pixels)) = packed_image(payload) else {
                return encode(Codec::Raw, message);
            };
            out.extend_from_slice(&payload[..FRAME_INFO_LEN]);
            let layout = layout(info.encoding);
            gazeflow_imgcodec::jpeg(pixels, info.width, info.height, layout, quality, &mut out)
                .map_err(|e| CodecError::Encode {
                    codec: "jpeg",
                    reason: e.to_string(),
                })?;
        }
        Codec::Png => {
            let Some((info, pixels)) = packed_image(payload) else {
                return encode(Codec::Raw, message);
            };
            out.extend_from_slice(&payload[..FRAME_INFO_LEN]);
            let layout = layout(info.encoding);
            gazeflow_imgcodec::png(pixels, info.width, info.height, layout, &mut out).map_err(
                |e| CodecError::Encode {
                    codec: "png",
                    reason: e.to_string(),
                },
            )?;
        }
    }
    Ok((codec, out))
}

/// Reads the header of a wire message and checks it against the expected message type.
pub fn wire_header(wire: &[u8], kind: Option<MessageKind>) -> Result<Header, CodecError> {
    // The header's length is the decoded one, longer than a compressed body: read it alone.
    if wire.len() < HEADER_LEN {
        return Err(corrupt(
            "header",
            format!("{} bytes, shorter than a header", wire.len()),
        ));
    }
    let mut first = [0u8; HEADER_LEN];
    first.copy_from_slice(&wire[..HEADER_LEN]);
    let len = u32::from_le_bytes([first[40], first[41], first[42], first[43]]);
    first[40..44].fill(0);
    let mut h = Header::read_from(&first).map_err(|e| corrupt("header", e))?;
    h.payload_len = len;
    if let Some(k) = kind {
        if k != MessageKind::Bytes && h.kind != k as u16 {
            return Err(corrupt(
                "header",
                format!("message type {} where {k} was expected", h.kind),
            ));
        }
    }
    Ok(h)
}

/// Unpacks the body of a wire message (everything after its header) into `out`, which has
/// exactly the header's `payload_len` bytes. Nothing is written partially on success; on an
/// error the caller discards `out`.
pub fn decode_into(codec_id: u8, body: &[u8], out: &mut [u8]) -> Result<(), CodecError> {
    let n = out.len();
    match codec_id {
        0 => {
            if body.len() != n {
                return Err(corrupt(
                    "raw",
                    format!("{} bytes where the header says {n}", body.len()),
                ));
            }
            out.copy_from_slice(body);
        }
        1 => read_exact_all(
            lz4::Decoder::new(body).map_err(|e| corrupt("lz4", e))?,
            out,
            "lz4",
        )?,
        2 => read_exact_all(
            zstd::stream::Decoder::with_buffer(body).map_err(|e| corrupt("zstd", e))?,
            out,
            "zstd",
        )?,
        3 | 4 => {
            let name = if codec_id == 3 { "jpeg" } else { "png" };
            if body.len() < FRAME_INFO_LEN || n < FRAME_INFO_LEN {
                return Err(corrupt(name, "shorter than a frame info block"));
            }
            let info = FrameInfo::parse(body).map_err(|e| corrupt(name, e))?;
            if info.payload_len() != n {
                return Err(corrupt(
                    name,
                    "frame info disagrees with the header's length",
                ));
            }
            out[..FRAME_INFO_LEN].copy_from_slice(&body[..FRAME_INFO_LEN]);
            let file = std::io::Cursor::new(&body[FRAME_INFO_LEN..]);
            let pixels = &mut out[FRAME_INFO_LEN..];
            if codec_id == 3 {
                let d =
                    image::codecs::jpeg::JpegDecoder::new(file).map_err(|e| corrupt(name, e))?;
                check_geometry(&d, &info, name)?;
                d.read_image(pixels).map_err(|e| corrupt(name, e))?;
            } else {
                let d = image::codecs::png::PngDecoder::new(file).map_err(|e| corrupt(name, e))?;
                check_geometry(&d, &info, name)?;
                d.read_image(pixels).map_err(|e| corrupt(name, e))?;
            }
        }
        other => return Err(corrupt("wire", format!("unknown codec id {other}"))),
    }
    Ok(())
}

fn check_geometry(
    d: &impl ImageDecoder,
    info: &FrameInfo,
    name: &'static str,
) -> Result<(), CodecError> {
    let bytes = d.total_bytes();
    if d.dimensions() != (info.width, info.height) || bytes != info.pixel_bytes() as u64 {
        return Err(corrupt(
            name,
            format!(
                "image is {:?} ({bytes} bytes), frame info says {}x{}",
                d.dimensions(),
                info.width,
                info.height
            ),
        ));
    }
    Ok(())
}

fn read_exact_all(mut r: impl Read, out: &mut [u8], name: &'static str) -> Result<(), CodecError> {
    r.read_exact(out).map_err(|e| corrupt(name, e))?;
    let mut extra = [0u8; 1];
    match r.read(&mut extra) {
        Ok(0) => Ok(()),
        Ok(_) => Err(corrupt(name, "more data than the header says")),
        Err(e) => Err(corrupt(name, e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: u32, h: u32, enc: PixelEncoding) -> Vec<u8> {
        let info = FrameInfo::packed(w, h, enc);
        let mut msg = vec![0u8; HEADER_LEN + info.payload_len()];
        let mut header = Header::new(MessageKind::Frame, "cam");
        header.sequence = 7;
        header.payload_len = info.payload_len() as u32;
        header.write_to(&mut msg);
        info.write_to(&mut msg[HEADER_LEN..]);
        let bpp = enc.bytes_per_pixel() as u32;
        for (i, px) in msg[HEADER_LEN + FRAME_INFO_LEN..].iter_mut().enumerate() {
            let i = i as u32;
            let (x, y) = ((i / bpp) % w, (i / bpp) / w);
            *px = ((x * 2 + y + (i % bpp) * 60) % 256) as u8;
        }
        msg
    }

    fn roundtrip(codec: Codec, msg: &[u8]) -> (Codec, usize, Vec<u8>) {
        let (used, wire) = encode(codec, msg).expect("encode");
        let h = wire_header(&wire, Some(MessageKind::Frame)).expect("header");
        let mut out = vec![0u8; h.payload_len as usize];
        decode_into(used.id(), &wire[HEADER_LEN..], &mut out).expect("decode");
        (used, wire.len(), out)
    }

    #[test]
    fn lossless_codecs_give_back_every_byte() {
        let msg = frame(64, 48, PixelEncoding::Rgb8);
        for codec in [Codec::Raw, Codec::Lz4, Codec::Zstd { level: 3 }, Codec::Png] {
            let (used, _, out) = roundtrip(codec, &msg);
            assert_eq!(used, codec);
            assert_eq!(out, &msg[HEADER_LEN..], "{}", codec.name());
        }
        let mono = frame(64, 48, PixelEncoding::Mono8);
        let (_, _, out) = roundtrip(Codec::Png, &mono);
        assert_eq!(out, &mono[HEADER_LEN..]);
    }

    #[test]
    fn jpeg_is_close_and_small() {
        let msg = frame(160, 120, PixelEncoding::Bgr8);
        let (used, wire_len, out) = roundtrip(Codec::Jpeg { quality: 90 }, &msg);
        assert_eq!(used.name(), "jpeg");
        assert!(wire_len < msg.len() / 3, "{wire_len} of {}", msg.len());
        assert_eq!(
            out[..FRAME_INFO_LEN],
            msg[HEADER_LEN..HEADER_LEN + FRAME_INFO_LEN]
        );
        let src = &msg[HEADER_LEN + FRAME_INFO_LEN..];
        let mse: f64 = src
            .iter()
            .zip(&out[FRAME_INFO_LEN..])
            .map(|(a, b)| (*a as f64 - *b as f64).powi(2))
            .sum::<f64>()
            / src.len() as f64;
        let psnr = 10.0 * (255.0f64 * 255.0 / mse.max(1e-9)).log10();
        assert!(psnr > 30.0, "PSNR {psnr:.1} dB");
    }

    #[test]
    fn images_a_codec_cannot_carry_go_raw() {
        let msg = frame(8, 8, PixelEncoding::Mono16);
        let (used, _, out) = roundtrip(Codec::Jpeg { quality: 80 }, &msg);
        assert_eq!(used, Codec::Raw);
        assert_eq!(out, &msg[HEADER_LEN..]);
    }

    #[test]
    fn corrupt_bodies_are_rejected() {
        let msg = frame(32, 32, PixelEncoding::Rgb8);
        for codec in [
            Codec::Lz4,
            Codec::Zstd { level: 1 },
            Codec::Jpeg { quality: 80 },
            Codec::Png,
            Codec::Raw,
        ] {
            let (used, wire) = encode(codec, &msg).expect("encode");
            let n = wire_header(&wire, None).expect("header").payload_len as usize;
            let body = &wire[HEADER_LEN..wire.len() - wire.len() / 3];
            let mut out = vec![0u8; n];
            assert!(
                decode_into(used.id(), body, &mut out).is_err(),
                "{}",
                codec.name()
            );
        }
    }
}
