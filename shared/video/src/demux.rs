//! H.264 packets out of .mp4 and .mkv files, as Annex-B byte streams the decoder takes.
//!
//! Both containers store NAL units with a length prefix and the SPS/PPS in an `avcC` record;
//! the decoder wants start codes and the parameter sets in band, so each keyframe gets them
//! prepended.

use crate::VideoError;
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

/// One compressed picture.
pub struct Packet {
    /// Annex-B bytes (start codes, parameter sets before keyframes).
    pub annexb: Vec<u8>,
    /// Presentation time from the start of the file (ns).
    pub pts_ns: u64,
}

/// What the container says about the video track.
#[derive(Debug, Clone, Copy)]
pub struct TrackInfo {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Frames in the track, when the container says.
    pub frames: Option<u64>,
}

/// A source of packets in decode order.
pub trait Demuxer {
    /// The video track.
    fn info(&self) -> TrackInfo;
    /// The next packet, or None at the end.
    fn next_packet(&mut self) -> Result<Option<Packet>, VideoError>;
}

fn err(path: &str, what: impl std::fmt::Display) -> VideoError {
    VideoError::File {
        path: path.to_string(),
        what: what.to_string(),
    }
}

const START: [u8; 4] = [0, 0, 0, 1];

/// Parameter sets and NAL length size from an `avcC` record (ISO 14496-15).
struct AvcConfig {
    length_size: usize,
    parameter_sets: Vec<u8>,
}

impl AvcConfig {
    fn parse(c: &[u8]) -> Result<Self, String> {
        let bad = || format!("malformed avcC record ({} bytes)", c.len());
        if c.len() < 7 {
            return Err(bad());
        }
        let length_size = usize::from(c[4] & 3) + 1;
        let mut at = 5;
        let mut parameter_sets = Vec::new();
        for mask in [0x1f, 0xff] {
            let count = c.get(at).ok_or_else(bad)? & mask;
            at += 1;
            for _ in 0..count {
                let len = c.get(at..at + 2).ok_or_else(bad)?;
                let len = usize::from(u16::from_be_bytes([len[0], len[1]]));
                let nal = c.get(at + 2..at + 2 + len).ok_or_else(bad)?;
                parameter_sets.extend_from_slice(&START);
                parameter_sets.extend_from_slice(nal);
                at += 2 + len;
            }
        }
        Ok(Self {
            length_size,
            parameter_sets,
        })
    }

    fn from_sets(length_size: usize, sps: &[Vec<u8>], pps: &[Vec<u8>]) -> Self {
        let mut parameter_sets = Vec::new();
        for nal in sps.iter().chain(pps) {
            parameter_sets.extend_from_slice(&START);
            parameter_sets.extend_from_slice(nal);
        }
        Self {
            length_size,
            parameter_sets,
        }
    }

    /// Length-prefixed NAL units to Annex B.
    fn to_annexb(&self, sample: &[u8], keyframe: bool) -> Result<Vec<u8>, String> {
        let mut out = Vec::with_capacity(sample.len() + self.parameter_sets.len() + 16);
        if keyframe {
            out.extend_from_slice(&self.parameter_sets);
        }
        let mut at = 0;
        while at < sample.len() {
            let len_bytes = sample
                .get(at..at + self.length_size)
                .ok_or("NAL length runs past the sample")?;
            let len = len_bytes
                .iter()
                .fold(0usize, |n, &b| (n << 8) | usize::from(b));
            at += self.length_size;
            let nal = sample
                .get(at..at + len)
                .ok_or("NAL unit runs past the sample")?;
            if !nal.is_empty() {
                out.extend_from_slice(&START);
                out.extend_from_slice(nal);
            }
            at += len;
        }
        Ok(out)
    }
}

/// Opens `path` by its extension.
pub fn open(path: &Path) -> Result<Box<dyn Demuxer>, VideoError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("mp4" | "m4v" | "mov") => Ok(Box::new(Mp4::open(path)?)),
        Some("mkv" | "webm") => Ok(Box::new(Mkv::open(path)?)),
        _ => Err(err(
            &path.display().to_string(),
            "video files must be .mp4 or .mkv (H.264)",
        )),
    }
}

struct Mp4 {
    path: String,
    reader: mp4::Mp4Reader<BufReader<File>>,
    track: u32,
    next: u32,
    count: u32,
    timescale: u64,
    avc: AvcConfig,
    info: TrackInfo,
}

impl Mp4 {
    fn open(path: &Path) -> Result<Self, VideoError> {
        let name = path.display().to_string();
        let file = File::open(path).map_err(|e| err(&name, format!("cannot open: {e}")))?;
        let size = file.metadata().map_err(|e| err(&name, e))?.len();
        let reader = mp4::Mp4Reader::read_header(BufReader::new(file), size)
            .map_err(|e| err(&name, format!("not a readable MP4 file: {e}")))?;
        let track = reader
            .tracks()
            .values()
            .find(|t| matches!(t.media_type(), Ok(mp4::MediaType::H264)))
            .ok_or_else(|| err(&name, "no H.264 video track"))?;
        let avc1 = track
            .trak
            .mdia
            .minf
            .stbl
            .stsd
            .avc1
            .as_ref()
            .ok_or_else(|| err(&name, "H.264 track without an avc1 sample entry"))?;
        let sps: Vec<Vec<u8>> = avc1
            .avcc
            .sequence_parameter_sets
            .iter()
            .map(|n| n.bytes.clone())
            .collect();
        let pps: Vec<Vec<u8>> = avc1
            .avcc
            .picture_parameter_sets
            .iter()
            .map(|n| n.bytes.clone())
            .collect();
        let avc = AvcConfig::from_sets(
            usize::from(avc1.avcc.length_size_minus_one & 3) + 1,
            &sps,
            &pps,
        );
        let info = TrackInfo {
            width: u32::from(track.width()),
            height: u32::from(track.height()),
            frames: Some(u64::from(track.sample_count())),
        };
        Ok(Self {
            path: name,
            track: track.track_id(),
            count: track.sample_count(),
            timescale: u64::from(track.timescale().max(1)),
            next: 1,
            avc,
            info,
            reader,
        })
    }
}

