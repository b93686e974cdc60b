//! The policy's training and held-out examples: recordings read through `gazeflow-learn`,
//! split by recording, the training set cut to its budget.

use anyhow::{bail, Context, Result};
use gazeflow_learn::attention_maps::MapPredictor;
use gazeflow_learn::policy_data::{read_examples, PolicyReadOptions, PolicyRecordingStats};
use gazeflow_policy::config::{MarkSource, PolicyConfig};
use gazeflow_policy::examples::{budget_subset, Example};
use std::path::{Path, PathBuf};

/// Examples of a run.
pub struct Sets {
    /// Training examples (the budget's subset).
    pub train: Vec<Example>,
    /// Training examples before the budget cut.
    pub available: usize,
    /// Held-out examples.
    pub val: Vec<Example>,
    /// The attention model's hash, for predicted marks.
    pub predictor_hash: Option<String>,
    /// What each training recording gave.
    pub train_stats: Vec<PolicyRecordingStats>,
    /// What each held-out recording gave.
    pub val_stats: Vec<PolicyRecordingStats>,
}

/// What to read.
pub struct Source<'a> {
    /// Training recordings.
    pub recordings: &'a [PathBuf],
    /// Held-out recordings (or none: the last training recording).
    pub val: &'a [PathBuf],
    /// One frame in this many.
    pub every: usize,
    /// The attention model for predicted marks.
    pub attention_model: &'a Path,
    /// Fraction of the training examples.
    pub budget: f64,
    /// Seed of the budget's subset.
    pub seed: u64,
}

/// Reads `paths` for `cfg`.
pub fn read_all(
    paths: &[PathBuf],
    cfg: &PolicyConfig,
    every: usize,
    predictor: Option<&MapPredictor>,
) -> Result<(Vec<Example>, Vec<PolicyRecordingStats>)> {
    let opts = PolicyReadOptions {
        every,
        cfg,
        predictor,
    };
    crate::commands::recordings::read_each(
        paths,
        "policy examples",
        |path, tick| Ok(read_examples(path, &opts, tick)?),
        |path, st: &PolicyRecordingStats| {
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

/// The attention model, when the marks are predicted.
pub fn predictor(
    cfg: &PolicyConfig,
    model: &Path,
    device: &gazeflow_nn::Device,
) -> Result<Option<MapPredictor>> {
    if cfg.marks != MarkSource::Predicted {
        return Ok(None);
    }
    let p = MapPredictor::load(model, device).with_context(|| {
        format!(
            "--marks predicted needs an attention model (--attention-model {})",
            model.display()
        )
    })?;
    Ok(Some(p))
}

/// The run's examples.
pub fn load_sets(src: &Source, cfg: &PolicyConfig, device: &gazeflow_nn::Device) -> Result<Sets> {
    if !(src.budget > 0.0 && src.budget <= 1.0) {
        bail!("--budget must be in (0, 1] (got {})", src.budget);
    }
    let (train_paths, val_paths) = crate::commands::recordings::split(src.recordings, src.val)?;
    let p = predictor(cfg, src.attention_model, device)?;
    let (all, train_stats) = read_all(&train_paths, cfg, src.every, p.as_ref())?;
    let (val, val_stats) = read_all(&val_paths, cfg, src.every, p.as_ref())?;
    if all.is_empty() || val.is_empty() {
        bail!(
            "{} training and {} held-out examples: give recordings with the expert's commands or a smaller --every",
            all.len(),
            val.len()
        );
    }
    let available = all.len();
    let keep = budget_subset(available, src.budget, src.seed);
    let mut all: Vec<Option<Example>> = all.into_iter().map(Some).collect();
    let train = keep.iter().filter_map(|&i| all[i].take()).collect();
    Ok(Sets {
        train,
        available,
        val,
        predictor_hash: p.map(|p| p.hash().to_string()),
        train_stats,
        val_stats,
    })
}

/// Speed statistics of the training examples (mean, standard deviation; at least 0.1 m/s),
/// the output scaling a new run starts from.
pub fn speed_stats(train: &[Example]) -> (f32, f32) {
    let n = train.len().max(1) as f64;
    let mean = train.iter().map(|e| e.speed as f64).sum::<f64>() / n;
    let var = train
        .iter()
        .map(|e| (e.speed as f64 - mean).powi(2))
        .sum::<f64>()
        / n;
    (mean as f32, (var.sqrt() as f32).max(0.1))
}
