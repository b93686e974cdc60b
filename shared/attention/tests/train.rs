//! The training loop on a tiny problem: a few epochs fit a fixed target better than the start,
//! the schedule warms up and decays, and validation reports the four metrics.

use burn::tensor::Device;
use gazeflow_attention::config::{Depth, InputGeometry, ModelConfig};
use gazeflow_attention::train::{learning_rate, train, validate, Augment, Example, TrainParams};
use gazeflow_attention::AttentionModel;
use gazeflow_nn::augment::Hsv;

fn tiny() -> ModelConfig {
    ModelConfig {
        depth: Depth::ResNet18,
        width: 8,
        decoder: [32, 16, 8, 8, 8],
        scse: true,
        input: InputGeometry {
            crop_top: 0.0,
            scale: 1.0,
            multiple: 32,
        },
        prior: None,
    }
}

fn examples(n: usize) -> Vec<Example> {
    (0..n)
        .map(|k| {
            let (w, h) = (64usize, 64usize);
            let cx = 16 + (k * 9) % 32;
            let rgb = (0..w * h * 3)
                .map(|i| {
                    let p = i / 3;
                    let (x, y) = (p % w, p / w);
                    // A bright square where the target blob is, texture elsewhere.
                    if x.abs_diff(cx) < 6 && y.abs_diff(32) < 6 {
                        250
                    } else {
                        ((x * 7 + y * 3) % 64) as u8
                    }
                })
                .collect();
            let target = (0..w * h)
                .map(|p| {
                    let (x, y) = ((p % w) as f32, (p / w) as f32);
                    let r2 = (x - cx as f32).powi(2) + (y - 32.0).powi(2);
                    (255.0 * (-r2 / 50.0).exp()) as u8
                })
                .collect();
            Example {
                rgb,
                target,
                fixations: vec![(cx, 32)],
            }
        })
        .collect()
}

#[test]
fn a_few_epochs_fit_better_than_the_start() {
    let d = Device::flex();
    // Fixed initial weights: the same fit on every run (unseeded, about one run in five fell
    // short of the margin below).
    d.seed(5);
    let cfg = tiny();
    let plan = cfg.input.plan(64, 64);
    let data = examples(8);
    // No augmentation: this checks that the recipe fits a fixed set, and 8 steps on 8
    // randomly flipped and jittered examples would make it a question of the random stream.
    let params = TrainParams {
        epochs: 4,
        batch: 4,
        lr: 3e-3,
        warmup_steps: 1,
        augment: Augment {
            flip: 0.0,
            hsv: Hsv {
                h: 0.0,
                s: 0.0,
                v: 0.0,
            },
        },
        ..TrainParams::default()
    };
    let model = AttentionModel::new(&cfg, &d);
    let before = validate(&model, &data, &plan, &params, &d);
    let mut reports = Vec::new();
    let mut steps = 0;
    let trained = train(
        model,
        &plan,
        &data,
        &data,
        &params,
        &d,
        |_, total, loss| {
            steps += 1;
            assert_eq!(total, 8);
            assert!(loss.is_finite());
        },
        |_, r| {
            reports.push(*r);
            true
        },
    );
    assert_eq!(steps, 8);
    assert_eq!(reports.len(), 4);
    let after = validate(&trained, &data, &plan, &params, &d);
    // The loss it optimises falls; the map it publishes (clamped to 0..1, where an untrained
    // model's near-zero output is already a low loss on sparse maps) correlates better.
    assert!(
        reports[3].train_loss < reports[0].train_loss,
        "train loss per epoch: {:?}",
        reports.iter().map(|r| r.train_loss).collect::<Vec<_>>()
    );
    assert!(after.cc > before.cc + 0.1, "{before:?} -> {after:?}");
}

#[test]
fn the_schedule_warms_up_then_decays_to_one_percent() {
    let p = TrainParams {
        warmup_steps: 10,
        ..TrainParams::default()
    };
    assert!((learning_rate(&p, 0, 100) - p.lr / 10.0).abs() < 1e-12);
    assert!((learning_rate(&p, 9, 100) - p.lr).abs() < 1e-12);
    assert!(learning_rate(&p, 50, 100) < p.lr);
    assert!((learning_rate(&p, 100, 100) - 0.01 * p.lr).abs() < 1e-9);
}
