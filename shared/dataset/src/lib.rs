//! Training samples from recordings: every car frame of an MCAP file with the gaze that belongs
//! to it, the attention target made by `gazeflow-heatmap` (the aggregator node's own code, so
//! training and inference targets cannot drift apart), the obstacle labels and the driver's
//! command. One reader for the attention model, the detector and the policy; no model crates.
//!
//! Topics are found by name and kind: frames on `*/frame`, gaze per frame on `*/points` (the
//! gaze projector's output) or, failing that, per sample on `*/gaze_truth` (the simulator's
//! exact gaze), grouped by the frame in their lineage; `*/labels` and `*/expert` when present.

use gazeflow_heatmap::{Aggregator, HeatmapParams};
use gazeflow_msg::{Detection, DriveCommand, FrameInfo, GazePoint, MessageKind, PixelEncoding};
use gazeflow_record::{ReadError, Recording};
use std::collections::BTreeMap;
use std::path::Path;

/// One car frame and what belongs to it.
#[derive(Debug, Clone)]
pub struct FrameSample {
    /// The frame's sequence number (its lineage).
    pub sequence: u64,
    /// Its capture time (ns).
    pub capture_ns: u64,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Packed RGB8 pixels.
    pub rgb: Vec<u8>,
    /// Gaze inside this frame, car pixels (the fixations of the metrics).
    pub gaze: Vec<(f32, f32)>,
    /// The attention target after this frame: mono8, `width * height` (empty when read
    /// without heatmap parameters).
    pub attention: Vec<u8>,
    /// Obstacle boxes, if recorded.
    pub labels: Vec<Detection>,
    /// The driver's command, if recorded.
    pub command: Option<DriveCommand>,
}

/// Why a recording gives no samples.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// The file cannot be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A needed topic is missing.
    #[error("{path}: no {what} topic (found: {found})")]
    Missing {
        /// The recording.
        path: String,
        /// What was looked for.
        what: &'static str,
        /// The topics there are.
        found: String,
    },
}

/// Which topics of a recording feed the samples.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics {
    /// Car frames.
    pub frame: String,
    /// Gaze, and whether it is per frame (`points`) or per sample (`gaze_truth`).
    pub gaze: Option<(String, bool)>,
    /// Labels.
    pub labels: Option<String>,
    /// Commands.
    pub expert: Option<String>,
}

