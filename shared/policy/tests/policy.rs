//! The policy's network, input and training pieces: reference parameter counts, output shapes,
//! marks where the points are, a flip that mirrors marks and negates steering, nested seeded
//! budgets, a few steps that reduce the loss, and checkpoints that round-trip.

use burn::tensor::{Device, Tensor};
use gazeflow_msg::ImageView;
use gazeflow_nn::params::trainable_params;
use gazeflow_nn::resnet::{Depth, ResNet};
use gazeflow_policy::config::{MarkSource, MarkStyle, PolicyConfig};
use gazeflow_policy::examples::{batch, budget_subset, planes, Example};
use gazeflow_policy::input::{draw_marks, peaks, scale_frame};
use gazeflow_policy::train::{validate, ModelTrainer, TrainParams, Trainer};
use gazeflow_policy::{Policy, PolicyModel};

fn cpu() -> Device {
    Device::flex()
}

/// The backend's random generator is one per process: tests that draw from it (initialising a
/// model) take turns, so the seeded one sees the same numbers whatever runs beside it.
fn rng_turn() -> std::sync::MutexGuard<'static, ()> {
    static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());
    TURN.lock().unwrap_or_else(|e| e.into_inner())
}

#[test]
fn the_paper_preset_has_the_reference_resnet18_and_its_head() {
    let _turn = rng_turn();
    let d = cpu();
    let cfg = PolicyConfig::paper(MarkSource::Recorded);
    let model = PolicyModel::new(&cfg, &d);
    // torchvision's resnet18 without its classifier.
    assert_eq!(trainable_params(&model.encoder), 11_176_512);
    assert_eq!(
        trainable_params(&ResNet::new(Depth::ResNet18, 64, &d)),
        11_176_512
    );
    let linear = |i: usize, o: usize| i * o + o;
    let head = linear(512, 256) + linear(256, 128) + linear(128, 64) + linear(64, 2);
    assert_eq!(model.trainable_params(), 11_176_512 + head);
}

#[test]
fn both_presets_map_a_batch_to_two_outputs() {
    let _turn = rng_turn();
    let d = cpu();
    for cfg in [
        PolicyConfig::small(MarkSource::None),
        PolicyConfig::paper(MarkSource::None),
    ] {
        let model = PolicyModel::new(&cfg, &d);
        let [w, h] = cfg.input;
        let y = model.forward(Tensor::zeros([2, 3, h, w], &d));
        assert_eq!(y.dims(), [2, 2], "{:?}", cfg.input);
    }
}

#[test]
fn marks_cover_the_disc_around_each_point_and_nothing_else() {
    let (w, h) = (40, 30);
    let mut rgb = vec![10u8; w * h * 3];
    let style = MarkStyle {
        radius: 3.0,
        rgb: [255, 0, 255],
    };
    draw_marks(
        &mut rgb,
        (w, h),
        &[(10.0, 12.0), (39.5, 0.5), (-50.0, 5.0)],
        style,
    );
    let at = |x: usize, y: usize| &rgb[(y * w + x) * 3..(y * w + x) * 3 + 3];
    assert_eq!(at(10, 12), [255, 0, 255]);
    assert_eq!(at(9, 11), [255, 0, 255]);
    assert_eq!(at(12, 12), [255, 0, 255], "within the radius");
    assert_eq!(at(14, 12), [10, 10, 10], "beyond the radius");
    assert_eq!(
        at(39, 0),
        [255, 0, 255],
        "a point at the corner marks what it overlaps"
    );
    let marked = rgb.chunks_exact(3).filter(|p| p[1] == 0).count();
    // Pixel centres within 3 px: 32 around (10, 12) and 11 of the disc around the corner
    // pixel's centre (39.5, 0.5) that lie inside the image.
    assert_eq!(marked, 43);
}

