//! Images stored compressed, as `foxglove.CompressedImage`: JPEG for camera frames on request
//! (smaller files, lossy), PNG for anything (lossless). The gazeflow header and the frame-info
//! block ride along as in raw images, so a compressed recording still replays with its lineage.

use crate::fields::{CodecError, HEADER_FIELD, PAYLOAD_FIELD};
use crate::proto::{self, Value};
use gazeflow_imgcodec::Layout;
use gazeflow_msg::{FrameInfo, Header, ImageView, PixelEncoding, FRAME_INFO_LEN, HEADER_LEN};

/// How image messages (frames, attention maps) are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ImageCodec {
    /// `foxglove.RawImage`, byte-exact (the default).
    #[default]
    Raw,
    /// `foxglove.CompressedImage` JPEG at this quality (1-100); 8-bit images only.
    Jpeg(u8),
    /// `foxglove.CompressedImage` PNG, lossless; 8-bit images only.
    Png,
}

impl ImageCodec {
    /// Whether this codec can store an image of `encoding` (else it is stored raw).
    pub fn handles(self, encoding: PixelEncoding) -> bool {
        !matches!(self, ImageCodec::Raw)
            && matches!(encoding, PixelEncoding::Rgb8 | PixelEncoding::Mono8)
    }
}

impl std::str::FromStr for ImageCodec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "raw" | "none" => Ok(Self::Raw),
            "png" => Ok(Self::Png),
            "jpeg" | "jpg" => Ok(Self::Jpeg(90)),
            other => Err(format!(
                "image codec must be raw, jpeg or png, not `{other}`"
            )),
        }
    }
}

/// Encodes an image sample as `foxglove.CompressedImage` into `out` (cleared first).
pub fn encode(
    header: &Header,
    info: FrameInfo,
    payload: &[u8],
    codec: ImageCodec,
    out: &mut Vec<u8>,
) -> Result<(), CodecError> {
    out.clear();
    let layout = match info.encoding {
        PixelEncoding::Rgb8 => Layout::Rgb,
        _ => Layout::Luma,
    };
    // Packed rows: drop any stride padding first.
    let pixels = payload.get(FRAME_INFO_LEN..).unwrap_or_default();
    let packed = ImageView::of_frame(&info, pixels)?.to_packed();
    let mut data = Vec::with_capacity(packed.len() / 4);
    let (w32, h32) = (info.width, info.height);
    let format = match codec {
        ImageCodec::Jpeg(q) => {
            gazeflow_imgcodec::jpeg(&packed, w32, h32, layout, q, &mut data)?;
            "jpeg"
        }
        ImageCodec::Png | ImageCodec::Raw => {
            gazeflow_imgcodec::png(&packed, w32, h32, layout, &mut data)?;
            "png"
        }
    };
    let mut head = [0u8; HEADER_LEN];
    header.write_to(&mut head);
    // The info block as it will be after decoding: packed rows.
    let mut packed_info = [0u8; FRAME_INFO_LEN];
    FrameInfo::packed(info.width, info.height, info.encoding).write_to(&mut packed_info);
    proto::timestamp(out, 1, header.capture_ns);
    proto::bytes(out, 4, header.producer().as_bytes());
    proto::bytes(out, 2, &data);
    proto::bytes(out, 3, format.as_bytes());
    proto::bytes(out, HEADER_FIELD, &head);
    proto::bytes(out, PAYLOAD_FIELD, &packed_info);
    Ok(())
}

/// Whether a stored image message is a `CompressedImage` (its field 2 is bytes; in `RawImage`
/// field 2 is the fixed32 width).
pub fn is_compressed(data: &[u8]) -> bool {
    proto::fields(data).any(|f| matches!(f, Ok((2, Value::Bytes(_)))))
}

/// Decodes a `CompressedImage` back into (header bytes, payload).
pub fn decode(data: &[u8]) -> Result<(Vec<u8>, Vec<u8>), CodecError> {
    let (mut head, mut info, mut image) = (None, None, None);
    for f in proto::fields(data) {
        match f? {
            (HEADER_FIELD, Value::Bytes(b)) => head = Some(b),
            (PAYLOAD_FIELD, Value::Bytes(b)) => info = Some(b),
            (2, Value::Bytes(b)) => image = Some(b),
            _ => {}
        }
    }
    let head = head.ok_or(CodecError::NoHeader)?;
    let info_bytes = info.ok_or(CodecError::NoHeader)?;
    let info = FrameInfo::parse(info_bytes)?;
    let img = image::load_from_memory(image.unwrap_or_default())
        .map_err(|e| CodecError::Decode(Box::new(e)))?;
    let pixels = match info.encoding {
        PixelEncoding::Rgb8 => img.to_rgb8().into_raw(),
        PixelEncoding::Mono8 => img.to_luma8().into_raw(),
        other => {
            return Err(CodecError::Image(format!(
                "cannot hold {other:?} compressed"
            )))
        }
    };
    if pixels.len() != info.pixel_bytes() {
        return Err(CodecError::Image(format!(
            "compressed image is {} bytes of pixels, header says {}x{}",
            pixels.len(),
            info.width,
            info.height
        )));
    }
    let mut payload = Vec::with_capacity(info.payload_len());
    payload.extend_from_slice(info_bytes);
    payload.extend_from_slice(&pixels);
    Ok((head.to_vec(), payload))
}
