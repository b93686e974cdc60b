//! Payload layouts after the header. Little-endian, fixed-size records, no padding surprises:
//! a Python node reads them with `struct.unpack_from`.

/// Bytes of [`FrameInfo`] in front of the pixels.
pub const FRAME_INFO_LEN: usize = 16;
/// Bytes of the count prefix of list payloads (count u32, reserved u32).
pub const LIST_PREFIX_LEN: usize = 8;

/// Why a payload cannot be read as the layout it claims.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum PayloadError {
    /// Too few bytes for the declared layout.
    #[error("payload of {actual} bytes, layout needs {needed}")]
    TooShort {
        /// Bytes the layout needs.
        needed: usize,
        /// Bytes present.
        actual: usize,
    },
    /// Unknown pixel encoding value.
    #[error("unknown pixel encoding {0}")]
    Encoding(u32),
    /// More bytes than the declared layout (a payload is exactly its layout).
    #[error("payload of {actual} bytes, layout needs exactly {needed}")]
    TooLong {
        /// Bytes the layout needs.
        needed: usize,
        /// Bytes present.
        actual: usize,
    },
    /// An image side of 0 or beyond [`crate::validate::MAX_IMAGE_SIDE`], or a size that
    /// overflows.
    #[error("image of {width}x{height} pixels is not a plausible size")]
    Size {
        /// Declared width.
        width: u32,
        /// Declared height.
        height: u32,
    },
    /// A list count whose byte size overflows.
    #[error("list count {0} is impossibly large")]
    Count(usize),
    /// A NaN or infinity where the kind needs a number.
    #[error("value {at} is not a finite number")]
    NotFinite {
        /// Index of the offending value (record or pixel).
        at: usize,
    },
    /// Stride smaller than a row.
    #[error("stride {stride} is smaller than a row of {row} bytes")]
    Stride {
        /// Declared stride.
        stride: u32,
        /// Bytes one row needs.
        row: usize,
    },
}

/// How pixels are stored, matching the encodings ROS and Foxglove users know.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PixelEncoding {
    /// 3 bytes per pixel, R G B.
    Rgb8 = 0,
    /// 3 bytes per pixel, B G R.
    Bgr8 = 1,
    /// 1 byte per pixel.
    Mono8 = 2,
    /// 2 bytes per pixel, little-endian.
    Mono16 = 3,
    /// 4 bytes per pixel, little-endian f32 (float attention maps).
    Mono32f = 4,
}

impl PixelEncoding {
    /// Bytes per pixel.
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            PixelEncoding::Rgb8 | PixelEncoding::Bgr8 => 3,
            PixelEncoding::Mono8 => 1,
            PixelEncoding::Mono16 => 2,
            PixelEncoding::Mono32f => 4,
        }
    }

    /// The encoding name Foxglove's `RawImage` uses.
    pub fn name(self) -> &'static str {
        match self {
            PixelEncoding::Rgb8 => "rgb8",
            PixelEncoding::Bgr8 => "bgr8",
            PixelEncoding::Mono8 => "mono8",
            PixelEncoding::Mono16 => "mono16",
            PixelEncoding::Mono32f => "32FC1",
        }
    }

    fn from_u32(v: u32) -> Result<Self, PayloadError> {
        Ok(match v {
            0 => PixelEncoding::Rgb8,
            1 => PixelEncoding::Bgr8,
            2 => PixelEncoding::Mono8,
            3 => PixelEncoding::Mono16,
            4 => PixelEncoding::Mono32f,
            other => return Err(PayloadError::Encoding(other)),
        })
    }
}

/// Geometry of an image payload (camera frames and attention maps).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameInfo {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Bytes per row, at least `width * bytes_per_pixel`.
    pub stride: u32,
    /// Pixel layout.
    pub encoding: PixelEncoding,
}

impl FrameInfo {
    /// A tightly packed image.
    pub fn packed(width: u32, height: u32, encoding: PixelEncoding) -> Self {
        Self {
            width,
            height,
            stride: width * encoding.bytes_per_pixel() as u32,
            encoding,
        }
    }

    /// Pixel bytes after the info block.
    pub fn pixel_bytes(&self) -> usize {
        self.stride as usize * self.height as usize
    }

    /// Whole payload size: info block plus pixels.
    pub fn payload_len(&self) -> usize {
        FRAME_INFO_LEN + self.pixel_bytes()
    }

