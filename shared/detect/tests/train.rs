//! The recipe learns: a few SGD steps on one fixed batch lower its loss, the EMA follows the
//! weights, and the schedule warms up and decays as the reference's.

use burn::tensor::{Device, Distribution, Tensor};
use gazeflow_detect::assign::Target;
use gazeflow_detect::boxes::BBox;
use gazeflow_detect::train::ModelTrainer;
use gazeflow_detect::train::{learning_rate, TrainParams, Trainer};
use gazeflow_detect::{Detector, DetectorConfig};

#[test]
fn a_few_sgd_steps_reduce_the_loss_on_a_fixed_batch() {
    let d = Device::flex();
    // Fixed weights and batch: the same losses on every run (burn's seed is global to flex).
    d.seed(7);
    let cfg = DetectorConfig::small(4, 2);
    let model = Detector::new(&cfg, &d);
    let mut t = Trainer::new(model, &cfg, &TrainParams::default(), &d);
    let x = Tensor::random([2, 4, 192, 320], Distribution::Uniform(0.0, 1.0), &d);
    let targets = [
        Target {
            image: 0,
            class: 0,
            bbox: BBox::from_centre(100.0, 80.0, 30.0, 24.0),
        },
        Target {
            image: 1,
            class: 1,
            bbox: BBox::from_centre(200.0, 120.0, 60.0, 40.0),
        },
    ];
    let mut losses: Vec<f32> = Vec::new();
    // Measured here: the mean of the last three falls to 0.79 of the first three (0.97 after
    // ten steps at 1e-2, too close to call on random input).
    let n = 16;
    for _ in 0..n {
        let l = t.step(x.clone(), &targets, 0.03);
        assert!(l.boxes > 0.0 && l.objectness > 0.0 && l.classes > 0.0);
        losses.push(l.total.into_scalar::<f32>());
    }
    assert!(losses.iter().all(|l| l.is_finite()), "{losses:?}");
    // Batch norm on two images makes single steps noisy: compare the first and last three.
    let mean = |l: &[f32]| l.iter().sum::<f32>() / l.len() as f32;
    assert!(
        mean(&losses[n - 3..]) < 0.9 * mean(&losses[..3]),
        "loss did not fall: {losses:?}"
    );
    // The EMA took every step, and early in a run (its decay ramps up from 0) it stays close
    // to the raw weights.
    assert_eq!(t.ema_updates(), n);
    let ema_out = t.ema().forward(x.clone());
    let raw_out = t.model().forward(x);
    let diff: f32 = (ema_out[0].clone() - raw_out[0].clone())
        .abs()
        .max()
        .into_scalar();
    let scale: f32 = raw_out[0].clone().abs().max().into_scalar();
    assert!(
        diff.is_finite() && diff < 0.05 * scale.max(1.0),
        "{diff} vs {scale}"
    );
}

#[test]
fn the_schedule_warms_up_then_follows_the_cosine() {
    let p = TrainParams::default();
    // 100 steps per epoch, 10 epochs: warm-up 300 steps.
    let lr = |s| learning_rate(&p, s, 100, 10);
    assert!(lr(0) < 1e-4);
    assert!(lr(150) < lr(299));
    // Epoch 3 onwards: the cosine at that epoch.
    let cos = |e: f64| {
        p.lr * (((1.0 - (e * std::f64::consts::PI / 10.0).cos()) / 2.0) * (p.lrf - 1.0) + 1.0)
    };
    assert!((lr(300) - cos(3.0)).abs() < 1e-12);
    assert!((lr(999) - cos(9.0)).abs() < 1e-12);
    assert!(lr(999) < lr(300));
}

/// A resumed run's averaged weights keep following the raw ones: the EMA matches each raw
/// parameter by its id, and the two files are loaded apart, so the averaged model must take the
/// raw model's ids (it once kept its own, and every resumed run's EMA froze).
#[test]
fn a_resumed_run_averages_exactly_as_one_that_went_on() {
    let d = Device::flex();
    d.seed(11);
    let cfg = DetectorConfig::small(3, 2);
    let x = Tensor::random([2, 3, 192, 320], Distribution::Uniform(0.0, 1.0), &d);
    let targets = [Target {
        image: 0,
        class: 1,
        bbox: BBox::from_centre(120.0, 90.0, 40.0, 30.0),
    }];
    let mut a = Trainer::new(Detector::new(&cfg, &d), &cfg, &TrainParams::default(), &d);
    for _ in 0..3 {
        a.step(x.clone(), &targets, 0.03);
    }
    let dir = std::env::temp_dir().join(format!("gazeflow-ema-resume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    gazeflow_detect::checkpoint::save(&a.model(), &cfg, &dir.join("raw.bpk")).expect("raw");
    gazeflow_detect::checkpoint::save(a.ema(), &cfg, &dir.join("last.bpk")).expect("ema");
    a.save_optimizer(&dir.join("optimizer.bpk"))
        .expect("optimizer");
    let (raw, _) = gazeflow_detect::checkpoint::load(&dir.join("raw.bpk"), &d).expect("raw");
    let (ema, _) = gazeflow_detect::checkpoint::load(&dir.join("last.bpk"), &d).expect("ema");
    let mut b = Trainer::new(raw, &cfg, &TrainParams::default(), &d)
        .resume(ema, &dir.join("optimizer.bpk"), a.progress())
        .expect("resume");
    for _ in 0..3 {
        a.step(x.clone(), &targets, 0.03);
        b.step(x.clone(), &targets, 0.03);
    }
    let out = |t: &Trainer| t.ema().forward(x.clone())[0].clone();
    let diff: f32 = (out(&a) - out(&b)).abs().max().into_scalar();
    let scale: f32 = out(&a).abs().max().into_scalar();
    assert!(
        diff <= 1e-4 * scale.max(1.0),
        "EMA after resume differs by {diff} (scale {scale})"
    );
    std::fs::remove_dir_all(&dir).expect("clean");
}
