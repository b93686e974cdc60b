//! Labelled frames of a recording as detector samples: one frame in `every`, its brightness
//! scaled (the paper's perturbation: every RGB value times the factor, clipped to 255), the
//! attention channel added as [`AttentionChannel`] says (a predicted map is computed from the
//! perturbed frame, as the car's attention model would see it), the simulator's boxes as
//! objects, and the whole scaled to fit the detector input (padding comes later, from Mosaic
//! or the letterbox). Frames without any obstacle are kept: they are the negatives.
//!
//! Objects the fit leaves under 2 input pixels a side, or thinner than 1:20, are dropped (the
//! augmentation's rule); no detector at that input size could find them.

use crate::attention_maps::{AttentionChannel, MapCache, MapPredictor};
use crate::LearnError;
use gazeflow_detect::augment::Sample;
use gazeflow_detect::boxes::BBox;
use gazeflow_detect::infer::{fit, frame_sample};
use gazeflow_heatmap::HeatmapParams;
use gazeflow_msg::ImageView;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The simulator's obstacle classes by index (`gazeflow_sim::ObstacleClass`: 0 box, 1 car),
/// the classes every detector here is trained on.
pub const CLASS_NAMES: [&str; 2] = ["box", "car"];

/// How to read a recording.
#[derive(Clone, Copy)]
pub struct ReadOptions<'a> {
    /// One frame in this many becomes a sample.
    pub every: usize,
    /// The attention channel.
    pub channel: AttentionChannel,
    /// The attention model, for [`AttentionChannel::Predicted`].
    pub predictor: Option<&'a MapPredictor>,
    /// Brightness factor (1 = as recorded).
    pub brightness: f32,
    /// The detector input (`[width, height]`) samples are fitted to.
    pub input: [usize; 2],
    /// Predict the attention map from the frame as recorded, before the brightness change:
    /// what the detector scores when its attention input does not move with the lighting.
    pub map_of_unperturbed: bool,
}

/// What one recording gave.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RecordingStats {
    /// The file.
    pub path: String,
    /// Frames read.
    pub frames: usize,
    /// Samples kept.
    pub samples: usize,
    /// Objects in them.
    pub objects: usize,
    /// Samples without an object.
    pub empty: usize,
    /// Attention maps predicted now (the rest came from the cache).
    pub predicted: usize,
}

/// Multiplies every value by `factor`, rounding and clipping to 0..255.
pub fn scale_brightness(px: &mut [u8], factor: f32) {
    if factor == 1.0 {
        return;
    }
    for v in px {
        *v = (*v as f32 * factor).round().clamp(0.0, 255.0) as u8;
    }
}

/// The attention model `opts` asks for, after checking the recording can give samples at all.
fn check<'a>(path: &Path, opts: &ReadOptions<'a>) -> Result<Option<&'a MapPredictor>, LearnError> {
    let unusable = |what: &str| LearnError::Unusable {
        path: path.display().to_string(),
        what: what.to_string(),
    };
    let topics = gazeflow_dataset::topics(&gazeflow_record::Recording::open(path)?)?;
    if topics.labels.is_none() {
        return Err(unusable(
            "no */labels topic: detection needs the simulator's boxes (`gazeflow sim record` writes camera/labels)",
        ));
    }
    match (opts.channel, opts.predictor) {
        (AttentionChannel::Predicted, None) => {
            Err(unusable("predicted attention needs an attention model"))
        }
        (AttentionChannel::Predicted, Some(p)) => Ok(Some(p)),
        _ => Ok(None),
    }
}

/// The cache a read's maps go to: the model's own for maps of frames as recorded, one per
/// brightness for perturbed frames (the maps differ, and each is as deterministic as the other).
fn cache_key(hash: &str, opts: &ReadOptions) -> String {
    if opts.brightness == 1.0 || opts.map_of_unperturbed {
        hash.to_owned()
    } else {
        format!("{hash}-brightness{}", opts.brightness)
    }
}

