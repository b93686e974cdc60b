//! How a message looks in the live view: its image codec and downscale, applied before the
//! recording's own encoder (`gazeflow_record::codec`), so the bytes a client receives are what
//! the logger would have written for the same settings.

use anyhow::{bail, Context, Result};
use fast_image_resize::images::{TypedImage, TypedImageRef};
use fast_image_resize::pixels::{U8x3, U8};
use fast_image_resize::{PixelTrait, ResizeAlg, ResizeOptions, Resizer};
use gazeflow_msg::{
    Detection, FrameInfo, GazePoint, Header, ImageView, MessageKind, PixelEncoding,
};
use gazeflow_record::{codec, ImageCodec};

/// The live view's encoding settings (the node's params).
pub struct Look {
    codec: ImageCodec,
    downscale: u32,
    resizer: Resizer,
    /// The downscaled payload of the message being encoded (reused).
    scaled: Vec<u8>,
}

impl Look {
    /// From the params `image_codec`, `jpeg_quality` and `downscale`.
    pub fn new(image_codec: &str, jpeg_quality: u8, downscale: u32) -> Result<Self> {
        let codec = match image_codec.parse().map_err(anyhow::Error::msg)? {
            ImageCodec::Jpeg(_) => ImageCodec::Jpeg(jpeg_quality.clamp(1, 100)),
            other => other,
        };
        if !(1..=16).contains(&downscale) {
            bail!("downscale must be 1 to 16, not {downscale}");
        }
        Ok(Self {
            codec,
            downscale,
            resizer: Resizer::new(),
            scaled: Vec::new(),
        })
    }

    /// Encodes one sample into `out` as its channel's message.
    pub fn encode(&mut self, header: &Header, payload: &[u8], out: &mut Vec<u8>) -> Result<()> {
        let kind = header.kind();
        if self.downscale > 1 && self.rescale(kind, payload)? {
            let mut h = *header;
            h.payload_len = self.scaled.len() as u32;
            codec::encode_as(&h, &self.scaled, self.codec, out)?;
        } else {
            codec::encode_as(header, payload, self.codec, out)?;
        }
        Ok(())
    }

    /// Writes the downscaled form of `payload` into `self.scaled`; false when this kind keeps
    /// its size.
    fn rescale(&mut self, kind: Option<MessageKind>, payload: &[u8]) -> Result<bool> {
        let d = self.downscale as f32;
        match kind {
            Some(MessageKind::Frame) => self.shrink_frame(payload),
            Some(MessageKind::GazePoints) => {
                let mut points = GazePoint::decode_list(payload)?;
                for p in &mut points {
                    p.x_px /= d;
                    p.y_px /= d;
                }
                self.scaled = GazePoint::encode_list(&points);
                Ok(true)
            }
            Some(MessageKind::Detections) => {
                let mut dets = Detection::decode_list(payload)?;
                for b in &mut dets {
                    b.x_px /= d;
                    b.y_px /= d;
                    b.width_px /= d;
                    b.height_px /= d;
                }
                self.scaled = Detection::encode_list(&dets);
                Ok(true)
            }
            _ => Ok(false),
        }
    }

    /// An 8-bit frame (rgb8, bgr8, mono8) at 1/downscale of its size, area-averaged.
    fn shrink_frame(&mut self, payload: &[u8]) -> Result<bool> {
        let info = FrameInfo::read_from(payload)?;
        let three = match info.encoding {
            PixelEncoding::Rgb8 | PixelEncoding::Bgr8 => true,
            PixelEncoding::Mono8 => false,
            PixelEncoding::Mono16 | PixelEncoding::Mono32f => return Ok(false),
        };
        let bpp = info.encoding.bytes_per_pixel();
        let (nw, nh) = (
            (info.width / self.downscale).max(1),
            (info.height / self.downscale).max(1),
        );
        let pixels = payload
            .get(gazeflow_msg::FRAME_INFO_LEN..info.payload_len())
            .context("frame shorter than its size says")?;
        let packed = ImageView::of_frame(&info, pixels)?.to_packed();
        let mut out = vec![0u8; nw as usize * nh as usize * bpp];
        let (from, to) = (
            (info.width, info.height, &packed[..]),
            (nw, nh, &mut out[..]),
        );
        if three {
            area_average::<U8x3>(&mut self.resizer, from, to)?;
        } else {
            area_average::<U8>(&mut self.resizer, from, to)?;
        }
        let out_info = FrameInfo::packed(nw, nh, info.encoding);
        self.scaled.clear();
        self.scaled.resize(gazeflow_msg::FRAME_INFO_LEN, 0);
        out_info.write_to(&mut self.scaled[..gazeflow_msg::FRAME_INFO_LEN]);
        self.scaled.extend_from_slice(&out);
        Ok(true)
    }
}

