//! The detector's training and held-out samples: recordings read through `gazeflow-learn`
//! with a progress spinner, split by recording (`--val`, or the last training recording).

use crate::cli::TrainDetectorArgs;
use anyhow::{bail, Context, Result};
use gazeflow_detect::augment::Sample;
use gazeflow_learn::attention_maps::{AttentionChannel, MapPredictor};
use gazeflow_learn::detection::{
    decode, read_samples, samples_of, Decoded, ReadOptions, RecordingStats,
};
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

/// The frames of `paths` that `every` keeps, decoded once for reading at several brightness
/// factors, or `None` when they would hold more than `limit_bytes` (then each factor reads the
/// recordings again, as [`read_all`]).
pub fn decode_all(
    paths: &[PathBuf],
    every: usize,
    channel: AttentionChannel,
    limit_bytes: usize,
) -> Result<Option<Vec<Decoded>>> {
    let mut all = Vec::new();
    let mut left = limit_bytes;
    for path in paths {
        tracing::info!("decoding the frames of {} once", path.display());
        let d = decode(path, (every, channel), left, &mut || {})
            .with_context(|| format!("cannot read detection data from {}", path.display()))?;
        let Some(d) = d else { return Ok(None) };
        left = left.saturating_sub(d.bytes());
        all.push(d);
    }
    Ok(Some(all))
}

/// [`read_all`] of decoded recordings: the same samples and stats, without reading them again.
pub fn samples_all(
    decoded: &[Decoded],
    opts: &ReadOptions,
) -> Result<(Vec<Sample>, Vec<RecordingStats>)> {
    let (mut samples, mut stats) = (Vec::new(), Vec::new());
    for d in decoded {
        let (s, st) = samples_of(d, opts).context("cannot make detection samples")?;
        if st.predicted > 0 {
            tracing::info!(
                "{}: {} attention maps predicted and cached",
                st.path,
                st.predicted
            );
        }
        samples.extend(s);
        stats.push(st);
    }
    Ok((samples, stats))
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