#[test]
fn a_flip_mirrors_image_and_marks_and_negates_steering() {
    let cfg = PolicyConfig::small(MarkSource::Recorded);
    let [w, h] = cfg.input;
    let mut rgb = vec![0u8; w * h * 3];
    for (i, p) in rgb.chunks_exact_mut(3).enumerate() {
        p[0] = (i % w) as u8;
    }
    let ex = Example {
        rgb,
        points: vec![(20.5, 40.5)],
        steering: 0.2,
        speed: 1.8,
    };
    let f = ex.flipped(w);
    assert_eq!(f.steering, -0.2);
    assert_eq!(f.speed, 1.8);
    assert_eq!(f.points, vec![(w as f32 - 20.5, 40.5)]);
    assert_eq!(
        f.rgb[0],
        (w - 1) as u8,
        "column 0 now shows the last column"
    );
    // The drawn inputs are mirror images of each other, marks included.
    let (mut a, mut b) = (vec![0.0f32; 3 * w * h], vec![0.0f32; 3 * w * h]);
    planes(&ex, &cfg, &mut a);
    planes(&f, &cfg, &mut b);
    for y in 0..h {
        for x in 0..w {
            assert_eq!(a[y * w + x], b[y * w + (w - 1 - x)], "({x}, {y})");
        }
    }
    // A model without marks ignores the points.
    let plain = PolicyConfig::small(MarkSource::None);
    let mut c = vec![0.0f32; 3 * w * h];
    planes(&ex, &plain, &mut c);
    assert_ne!(a, c);
}

#[test]
fn a_frame_is_scaled_whole_and_a_frame_not_rgb8_is_refused() {
    let (w, h, stride) = (64, 32, 64 * 3 + 8);
    let mut rgb = vec![0u8; stride * h];
    for y in 0..h {
        for x in 0..w {
            rgb[y * stride + x * 3] = if x < w / 2 { 0 } else { 200 };
        }
    }
    let view = ImageView::rgb8(&rgb, (w, h), stride).expect("view");
    let out = scale_frame(view, [32, 16]).expect("scaled");
    assert_eq!(out.len(), 32 * 16 * 3);
    assert_eq!(out[0], 0);
    assert_eq!(out[(5 * 32 + 31) * 3], 200);
    let mono = ImageView::new(&rgb, (w, h), stride, 1).expect("view");
    assert!(scale_frame(mono, [32, 16]).is_err());
}

#[test]
fn peaks_are_the_strongest_spaced_maxima() {
    let (w, h) = (50, 40);
    let mut map = vec![0u8; w * h];
    map[10 * w + 10] = 250;
    map[10 * w + 11] = 240; // next to the first: suppressed
    map[30 * w + 40] = 200;
    map[5 * w + 45] = 20; // below the floor
    let p = peaks(&map, (w, h), 4, 5.0, 0.5);
    assert_eq!(p, vec![(10.5, 10.5), (40.5, 30.5)]);
    assert!(peaks(&vec![0u8; w * h], (w, h), 3, 5.0, 0.5).is_empty());
}

#[test]
fn budget_subsets_are_seeded_and_nested() {
    let a = budget_subset(1000, 0.1, 3);
    assert_eq!(a.len(), 100);
    assert_eq!(a, budget_subset(1000, 0.1, 3));
    let b = budget_subset(1000, 0.25, 3);
    assert_eq!(b.len(), 250);
    assert!(
        a.iter().all(|i| b.contains(i)),
        "a larger budget holds the smaller"
    );
    assert_ne!(
        a,
        budget_subset(1000, 0.1, 4),
        "another seed, another subset"
    );
    assert_eq!(budget_subset(1000, 1.0, 9), (0..1000).collect::<Vec<_>>());
    assert_eq!(budget_subset(10, 0.001, 1).len(), 1, "never empty");
}