/// The attention channel of one (perturbed) frame.
fn attention_of(
    f: &mut gazeflow_dataset::FrameSample,
    channel: AttentionChannel,
    predictor: Option<&MapPredictor>,
    cache: Option<&mut MapCache>,
) -> Result<Option<Vec<u8>>, LearnError> {
    let size = [f.width, f.height];
    Ok(match (channel, predictor, cache) {
        (AttentionChannel::None, _, _) => None,
        (AttentionChannel::Recorded, _, _) => Some(std::mem::take(&mut f.attention)),
        (_, Some(p), Some(c)) => Some(
            c.get_or_predict(p, f.sequence, f.capture_ns, &f.rgb, size)?
                .to_vec(),
        ),
        (_, Some(p), None) => Some(p.predict(&f.rgb, f.width, f.height)?),
        _ => None,
    })
}

/// A frame, its map and its boxes as a detector sample fitted to `input`.
fn labelled(
    f: &gazeflow_dataset::FrameSample,
    map: Option<&[u8]>,
    input: [usize; 2],
) -> Result<Sample, LearnError> {
    let mut s = frame_sample(ImageView::packed(&f.rgb, (f.width, f.height), 3)?, map)?;
    s.objects = f
        .labels
        .iter()
        .map(|d| {
            let b = BBox {
                x0: d.x_px,
                y0: d.y_px,
                x1: d.x_px + d.width_px,
                y1: d.y_px + d.height_px,
            };
            (d.class_id as usize, b)
        })
        .collect();
    Ok(fit(&s, input))
}

/// The samples of `path` (see the module documentation); `on_frame` is called for every frame
/// read, for progress.
pub fn read_samples(
    path: &Path,
    opts: &ReadOptions,
    on_frame: &mut dyn FnMut(),
) -> Result<(Vec<Sample>, RecordingStats), LearnError> {
    let mut reader = Reader::new(path, opts)?;
    let mut index = 0usize;
    let every = opts.every.max(1);
    let heatmap = heatmap_for(opts.channel);
    reader.stats.frames = gazeflow_dataset::read_frames(path, heatmap, |f| {
        on_frame();
        if index.is_multiple_of(every) {
            reader.take(f);
        }
        index += 1;
    })?;
    reader.finish()
}

/// The frames of a recording that one in `every` keeps, decoded once: scoring reads the same
/// frames at every brightness, and decoding them again for each was a third of its time.
pub struct Decoded {
    path: PathBuf,
    /// Frames read, kept or not.
    frames: usize,
    /// Bytes of pixels and maps held.
    bytes: usize,
    every: usize,
    channel: AttentionChannel,
    kept: Vec<gazeflow_dataset::FrameSample>,
}

/// Decodes the frames of `path` that [`read_samples`] with `every` and `channel` would read,
/// or `None` once they take more than `limit_bytes` (a long recording is read again instead of
/// held); `on_frame` is called for every frame read, for progress.
pub fn decode(
    path: &Path,
    (every, channel): (usize, AttentionChannel),
    limit_bytes: usize,
    on_frame: &mut dyn FnMut(),
) -> Result<Option<Decoded>, LearnError> {
    let every = every.max(1);
    let (mut kept, mut index, mut bytes, mut over) = (Vec::new(), 0usize, 0usize, false);
    let frames = gazeflow_dataset::read_frames(path, heatmap_for(channel), |f| {
        on_frame();
        if index.is_multiple_of(every) && !over {
            bytes += f.rgb.len() + f.attention.len();
            over = bytes > limit_bytes;
            if over {
                kept = Vec::new();
            } else {
                kept.push(f);
            }
        }
        index += 1;
    })?;
    Ok((!over).then(|| Decoded {
        path: path.to_path_buf(),
        frames,
        bytes,
        every,
        channel,
        kept,
    }))
}

impl Decoded {
    /// Bytes of pixels and maps held.
    pub fn bytes(&self) -> usize {
        self.bytes
    }
}

