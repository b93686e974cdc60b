//! `gazeflow eval detector`: COCO mAP of a checkpoint on recordings, per brightness factor.
//! With predicted attention the attention model sees the perturbed frame, as it would on the
//! car.

use super::data::{decode_all, predictor, read_all, samples_all};
use crate::cli::EvalDetectorArgs;
use anyhow::{bail, Context, Result};
use gazeflow_detect::checkpoint;
use gazeflow_detect::map::MeanAp;
use gazeflow_learn::attention_maps::AttentionChannel;
use gazeflow_learn::detection::ReadOptions;
use gazeflow_learn::detector_report::table;
use gazeflow_learn::detector_run::score;
use std::path::{Path, PathBuf};

/// The score of one brightness.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Scored {
    /// The factor.
    pub brightness: f32,
    /// The attention channel used.
    pub attention: String,
    /// Frames evaluated.
    pub frames: usize,
    /// Objects in them.
    pub objects: usize,
    /// COCO mAP.
    #[serde(flatten)]
    pub map: MeanAp,
}

/// What to evaluate, and on what.
pub struct Evaluation<'a> {
    /// The checkpoint.
    pub model: &'a Path,
    /// Recordings with boxes.
    pub data: &'a [PathBuf],
    /// Brightness factors.
    pub brightness: &'a [f32],
    /// The attention channel (default: predicted for 4 channels, none for 3).
    pub attention: Option<AttentionChannel>,
    /// The attention model for predicted maps.
    pub attention_model: &'a Path,
    /// One frame in this many.
    pub every: usize,
    /// Device name.
    pub backend: &'a str,
    /// Predicted maps from the frames as recorded, not from the brightened or darkened ones.
    pub map_of_unperturbed: bool,
}

/// The most memory the decoded frames of one evaluation may hold (4 GiB: the brightness
/// experiment's 1,200 test frames at 848x480 hold 1.5 GB); beyond it each factor reads again.
const DECODED_LIMIT_BYTES: usize = 4 << 30;

/// Scores the checkpoint at each brightness; `each` gets every score as it is made.
pub fn evaluate(e: &Evaluation, mut each: impl FnMut(&Scored)) -> Result<Vec<Scored>> {
    if e.every == 0 {
        bail!("--every must be at least 1");
    }
    if let Some(b) = e.brightness.iter().find(|b| !(b.is_finite() && **b > 0.0)) {
        bail!("--brightness factors must be positive (got {b})");
    }
    let device = gazeflow_nn::backend::device(e.backend)?;
    let (model, cfg) = checkpoint::load(e.model, &device)
        .with_context(|| format!("--model {}", e.model.display()))?;
    let channel = match (e.attention, cfg.in_channels) {
        (None, 4) => AttentionChannel::Predicted,
        (None, _) => AttentionChannel::None,
        (Some(a), _) => a,
    };
    if channel.channels() != cfg.in_channels {
        bail!(
            "the model takes {} channels; --attention {} gives {}",
            cfg.in_channels,
            channel.name(),
            channel.channels()
        );
    }
    let p = predictor(channel, e.attention_model, &device)?;
    // Several factors read the same frames: decoded once (bit for bit what each read gives).
    let decoded = if e.brightness.len() > 1 {
        decode_all(e.data, e.every, channel, DECODED_LIMIT_BYTES)?
    } else {
        None
    };
    let mut all = Vec::new();
    for &brightness in e.brightness {
        let opts = ReadOptions {
            every: e.every,
            channel,
            predictor: p.as_ref(),
            brightness,
            input: cfg.input,
            map_of_unperturbed: e.map_of_unperturbed,
        };
        let (samples, stats) = match &decoded {
            Some(d) => samples_all(d, &opts)?,
            None => read_all(e.data, &opts)?,
        };
        if samples.is_empty() {
            bail!("no frames in the recordings");
        }
        let scored = Scored {
            brightness,
            attention: channel.name().into(),
            frames: samples.len(),
            objects: stats.iter().map(|s| s.objects).sum(),
            map: score(&model, &cfg, &samples, 8, &device)?,
        };
        each(&scored);
        all.push(scored);
    }
    Ok(all)
}

/// Runs the command; exit code 0.
pub fn main(args: &EvalDetectorArgs) -> Result<i32> {
    let attention_model = args
        .attention_model
        .clone()
        .unwrap_or_else(|| PathBuf::from("models/attention-small.bpk"));
    let e = Evaluation {
        model: &args.model,
        data: &args.data,
        brightness: &args.brightness,
        attention: args.attention,
        attention_model: &attention_model,
        every: args.every,
        backend: args.backend.name(),
        map_of_unperturbed: false,
    };
    evaluate(&e, |s| {
        if args.json {
            println!("{}", serde_json::to_string(s).unwrap_or_default());
        } else {
            println!(
                "brightness {:.0}%  ({} frames, {} objects, attention {})\n{}\n",
                s.brightness * 100.0,
                s.frames,
                s.objects,
                s.attention,
                table(&s.map)
            );
        }
    })?;
    Ok(0)
}
