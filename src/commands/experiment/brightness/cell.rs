//! One cell: one arm, one seed, one regime, trained (or its training finished) and scored on
//! the test drives at every brightness.

use super::scale::{Regime, Variant, BRIGHTNESS};
use super::Plan;
use crate::cli::{TrainArgs, TrainDetectorArgs};
use crate::commands::detector::eval::{evaluate, Evaluation, Scored};
use anyhow::Result;
use gazeflow_learn::attention_maps::AttentionChannel;
use gazeflow_learn::detector_report::Report;
use serde::{Deserialize, Serialize};

/// One trained and evaluated model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Cell {
    /// The variant's id.
    pub variant: String,
    /// Its training seed.
    pub seed: u64,
    /// The scale it ran at.
    pub scale: String,
    /// The training regime (`paper` for cells made before there were two).
    #[serde(default = "paper")]
    pub regime: String,
    /// Epochs it trained.
    #[serde(default)]
    pub epochs: Option<usize>,
    /// mAP@.5:.95 of its last epoch on the validation drives (not the test drives).
    #[serde(default)]
    pub val_map50_95: Option<f64>,
    /// The attention model of predicted maps.
    pub attention_model: Option<String>,
    /// Its hash (`gazeflow_learn::attention_maps::model_hash`): a cell made with another
    /// attention model than the current one is set aside and run again.
    #[serde(default)]
    pub attention_hash: Option<String>,
    /// Seconds it took (training and evaluation).
    pub seconds: f64,
    /// Its score at each brightness.
    pub scores: Vec<Scored>,
    /// For predicted maps: the score at each brightness with the map predicted from the frame
    /// as recorded (the detector's input darkened or brightened, its attention input not).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub scores_unperturbed_map: Vec<Scored>,
}

fn paper() -> String {
    Regime::Paper.name().into()
}

/// The arm's training command for `seed` in `regime`, resuming its run folder.
pub fn train_args(
    plan: &Plan,
    regime: Regime,
    variant: &Variant,
    seed: u64,
    epochs: usize,
) -> TrainDetectorArgs {
    let predicted = variant.attention == AttentionChannel::Predicted;
    let name = format!("{}-seed{seed}", variant.id);
    let name = match regime {
        Regime::Paper => name,
        Regime::Ood => format!("ood-{name}"),
    };
    // A run with predicted maps resumes only with the same attention model's maps.
    let run = plan.out.join("runs").join(if predicted {
        format!("{name}-attention-{}", plan.attention_hash)
    } else {
        name
    });
    let drives = plan.drives(regime);
    TrainDetectorArgs {
        train: TrainArgs {
            recordings: drives.train.clone(),
            val: drives.val.clone(),
            every: plan.scale.every,
            epochs,
            batch: plan.scale.batch,
            seed,
            backend: plan.args.backend,
            resume: gazeflow_learn::run::RunFolder::new(&run).can_resume(),
            stop_after: None,
            out: run,
        },
        preset: plan.scale.preset,
        attention: variant.attention,
        attention_model: plan.args.attention_model.clone(),
        no_mosaic: !variant.mosaic,
        hsv_value: regime.hsv_value(),
        lr: 1e-2,
        weight_decay: 5e-4,
        warmup_epochs: plan.scale.warmup_epochs,
    }
}

/// Trains (or finishes training) one cell's model and scores it at every brightness.
pub fn run(
    plan: &Plan,
    regime: Regime,
    variant: &Variant,
    seed: u64,
    epochs: usize,
) -> Result<Cell> {
    let started = std::time::Instant::now();
    let t = train_args(plan, regime, variant, seed, epochs);
    crate::commands::detector::train::main(&t)?;
    let val_map50_95 =
        Report::load(&t.train.out).and_then(|r| r.epochs.last().map(|e| e.val.map50_95));
    // The last epoch's averaged weights: choosing an epoch on the test drives would tune the
    // model to the very frames it is scored on.
    let model = gazeflow_learn::run::RunFolder::new(&t.train.out).last();
    let predicted = variant.attention == AttentionChannel::Predicted;
    let score = |map_of_unperturbed: bool| -> Result<Vec<Scored>> {
        let e = Evaluation {
            model: &model,
            data: &plan.drives(regime).test,
            brightness: &BRIGHTNESS,
            // The arm's own channel: a 4-channel checkpoint alone would be read as predicted.
            attention: Some(variant.attention),
            attention_model: &plan.args.attention_model,
            every: plan.scale.test_every,
            backend: plan.args.backend.name(),
            map_of_unperturbed,
        };
        let tag = if map_of_unperturbed {
            " (map of the frame as recorded)"
        } else {
            ""
        };
        evaluate(&e, |s| {
            tracing::info!(
                "   brightness {:>4.0}%{tag}: mAP@.5:.95 {:.3}, mAP@.5 {:.3}",
                s.brightness * 100.0,
                s.map.map50_95,
                s.map.map50
            )
        })
    };
    let scores = score(false)?;
    let scores_unperturbed_map = if predicted { score(true)? } else { Vec::new() };
    Ok(Cell {
        variant: variant.id.into(),
        seed,
        scale: plan.scale.name.into(),
        regime: regime.name().into(),
        epochs: Some(epochs),
        val_map50_95,
        attention_model: predicted.then(|| plan.args.attention_model.display().to_string()),
        attention_hash: predicted.then(|| plan.attention_hash.to_string()),
        seconds: started.elapsed().as_secs_f64(),
        scores,
        scores_unperturbed_map,
    })
}