/// What [`read_samples`] gives for the decoded recording, without reading it again: the same
/// samples and stats, bit for bit. `opts` must keep the frames and channel it was decoded with.
pub fn samples_of(
    decoded: &Decoded,
    opts: &ReadOptions,
) -> Result<(Vec<Sample>, RecordingStats), LearnError> {
    if opts.every.max(1) != decoded.every || opts.channel != decoded.channel {
        return Err(LearnError::Unusable {
            path: decoded.path.display().to_string(),
            what: "decoded for another frame step or attention channel".into(),
        });
    }
    let mut reader = Reader::new(&decoded.path, opts)?;
    reader.stats.frames = decoded.frames;
    for f in &decoded.kept {
        reader.take(f.clone());
    }
    reader.finish()
}

/// The aggregator's map is made only when it is the channel.
fn heatmap_for(channel: AttentionChannel) -> Option<HeatmapParams> {
    (channel == AttentionChannel::Recorded).then(HeatmapParams::default)
}

/// Turns the kept frames of one recording into samples, in order; the first failure stops it.
struct Reader<'a, 'o> {
    opts: &'o ReadOptions<'a>,
    predictor: Option<&'a MapPredictor>,
    cache: Option<MapCache>,
    stats: RecordingStats,
    samples: Vec<Sample>,
    failure: Option<LearnError>,
}

impl<'a, 'o> Reader<'a, 'o> {
    fn new(path: &Path, opts: &'o ReadOptions<'a>) -> Result<Self, LearnError> {
        let predictor = check(path, opts)?;
        Ok(Self {
            opts,
            predictor,
            cache: predictor.map(|p| MapCache::open(path, &cache_key(p.hash(), opts))),
            stats: RecordingStats {
                path: path.display().to_string(),
                ..RecordingStats::default()
            },
            samples: Vec::new(),
            failure: None,
        })
    }

    fn take(&mut self, mut f: gazeflow_dataset::FrameSample) {
        if self.failure.is_some() {
            return;
        }
        let opts = self.opts;
        let map = if opts.map_of_unperturbed {
            let map = attention_of(&mut f, opts.channel, self.predictor, self.cache.as_mut());
            scale_brightness(&mut f.rgb, opts.brightness);
            map
        } else {
            scale_brightness(&mut f.rgb, opts.brightness);
            attention_of(&mut f, opts.channel, self.predictor, self.cache.as_mut())
        };
        match map.and_then(|map| labelled(&f, map.as_deref(), opts.input)) {
            Ok(s) => {
                self.stats.objects += s.objects.len();
                self.stats.empty += usize::from(s.objects.is_empty());
                self.samples.push(s);
            }
            Err(e) => self.failure = Some(e),
        }
    }

    fn finish(mut self) -> Result<(Vec<Sample>, RecordingStats), LearnError> {
        if let Some(e) = self.failure {
            return Err(e);
        }
        if let Some(c) = self.cache.as_mut() {
            self.stats.predicted = c.added();
            c.save()?;
        } else if self.predictor.is_some() {
            self.stats.predicted = self.samples.len();
        }
        self.stats.samples = self.samples.len();
        Ok((self.samples, self.stats))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brightness_scales_and_clips() {
        let mut px = [0u8, 100, 200, 255];
        scale_brightness(&mut px, 1.85);
        assert_eq!(px, [0, 185, 255, 255]);
        let mut px = [0u8, 100, 201, 255];
        scale_brightness(&mut px, 0.75);
        assert_eq!(px, [0, 75, 151, 191]);
    }

    #[test]
    fn attention_channels_parse_and_say_their_width() {
        for c in [
            AttentionChannel::Predicted,
            AttentionChannel::Recorded,
            AttentionChannel::None,
        ] {
            assert_eq!(c.name().parse::<AttentionChannel>(), Ok(c));
        }
        assert_eq!(AttentionChannel::None.channels(), 3);
        assert_eq!(AttentionChannel::Predicted.channels(), 4);
        assert!("gaze".parse::<AttentionChannel>().is_err());
    }
}