    /// Writes the info block to the start of `out`.
    pub fn write_to(&self, out: &mut [u8]) {
        out[0..4].copy_from_slice(&self.width.to_le_bytes());
        out[4..8].copy_from_slice(&self.height.to_le_bytes());
        out[8..12].copy_from_slice(&self.stride.to_le_bytes());
        out[12..16].copy_from_slice(&(self.encoding as u32).to_le_bytes());
    }

    /// Reads the info block and checks that the pixels fit in `payload`.
    pub fn read_from(payload: &[u8]) -> Result<Self, PayloadError> {
        let info = Self::parse(payload)?;
        need(payload, info.payload_len())?;
        Ok(info)
    }

    /// Reads and checks just the 16-byte info block (the pixels may be elsewhere, e.g.
    /// compressed in a recording).
    pub fn parse(payload: &[u8]) -> Result<Self, PayloadError> {
        need(payload, FRAME_INFO_LEN)?;
        let info = Self {
            width: u32_at(payload, 0),
            height: u32_at(payload, 4),
            stride: u32_at(payload, 8),
            encoding: PixelEncoding::from_u32(u32_at(payload, 12))?,
        };
        let row = info.width as usize * info.encoding.bytes_per_pixel();
        if (info.stride as usize) < row {
            return Err(PayloadError::Stride {
                stride: info.stride,
                row,
            });
        }
        Ok(info)
    }
}

/// Where a person looked, in camera pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GazePoint {
    /// Column in pixels.
    pub x_px: f32,
    /// Row in pixels.
    pub y_px: f32,
    /// When the eye tracker took the sample (ns, Unix epoch).
    pub stamp_ns: u64,
}

/// One detected object, box in camera pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Class index.
    pub class_id: u32,
    /// Confidence 0..1.
    pub score: f32,
    /// Left edge.
    pub x_px: f32,
    /// Top edge.
    pub y_px: f32,
    /// Width.
    pub width_px: f32,
    /// Height.
    pub height_px: f32,
}

/// What the policy tells the car.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveCommand {
    /// Steering angle, radians, positive left.
    pub steering_rad: f32,
    /// Forward speed, metres per second.
    pub speed_mps: f32,
}

/// Object classes of [`Detection::class_id`], shared by the simulator's labels, the detector
/// and the recordings, so a class number means the same thing everywhere.
pub const CLASS_NAMES: [&str; 2] = ["box", "car"];

/// Bytes of one encoded [`GazePoint`].
pub const GAZE_POINT_LEN: usize = 16;
/// Bytes of one encoded [`Detection`].
pub const DETECTION_LEN: usize = 24;
/// Bytes of an encoded [`DriveCommand`].
pub const DRIVE_COMMAND_LEN: usize = 8;

impl GazePoint {
    /// Encodes a list of points (count prefix then records).
    pub fn encode_list(points: &[GazePoint]) -> Vec<u8> {
        let mut out = list_prefix(points.len());
        for p in points {
            out.extend_from_slice(&p.x_px.to_le_bytes());
            out.extend_from_slice(&p.y_px.to_le_bytes());
            out.extend_from_slice(&p.stamp_ns.to_le_bytes());
        }
        out
    }

    /// Decodes a list written by [`GazePoint::encode_list`].
    pub fn decode_list(payload: &[u8]) -> Result<Vec<GazePoint>, PayloadError> {
        let n = list_count(payload, GAZE_POINT_LEN)?;
        Ok((0..n)
            .map(|i| {
                let o = LIST_PREFIX_LEN + i * GAZE_POINT_LEN;
                GazePoint {
                    x_px: f32_at(payload, o),
                    y_px: f32_at(payload, o + 4),
                    stamp_ns: u64_at(payload, o + 8),
                }
            })
            .collect())
    }
}