impl Demuxer for Mp4 {
    fn info(&self) -> TrackInfo {
        self.info
    }

    fn next_packet(&mut self) -> Result<Option<Packet>, VideoError> {
        while self.next <= self.count {
            let id = self.next;
            self.next += 1;
            let sample = self.reader.read_sample(self.track, id);
            let Some(s) = sample.map_err(|e| err(&self.path, format!("sample {id}: {e}")))? else {
                continue;
            };
            let pts = (s.start_time as i64 + i64::from(s.rendering_offset)).max(0) as u64;
            return Ok(Some(Packet {
                annexb: self
                    .avc
                    .to_annexb(&s.bytes, s.is_sync || id == 1)
                    .map_err(|e| err(&self.path, format!("sample {id}: {e}")))?,
                pts_ns: (u128::from(pts) * 1_000_000_000 / u128::from(self.timescale)) as u64,
            }));
        }
        Ok(None)
    }
}

struct Mkv {
    path: String,
    file: matroska_demuxer::MatroskaFile<BufReader<File>>,
    track: u64,
    scale_ns: u64,
    avc: AvcConfig,
    info: TrackInfo,
    first: bool,
    frame: matroska_demuxer::Frame,
}

impl Mkv {
    fn open(path: &Path) -> Result<Self, VideoError> {
        let name = path.display().to_string();
        let file = File::open(path).map_err(|e| err(&name, format!("cannot open: {e}")))?;
        let file = matroska_demuxer::MatroskaFile::open(BufReader::new(file))
            .map_err(|e| err(&name, format!("not a readable Matroska file: {e}")))?;
        let entry = file
            .tracks()
            .iter()
            .find(|t| t.codec_id() == "V_MPEG4/ISO/AVC")
            .ok_or_else(|| err(&name, "no H.264 video track"))?;
        let private = entry
            .codec_private()
            .ok_or_else(|| err(&name, "H.264 track without avcC"))?;
        let avc = AvcConfig::parse(private).map_err(|e| err(&name, e))?;
        let (width, height) = entry
            .video()
            .map(|v| (v.pixel_width().get() as u32, v.pixel_height().get() as u32))
            .ok_or_else(|| err(&name, "video track without dimensions"))?;
        let track = entry.track_number().get();
        let scale_ns = file.info().timestamp_scale().get();
        Ok(Self {
            path: name,
            file,
            track,
            scale_ns,
            avc,
            info: TrackInfo {
                width,
                height,
                frames: None,
            },
            first: true,
            frame: matroska_demuxer::Frame::default(),
        })
    }
}

impl Demuxer for Mkv {
    fn info(&self) -> TrackInfo {
        self.info
    }

    fn next_packet(&mut self) -> Result<Option<Packet>, VideoError> {
        loop {
            let more = self
                .file
                .next_frame(&mut self.frame)
                .map_err(|e| err(&self.path, format!("reading a Matroska frame: {e}")))?;
            if !more {
                return Ok(None);
            }
            if self.frame.track != self.track {
                continue;
            }
            let key = self.first || self.frame.is_keyframe.unwrap_or(false);
            self.first = false;
            return Ok(Some(Packet {
                annexb: self
                    .avc
                    .to_annexb(&self.frame.data, key)
                    .map_err(|e| err(&self.path, e))?,
                pts_ns: self.frame.timestamp.saturating_mul(self.scale_ns),
            }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn avcc_record_and_length_prefixed_nals_become_annexb() {
        // version 1, profile 100, compat 0, level 31, 4-byte lengths, 1 SPS, 1 PPS.
        let avcc = [
            1, 100, 0, 31, 0xff, 0xe1, 0, 3, 0x67, 1, 2, 1, 0, 2, 0x68, 9,
        ];
        let c = AvcConfig::parse(&avcc).expect("parses");
        assert_eq!(c.length_size, 4);
        assert_eq!(
            c.parameter_sets,
            [0, 0, 0, 1, 0x67, 1, 2, 0, 0, 0, 1, 0x68, 9]
        );
        let sample = [0, 0, 0, 2, 0x65, 7, 0, 0, 0, 0, 0, 0, 0, 1, 0x41];
        let out = c.to_annexb(&sample, true).expect("converts");
        let mut want = c.parameter_sets.clone();
        want.extend_from_slice(&[0, 0, 0, 1, 0x65, 7, 0, 0, 0, 1, 0x41]);
        assert_eq!(out, want);
        assert!(c.to_annexb(&[0, 0, 0, 9, 1], false).is_err());
        assert!(AvcConfig::parse(&avcc[..9]).is_err());
    }
}