/// Finds the topics of `rec` by name and kind.
pub fn topics(rec: &Recording) -> Result<Topics, DatasetError> {
    let all = rec.topics()?;
    let find = |suffix: &str, kind: MessageKind| {
        let mut c: Vec<&str> = all
            .iter()
            .filter(|t| t.kind == Some(kind) && t.name.ends_with(suffix))
            .map(|t| t.name.as_str())
            .collect();
        c.sort_by_key(|n| (!n.starts_with("camera/"), n.len()));
        c.first().map(|s| s.to_string())
    };
    let frame = find("/frame", MessageKind::Frame).ok_or_else(|| DatasetError::Missing {
        path: rec.path().display().to_string(),
        what: "car frame (*/frame)",
        found: all
            .iter()
            .map(|t| t.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
    })?;
    let gaze = find("/points", MessageKind::GazePoints)
        .map(|t| (t, true))
        .or_else(|| find("/gaze_truth", MessageKind::GazePoints).map(|t| (t, false)));
    Ok(Topics {
        frame,
        gaze,
        labels: find("/labels", MessageKind::Detections),
        expert: find("/expert", MessageKind::DriveCommand),
    })
}

/// Reads every frame of a recording with its gaze, target, labels and command, in frame order;
/// `each` gets them one at a time (a minute of drive is 2 GB of frames: nothing is held).
pub fn for_each_frame(
    path: &Path,
    heatmap: HeatmapParams,
    each: impl FnMut(FrameSample),
) -> Result<usize, DatasetError> {
    read_frames(path, Some(heatmap), each)
}

/// Frames waiting until the streams that follow them (gaze comes up to a few frames late) have
/// moved past their sequence number, and the attention target's running state.
struct Pending<F> {
    frames: BTreeMap<u64, FrameSample>,
    /// Gaze that came before its frame.
    early_gaze: BTreeMap<u64, Vec<(f32, f32)>>,
    heatmap: Option<HeatmapParams>,
    agg: Option<Aggregator>,
    count: usize,
    each: F,
}

impl<F: FnMut(FrameSample)> Pending<F> {
    fn frame(&mut self, mut sample: FrameSample) {
        sample.gaze = self.early_gaze.remove(&sample.sequence).unwrap_or_default();
        self.frames.insert(sample.sequence, sample);
    }

    fn gaze(&mut self, seq: u64, points: impl Iterator<Item = (f32, f32)>) {
        match self.frames.get_mut(&seq) {
            Some(p) => p.gaze.extend(points),
            None => self.early_gaze.entry(seq).or_default().extend(points),
        }
    }

    /// Hands out every frame before `upto`, with its target.
    fn flush(&mut self, upto: u64) {
        while self
            .frames
            .first_key_value()
            .is_some_and(|(&s, _)| s < upto)
        {
            let Some((_, mut p)) = self.frames.pop_first() else {
                break;
            };
            // Only gaze inside the frame counts (the projector drops the rest the same way).
            let (w, h) = (p.width as f32, p.height as f32);
            p.gaze
                .retain(|&(x, y)| x >= 0.0 && y >= 0.0 && x < w && y < h);
            if let Some(heatmap) = self.heatmap {
                let a = self
                    .agg
                    .get_or_insert_with(|| Aggregator::new(p.width, p.height, heatmap));
                if a.width() != p.width || a.height() != p.height {
                    *a = Aggregator::new(p.width, p.height, heatmap);
                }
                a.update(&p.gaze);
                let mut map = vec![0u8; p.width * p.height];
                a.write_mono8(&mut map);
                p.attention = map;
            }
            self.count += 1;
            (self.each)(p);
        }
    }
}

/// A recorded RGB8 frame as a sample (packed rows), `None` for other encodings.
fn frame_sample(header: &gazeflow_msg::Header, payload: &[u8]) -> Option<FrameSample> {
    let info = FrameInfo::parse(payload).ok()?;
    if info.encoding != PixelEncoding::Rgb8 {
        return None;
    }
    let (w, h) = (info.width as usize, info.height as usize);
    let px = &payload[gazeflow_msg::FRAME_INFO_LEN..];
    let mut rgb = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        let start = y * info.stride as usize;
        rgb.extend_from_slice(&px[start..start + w * 3]);
    }
    Some(FrameSample {
        sequence: header.source_sequence,
        capture_ns: header.capture_ns,
        width: w,
        height: h,
        rgb,
        gaze: Vec::new(),
        attention: Vec::new(),
        labels: Vec::new(),
        command: None,
    })
}

/// As [`for_each_frame`], with the attention target made only when `heatmap` is given (it is
/// the costly part of reading; a reader that does not use it leaves `attention` empty).
pub fn read_frames(
    path: &Path,
    heatmap: Option<HeatmapParams>,
    each: impl FnMut(FrameSample),
) -> Result<usize, DatasetError> {
    let rec = Recording::open(path)?;
    let t = topics(&rec)?;
    let is_gaze = |name: &str| t.gaze.as_ref().is_some_and(|(g, _)| g == name);
    let wanted = |name: &str| {
        name == t.frame
            || is_gaze(name)
            || t.labels.as_deref() == Some(name)
            || t.expert.as_deref() == Some(name)
    };
    let mut pending = Pending {
        frames: BTreeMap::new(),
        early_gaze: BTreeMap::new(),
        heatmap,
        agg: None,
        count: 0,
        each,
    };
    const LAG: u64 = 8;
    let mut newest = 0u64;
    for r in rec.samples(wanted)? {
        let r = r?;
        let seq = r.sample.header.source_sequence;
        let payload = &r.sample.payload;
        if r.topic == t.frame {
            if let Some(sample) = frame_sample(&r.sample.header, payload) {
                pending.frame(sample);
                newest = newest.max(seq);
            }
        } else if is_gaze(&r.topic) {
            if let Ok(points) = GazePoint::decode_list(payload) {
                pending.gaze(seq, points.iter().map(|p| (p.x_px, p.y_px)));
            }
        } else if t.labels.as_deref() == Some(&r.topic) {
            if let (Ok(d), Some(p)) = (
                Detection::decode_list(payload),
                pending.frames.get_mut(&seq),
            ) {
                p.labels = d;
            }
        } else if t.expert.as_deref() == Some(&r.topic) {
            if let (Ok(c), Some(p)) = (DriveCommand::decode(payload), pending.frames.get_mut(&seq))
            {
                p.command = Some(c);
            }
        }
        pending.flush(newest.saturating_sub(LAG));
    }
    pending.flush(u64::MAX);
    Ok(pending.count)
}