impl Detection {
    /// Encodes a list of detections (count prefix then records).
    pub fn encode_list(dets: &[Detection]) -> Vec<u8> {
        let mut out = list_prefix(dets.len());
        for d in dets {
            for v in [d.class_id.to_le_bytes(), d.score.to_le_bytes()] {
                out.extend_from_slice(&v);
            }
            for v in [d.x_px, d.y_px, d.width_px, d.height_px] {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        out
    }

    /// Decodes a list written by [`Detection::encode_list`].
    pub fn decode_list(payload: &[u8]) -> Result<Vec<Detection>, PayloadError> {
        let n = list_count(payload, DETECTION_LEN)?;
        Ok((0..n)
            .map(|i| {
                let o = LIST_PREFIX_LEN + i * DETECTION_LEN;
                Detection {
                    class_id: u32_at(payload, o),
                    score: f32_at(payload, o + 4),
                    x_px: f32_at(payload, o + 8),
                    y_px: f32_at(payload, o + 12),
                    width_px: f32_at(payload, o + 16),
                    height_px: f32_at(payload, o + 20),
                }
            })
            .collect())
    }
}

impl DriveCommand {
    /// Encodes the command.
    pub fn encode(&self) -> [u8; DRIVE_COMMAND_LEN] {
        let mut out = [0u8; DRIVE_COMMAND_LEN];
        out[0..4].copy_from_slice(&self.steering_rad.to_le_bytes());
        out[4..8].copy_from_slice(&self.speed_mps.to_le_bytes());
        out
    }

    /// Decodes a command written by [`DriveCommand::encode`].
    pub fn decode(payload: &[u8]) -> Result<Self, PayloadError> {
        need(payload, DRIVE_COMMAND_LEN)?;
        Ok(Self {
            steering_rad: f32_at(payload, 0),
            speed_mps: f32_at(payload, 4),
        })
    }
}

fn need(payload: &[u8], needed: usize) -> Result<(), PayloadError> {
    if payload.len() < needed {
        Err(PayloadError::TooShort {
            needed,
            actual: payload.len(),
        })
    } else {
        Ok(())
    }
}

fn list_prefix(n: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(LIST_PREFIX_LEN + n * DETECTION_LEN);
    out.extend_from_slice(&(n as u32).to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out
}

fn list_count(payload: &[u8], record: usize) -> Result<usize, PayloadError> {
    need(payload, LIST_PREFIX_LEN)?;
    let n = u32_at(payload, 0) as usize;
    need(payload, LIST_PREFIX_LEN + n.saturating_mul(record))?;
    Ok(n)
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

fn f32_at(b: &[u8], i: usize) -> f32 {
    f32::from_bits(u32_at(b, i))
}

fn u64_at(b: &[u8], i: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[i..i + 8]);
    u64::from_le_bytes(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_info_checks_geometry() {
        let info = FrameInfo::packed(4, 2, PixelEncoding::Rgb8);
        let mut buf = vec![0u8; info.payload_len()];
        info.write_to(&mut buf);
        assert_eq!(FrameInfo::read_from(&buf), Ok(info));
        assert!(matches!(
            FrameInfo::read_from(&buf[..buf.len() - 1]),
            Err(PayloadError::TooShort { .. })
        ));
        let mut bad = buf.clone();
        bad[8..12].copy_from_slice(&3u32.to_le_bytes());
        assert!(matches!(
            FrameInfo::read_from(&bad),
            Err(PayloadError::Stride { .. })
        ));
        bad[12..16].copy_from_slice(&99u32.to_le_bytes());
        assert_eq!(FrameInfo::read_from(&bad), Err(PayloadError::Encoding(99)));
    }

    #[test]
    fn lists_round_trip_and_reject_lies() {
        let pts = vec![
            GazePoint {
                x_px: 1.5,
                y_px: -2.0,
                stamp_ns: 9,
            },
            GazePoint {
                x_px: 847.0,
                y_px: 479.0,
                stamp_ns: 10,
            },
        ];
        let enc = GazePoint::encode_list(&pts);
        assert_eq!(GazePoint::decode_list(&enc), Ok(pts));
        let mut lie = enc.clone();
        lie[0..4].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(GazePoint::decode_list(&lie).is_err());

        let dets = vec![Detection {
            class_id: 2,
            score: 0.5,
            x_px: 1.0,
            y_px: 2.0,
            width_px: 3.0,
            height_px: 4.0,
        }];
        assert_eq!(
            Detection::decode_list(&Detection::encode_list(&dets)),
            Ok(dets)
        );
        let cmd = DriveCommand {
            steering_rad: 0.1,
            speed_mps: 2.0,
        };
        assert_eq!(DriveCommand::decode(&cmd.encode()), Ok(cmd));
        assert!(DriveCommand::decode(&[0u8; 3]).is_err());
    }
}