fn examples(n: usize, cfg: &PolicyConfig) -> Vec<Example> {
    let [w, h] = cfg.input;
    (0..n)
        .map(|i| {
            // Steering follows where the bright band is: a signal a network can learn.
            let band = (i * 7) % w;
            let mut rgb = vec![30u8; w * h * 3];
            for y in 0..h {
                for x in band.saturating_sub(4)..(band + 4).min(w) {
                    rgb[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&[220, 220, 220]);
                }
            }
            Example {
                rgb,
                points: vec![(band as f32, h as f32 / 2.0)],
                steering: (band as f32 / w as f32 - 0.5) * 0.6,
                speed: 1.0 + (i % 3) as f32 * 0.5,
            }
        })
        .collect()
}

#[test]
fn a_few_steps_reduce_the_loss_on_a_fixed_batch() {
    let _turn = rng_turn();
    let d = cpu();
    d.seed(11);
    let cfg = PolicyConfig::small(MarkSource::Recorded);
    let data = examples(32, &cfg);
    let params = TrainParams {
        epochs: 12,
        batch: 32,
        lr: 3e-3,
        warmup_steps: 0,
        augment: gazeflow_policy::examples::Augment {
            flip: 0.0,
            hsv: gazeflow_nn::augment::Hsv {
                h: 0.0,
                s: 0.0,
                v: 0.0,
            },
        },
        ..TrainParams::default()
    };
    let model = PolicyModel::new(&cfg, &d);
    let before = validate(&model, &cfg, &data, 32, &d).mse;
    let mut t = Trainer::new(model, cfg.clone(), params.clone(), &d);
    for _ in 0..params.epochs {
        t.epoch(&data, &[], |_, _, _| {});
    }
    let after = validate(&t.model(), &cfg, &data, 32, &d);
    assert!(
        after.mse < 0.5 * before,
        "loss {before:.4} -> {:.4}",
        after.mse
    );
    assert!(after.steering_mse.is_finite() && after.speed_mse.is_finite());
    let (x, y) = batch(&data, &[0, 1, 2], &cfg, None, &d);
    assert_eq!((x.dims(), y.dims()), ([3, 3, 90, 160], [3, 2]));
}

#[test]
fn a_checkpoint_round_trips_and_a_broken_configuration_is_refused() {
    let _turn = rng_turn();
    let d = cpu();
    let dir = std::env::temp_dir().join(format!("gazeflow-policy-ckpt-{}", std::process::id()));
    let cfg = PolicyConfig::small(MarkSource::Predicted);
    let model = PolicyModel::new(&cfg, &d);
    let path = dir.join("p.bpk");
    gazeflow_policy::checkpoint::save(&model, &cfg, &path).expect("saved");
    let policy = Policy::load(&path, &d).expect("loaded");
    assert_eq!(policy.config(), &cfg);
    assert!(policy.wants_points());
    let (w, h) = (848, 480);
    let frame = vec![90u8; w * h * 3];
    let direct = {
        let view = ImageView::packed(&frame, (w, h), 3).expect("view");
        let ex = Example::from_frame(view, &[(400.0, 300.0)], (0.0, 0.0), &cfg).expect("example");
        let (x, _) = batch(&[ex], &[0], &cfg, None, &d);
        let y: Vec<f32> = model
            .forward(x)
            .into_data()
            .try_to_vec::<f32>()
            .expect("f32");
        cfg.output.denormalise([y[0], y[1]])
    };
    let loaded = policy
        .command(
            ImageView::packed(&frame, (w, h), 3).expect("view"),
            &[(400.0, 300.0)],
        )
        .expect("command");
    assert!((direct.0 - loaded.0).abs() < 1e-5 && (direct.1 - loaded.1).abs() < 1e-5);
    let mut bad = cfg.clone();
    bad.output.speed_scale = 0.0;
    std::fs::write(
        path.with_extension("json"),
        serde_json::to_string(&bad).expect("json"),
    )
    .expect("written");
    let err = Policy::load(&path, &d).err().expect("refused").to_string();
    assert!(err.contains("output scales"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