/// `from` (width, height, packed pixels of `P`) shrunk into `to`, each output pixel the mean
/// of the input pixels it covers. Typed, so only `P`'s resizing code is compiled
/// (`Resizer::resize` compiles it for all thirteen pixel types: a minute of this binary's build).
fn area_average<P: PixelTrait>(
    resizer: &mut Resizer,
    (w, h, src): (u32, u32, &[u8]),
    (nw, nh, dst): (u32, u32, &mut [u8]),
) -> Result<()> {
    let src = TypedImageRef::<P>::from_buffer(w, h, src).context("frame for downscaling")?;
    let mut dst = TypedImage::<P>::from_buffer(nw, nh, dst).context("downscaled frame")?;
    let opts =
        ResizeOptions::new().resize_alg(ResizeAlg::Convolution(fast_image_resize::FilterType::Box));
    resizer
        .resize_typed(&src, &mut dst, &opts)
        .context("downscaling a frame")
}

#[cfg(test)]
mod tests {
    use super::*;
    use gazeflow_record::codec::decode;

    fn frame(w: u32, h: u32) -> (Header, Vec<u8>) {
        let info = FrameInfo::packed(w, h, PixelEncoding::Rgb8);
        let mut payload = vec![0u8; gazeflow_msg::FRAME_INFO_LEN];
        info.write_to(&mut payload);
        payload.extend((0..w * h * 3).map(|i| (i % 251) as u8));
        let mut header = Header::new(MessageKind::Frame, "cam");
        header.payload_len = payload.len() as u32;
        (header, payload)
    }

    #[test]
    fn raw_at_full_size_is_the_recordings_message() {
        let (header, payload) = frame(8, 6);
        let mut look = Look::new("raw", 80, 1).expect("look");
        let (mut ours, mut theirs) = (Vec::new(), Vec::new());
        look.encode(&header, &payload, &mut ours).expect("encode");
        codec::encode(&header, &payload, &mut theirs).expect("encode");
        assert_eq!(ours, theirs);
    }

    #[test]
    fn downscale_halves_frames_and_the_gaze_on_them() {
        let (header, payload) = frame(8, 6);
        let mut look = Look::new("raw", 80, 2).expect("look");
        let mut out = Vec::new();
        look.encode(&header, &payload, &mut out).expect("encode");
        let sample = decode(MessageKind::Frame, &out).expect("decode");
        let info = FrameInfo::read_from(&sample.payload).expect("info");
        assert_eq!((info.width, info.height), (4, 3));

        let points = GazePoint::encode_list(&[GazePoint {
            x_px: 100.0,
            y_px: 50.0,
            stamp_ns: 7,
        }]);
        let mut h = Header::new(MessageKind::GazePoints, "proj");
        h.payload_len = points.len() as u32;
        look.encode(&h, &points, &mut out).expect("encode");
        let back = decode(MessageKind::GazePoints, &out).expect("decode");
        let p = GazePoint::decode_list(&back.payload).expect("points");
        assert_eq!((p[0].x_px, p[0].y_px), (50.0, 25.0));
    }

    #[test]
    fn bad_settings_are_refused() {
        assert!(Look::new("webp", 80, 1).is_err());
        assert!(Look::new("raw", 80, 0).is_err());
        assert!(Look::new("raw", 80, 17).is_err());
    }
}
