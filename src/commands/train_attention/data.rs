//! Recordings to training and validation examples for the attention model: frames and the
//! aggregator's targets from `gazeflow-dataset`, cropped and scaled to the model's input, and
//! split by recording (`--val`) or by time within each recording, never by random frames of
//! one drive (neighbouring frames are near copies, so a random split would leak).

use anyhow::{Context, Result};
use gazeflow_attention::config::Plan;
use gazeflow_attention::input::{crop_scale_u8, point_to_scaled};
use gazeflow_attention::train::Example;
use gazeflow_heatmap::HeatmapParams;
use gazeflow_msg::ImageView;
use std::path::{Path, PathBuf};

/// Frames dropped between the training and validation part of a recording split by time.
const GUARD_NS: u64 = 1_000_000_000;

/// A held-out example with the map recorded one frame before it (the "previous map" baseline).
pub struct Held {
    /// The example.
    pub example: Example,
    /// The target of the frame before, scaled like the example's (`None` for a first frame).
    pub previous: Option<Vec<u8>>,
}

/// The examples of a run.
pub struct DataSet {
    /// Training examples.
    pub train: Vec<Example>,
    /// Held-out examples.
    pub val: Vec<Held>,
    /// How each recording was used, for the report.
    pub sources: Vec<Source>,
}

/// One recording's share, for the report.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Source {
    /// The file.
    pub path: String,
    /// Frames read.
    pub frames: usize,
    /// Examples kept for training.
    pub train: usize,
    /// Examples kept for validation.
    pub val: usize,
}

/// How to cut recordings into examples.
pub struct Split<'a> {
    /// Recordings to train on.
    pub train: &'a [PathBuf],
    /// Held-out recordings; when empty, `val_fraction` of each training recording's time.
    pub val: &'a [PathBuf],
    /// The last part of each recording held out when no `val` recordings are given.
    pub val_fraction: f64,
    /// One frame in `every` becomes an example.
    pub every: usize,
}

struct Kept {
    capture_ns: u64,
    example: Example,
    previous: Option<Vec<u8>>,
}

/// Every `every`-th frame of `path` as an example at `plan.scaled` (frames of another size are
/// skipped with a count).
fn read(
    path: &Path,
    plan_for: &dyn Fn(usize, usize) -> Plan,
    every: usize,
    on_frame: &mut dyn FnMut(),
) -> Result<(usize, Vec<Kept>)> {
    let mut kept = Vec::new();
    let mut previous: Option<Vec<u8>> = None;
    let mut index = 0usize;
    let frames = gazeflow_dataset::for_each_frame(path, HeatmapParams::default(), |s| {
        on_frame();
        let plan = plan_for(s.width, s.height);
        let size = (s.width, s.height);
        let view = |px, channels| ImageView::packed(px, size, channels).ok();
        let this = view(&s.attention, 1).and_then(|v| crop_scale_u8(&v, &plan));
        if index.is_multiple_of(every.max(1)) {
            let rgb = view(&s.rgb, 3).and_then(|v| crop_scale_u8(&v, &plan));
            if let (Some(rgb), Some(target)) = (rgb, this.clone()) {
                let fixations = s
                    .gaze
                    .iter()
                    .filter_map(|&(x, y)| point_to_scaled(x, y, &plan))
                    .collect();
                kept.push(Kept {
                    capture_ns: s.capture_ns,
                    example: Example {
                        rgb,
                        target,
                        fixations,
                    },
                    previous: previous.clone(),
                });
            }
        }
        previous = this;
        index += 1;
    })
    .with_context(|| format!("cannot read training data from {}", path.display()))?;
    Ok((frames, kept))
}

/// Reads the recordings of `split` into examples for a model whose input plan is `plan_for`.
pub fn load(
    split: &Split,
    plan_for: &dyn Fn(usize, usize) -> Plan,
    on_frame: &mut dyn FnMut(),
) -> Result<DataSet> {
    let mut set = DataSet {
        train: Vec::new(),
        val: Vec::new(),
        sources: Vec::new(),
    };
    let held = |k: Kept| Held {
        example: k.example,
        previous: k.previous,
    };
    for path in split.train {
        let (frames, kept) = read(path, plan_for, split.every, on_frame)?;
        let (mut n_train, mut n_val) = (0, 0);
        if split.val.is_empty() {
            let (t0, t1) = match (kept.first(), kept.last()) {
                (Some(a), Some(b)) => (a.capture_ns, b.capture_ns),
                _ => (0, 0),
            };
            let boundary = t0 + ((t1 - t0) as f64 * (1.0 - split.val_fraction)) as u64;
            for k in kept {
                if k.capture_ns >= boundary {
                    n_val += 1;
                    set.val.push(held(k));
                } else if k.capture_ns + GUARD_NS < boundary {
                    n_train += 1;
                    set.train.push(k.example);
                }
            }
        } else {
            n_train = kept.len();
            set.train.extend(kept.into_iter().map(|k| k.example));
        }
        set.sources.push(Source {
            path: path.display().to_string(),
            frames,
            train: n_train,
            val: n_val,
        });
    }
    for path in split.val {
        let (frames, kept) = read(path, plan_for, split.every, on_frame)?;
        set.sources.push(Source {
            path: path.display().to_string(),
            frames,
            train: 0,
            val: kept.len(),
        });
        set.val.extend(kept.into_iter().map(held));
    }
    Ok(set)
}
