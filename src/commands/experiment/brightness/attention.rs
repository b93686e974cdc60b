//! Does the attention model's map move with the brightness? Once per regime and attention
//! model: on the test drives, the map predicted from each brightened or darkened frame against
//! the heatmap aggregator's map of the driver's recorded gaze (CC), at the gaze's fixations
//! (NSS), and against the map of the same frame as recorded (CC to the unperturbed map: 1
//! means the map did not move). Means per drive, then over the drives with a 95 % interval.

use super::scale::{Regime, BRIGHTNESS};
use super::Plan;
use crate::commands::attention_eval::{score_drive, Sums};
use anyhow::{Context, Result};
use gazeflow_learn::attention_maps::MapPredictor;
use gazeflow_stats::Summary;
use serde::{Deserialize, Serialize};

/// The model's maps at one brightness.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AttentionRow {
    /// The factor.
    pub brightness: f32,
    /// CC with the recorded gaze's map (over the drives' means).
    pub cc: Summary,
    /// NSS at the recorded fixations.
    pub nss: Summary,
    /// CC with the map of the same frame as recorded.
    pub cc_to_unperturbed: Summary,
}

/// One regime's attention scores.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AttentionScores {
    /// The regime whose test drives these are.
    pub regime: String,
    /// The attention model's hash.
    pub attention_hash: String,
    /// Frames scored (over every drive).
    pub frames: usize,
    /// One row per brightness.
    pub rows: Vec<AttentionRow>,
}

/// The scores of `regime`'s test drives, from `attention-REGIME.json` when it was made with
/// the current attention model, else computed and written there.
pub fn scores(plan: &Plan, regime: Regime) -> Result<AttentionScores> {
    let file = plan.out.join(format!("attention-{}.json", regime.name()));
    if let Ok(text) = std::fs::read_to_string(&file) {
        let s: AttentionScores = serde_json::from_str(&text)
            .with_context(|| format!("{}: not attention scores", file.display()))?;
        if s.attention_hash == plan.attention_hash {
            return Ok(s);
        }
    }
    tracing::info!(
        "== the attention model's maps at each brightness ({} regime)",
        regime.name()
    );
    let device = gazeflow_nn::backend::device(plan.args.backend.name())?;
    let predictor = MapPredictor::load(&plan.args.attention_model, &device)?;
    let mut per_drive = Vec::new();
    for path in &plan.drives(regime).test {
        per_drive.push(score_drive(
            path,
            plan.scale.test_every,
            &predictor,
            &BRIGHTNESS,
        )?);
    }
    let mean_of = |i: usize, f: &dyn Fn(&Sums) -> Option<f64>| {
        let v: Vec<f64> = per_drive.iter().filter_map(|d| f(&d[i])).collect();
        Summary::of(&v).context("no frame with a recorded map in the test drives")
    };
    let mut rows = Vec::new();
    for (i, &brightness) in BRIGHTNESS.iter().enumerate() {
        let per = |x: f64, n: usize| (n > 0).then(|| x / n as f64);
        rows.push(AttentionRow {
            brightness,
            cc: mean_of(i, &|s| per(s.cc, s.frames))?,
            nss: mean_of(i, &|s| per(s.nss, s.nss_frames))?,
            cc_to_unperturbed: mean_of(i, &|s| per(s.moved, s.frames))?,
        });
    }
    let s = AttentionScores {
        regime: regime.name().into(),
        attention_hash: plan.attention_hash.to_string(),
        frames: per_drive.iter().map(|d| d[0].frames).sum(),
        rows,
    };
    super::super::write_json(&file, &s)?;
    Ok(s)
}
