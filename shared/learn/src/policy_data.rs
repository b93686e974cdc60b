//! Recorded drives as the policy's examples: one frame in `every` that has the expert's command,
//! scaled to the policy's input, with the attention points its marks are drawn from: the
//! recorded ones (the gaze projector's points of that frame, or the simulator's exact gaze when
//! the recording has no projector output), the peaks of the attention model's map (cached
//! beside the recording, as for the detector), or none.

use crate::attention_maps::{MapCache, MapPredictor};
use crate::LearnError;
use gazeflow_msg::ImageView;
use gazeflow_policy::config::{MarkSource, PolicyConfig};
use gazeflow_policy::examples::Example;
use gazeflow_policy::input::predicted_points;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How to read a recording.
#[derive(Clone, Copy)]
pub struct PolicyReadOptions<'a> {
    /// One frame in this many becomes an example.
    pub every: usize,
    /// The policy the examples are for (input size, marks).
    pub cfg: &'a PolicyConfig,
    /// The attention model, for [`MarkSource::Predicted`].
    pub predictor: Option<&'a MapPredictor>,
}

/// What one recording gave.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PolicyRecordingStats {
    /// The file.
    pub path: String,
    /// Frames read.
    pub frames: usize,
    /// Examples kept.
    pub examples: usize,
    /// Attention points in them.
    pub points: usize,
    /// Frames skipped because no command came with them.
    pub without_command: usize,
    /// Attention maps predicted now (the rest came from the cache).
    pub predicted: usize,
}

/// The examples of `path`; `on_frame` is called for every frame read, for progress.
pub fn read_examples(
    path: &Path,
    opts: &PolicyReadOptions,
    on_frame: &mut dyn FnMut(),
) -> Result<(Vec<Example>, PolicyRecordingStats), LearnError> {
    let shown = path.display().to_string();
    let unusable = |what: &str| LearnError::Unusable {
        path: shown.clone(),
        what: what.into(),
    };
    let topics = gazeflow_dataset::topics(&gazeflow_record::Recording::open(path)?)?;
    if topics.expert.is_none() {
        return Err(unusable(
            "no */expert topic: imitation needs the driver's commands (`gazeflow sim record` writes camera/expert)",
        ));
    }
    let marks = opts.cfg.marks;
    if marks == MarkSource::Recorded && topics.gaze.is_none() {
        return Err(unusable("recorded marks need */points or */gaze_truth"));
    }
    let predictor = match (marks, opts.predictor) {
        (MarkSource::Predicted, None) => {
            return Err(unusable("predicted marks need an attention model"))
        }
        (MarkSource::Predicted, Some(p)) => Some(p),
        _ => None,
    };
    let mut cache = predictor.map(|p| MapCache::open(path, p.hash()));
    let mut stats = PolicyRecordingStats {
        path: shown.clone(),
        ..PolicyRecordingStats::default()
    };
    let mut examples = Vec::new();
    let mut failure: Option<LearnError> = None;
    let mut index = 0usize;
    let every = opts.every.max(1);
    stats.frames = gazeflow_dataset::read_frames(path, None, |f| {
        on_frame();
        let keep = index.is_multiple_of(every) && failure.is_none();
        index += 1;
        if !keep {
            return;
        }
        let Some(cmd) = f.command else {
            stats.without_command += 1;
            return;
        };
        let size = (f.width, f.height);
        let points = match (marks, predictor, cache.as_mut()) {
            (MarkSource::Recorded, _, _) => f.gaze.clone(),
            (MarkSource::Predicted, Some(p), Some(c)) => {
                match c.get_or_predict(p, f.sequence, f.capture_ns, &f.rgb, [f.width, f.height]) {
                    Ok(map) => predicted_points(map, size),
                    Err(e) => {
                        failure = Some(e);
                        return;
                    }
                }
            }
            _ => Vec::new(),
        };
        let cmd = (cmd.steering_rad, cmd.speed_mps);
        let example = ImageView::packed(&f.rgb, size, 3)
            .map_err(|e| e.to_string())
            .and_then(|v| {
                Example::from_frame(v, &points, cmd, opts.cfg).map_err(|e| e.to_string())
            });
        match example {
            Ok(ex) => {
                stats.points += ex.points.len();
                examples.push(ex);
            }
            Err(e) => failure = Some(unusable(&e)),
        }
    })?;
    if let Some(e) = failure {
        return Err(e);
    }
    if let Some(c) = cache.as_mut() {
        stats.predicted = c.added();
        c.save()?;
    }
    stats.examples = examples.len();
    Ok((examples, stats))
}
