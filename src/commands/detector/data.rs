//! The detector's training and held-out samples: recordings read through `gazeflow-learn`
//! with a progress spinner, split by recording (`--val`, or the last training recording).

use crate::cli::TrainDetectorArgs;
use anyhow::{bail, Context, Result};
use gazeflow_detect::augment::Sample;
use gazeflow_learn::attention_maps::{AttentionChannel, MapPredictor};
use gazeflow_learn::detection::{read_samples, ReadOptions, RecordingStats};
use std::path::PathBuf;

/// Samples of a run.
pub struct Sets {
    /// Training samples (fitted to the input, unpadded).
    pub train: Vec<Sample>,
    /// Held-out samples.
    pub val: Vec<Sample>,
    /// The attention model's hash, for predicted maps.
    pub predictor_hash: Option<String>,
    /// What each training recording gave.
    pub train_stats: Vec<RecordingStats>,
    /// What each held-out recording gave.
    pub val_stats: Vec<RecordingStats>,
}

/// The attention model for `channel`, if it needs one.
pub fn predictor(
    channel: AttentionChannel,
    model: &std::path::Path,
    device: &gazeflow_nn::Device,
) -> Result<Option<MapPredictor>> {
    if channel != AttentionChannel::Predicted {
        return Ok(None);
    }
    let p = MapPredictor::load(model, device).with_context(|| {
        format!(
            "--attention predicted needs an attention model (--attention-model {})",
            model.display()
        )
    })?;
    Ok(Some(p))
}

/// Reads `paths` with `opts`, showing progress; every recording's share.
pub fn read_all(
    paths: &[PathBuf],
    opts: &ReadOptions,
) -> Result<(Vec<Sample>, Vec<RecordingStats>)> {
    crate::commands::recordings::read_each(
        paths,
        "detection data",
        |path, tick| Ok(read_samples(path, opts, tick)?),
        |path, st: &RecordingStats| {
            (st.predicted > 0).then(|| {
                format!(
                    "{}: {} attention maps predicted and cached",
                    path.display(),
                    st.predicted
                )
            })
        },
    )
}

/// The run's samples at `input` (`[width, height]`).
pub fn load_sets(
    args: &TrainDetectorArgs,
    channel: AttentionChannel,
    input: [usize; 2],
    device: &gazeflow_nn::Device,
) -> Result<Sets> {
    let (train_paths, val_paths) =
        crate::commands::recordings::split(&args.train.recordings, &args.train.val)?;
    let p = predictor(channel, &args.attention_model, device)?;
    let opts = ReadOptions {
        every: args.train.every,
        channel,
        predictor: p.as_ref(),
        brightness: 1.0,
        input,
        map_of_unperturbed: false,
    };
    let (train, train_stats) = read_all(&train_paths, &opts)?;
    let (val, val_stats) = read_all(&val_paths, &opts)?;
    if train.is_empty() || val.is_empty() {
        bail!(
            "{} training and {} held-out samples: give more recordings or a smaller --every",
            train.len(),
            val.len()
        );
    }
    Ok(Sets {
        train,
        val,
        predictor_hash: p.map(|p| p.hash().to_string()),
        train_stats,
        val_stats,
    })
}
