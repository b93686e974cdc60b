//! The network itself: parameter counts equal the reference numbers, shapes, the scSE block on a
//! hand-computed case, training steps reduce the loss, and a save/load round trip.

use burn::module::{Module, Param};
use burn::nn::loss::{Reduction, SmoothL1LossConfig};
use burn::optim::{AdamWConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};
use gazeflow_attention::config::{Depth, ModelConfig};
use gazeflow_attention::resnet::ResNet;
use gazeflow_attention::scse::Scse;
use gazeflow_attention::unetpp::Decoder;
use gazeflow_attention::AttentionModel;
use gazeflow_nn::params::trainable_params;

fn cpu() -> Device {
    Device::flex()
}

#[test]
fn parameter_counts_equal_the_reference() {
    let d = cpu();
    let paper = ModelConfig::paper_resnet34();
    let enc = ResNet::new(Depth::ResNet34, 64, &d);
    assert_eq!(trainable_params(&enc), 21_284_672, "resnet34 encoder");
    let r18 = ResNet::new(Depth::ResNet18, 64, &d);
    assert_eq!(trainable_params(&r18), 11_176_512);
    let with = Decoder::new(paper.encoder_channels(), paper.decoder, true, &d);
    assert_eq!(trainable_params(&with), 4_996_515, "decoder with scSE");
    let without = Decoder::new(paper.encoder_channels(), paper.decoder, false, &d);
    assert_eq!(
        trainable_params(&without),
        4_793_792,
        "decoder without attention"
    );
    let model = AttentionModel::new(&paper, &d);
    assert_eq!(model.segmentation_head.num_params(), 145);
    assert_eq!(
        model.trainable_params(),
        26_281_332,
        "whole model, as smp counts it"
    );
}

#[test]
fn the_small_model_keeps_the_input_size_and_is_small() {
    let d = cpu();
    let cfg = ModelConfig::small();
    let model = AttentionModel::new(&cfg, &d);
    let n = model.trainable_params();
    // 25x fewer than the paper's ResNet34 model (documented in ModelConfig::small).
    assert_eq!(n, 1_047_284, "small model parameters");
    assert_eq!(
        model.centre_prior.as_ref().map(|p| p.num_params()),
        Some(96 * 224),
        "the prior covers the padded input of an 848x480 frame"
    );
    let x = Tensor::<4>::zeros([1, 3, 64, 96], &d);
    assert_eq!(model.forward(x).dims(), [1, 1, 64, 96]);
}

fn set(conv: &mut burn::nn::conv::Conv2d, w: Vec<f32>, b: Vec<f32>, d: &Device) {
    let [o, i, kh, kw] = conv.weight.val().dims();
    conv.weight = Param::from_tensor(Tensor::from_data(TensorData::new(w, [o, i, kh, kw]), d));
    conv.bias = Some(Param::from_tensor(Tensor::from_data(
        TensorData::new(b, [o]),
        d,
    )));
}

#[test]
fn the_centre_prior_is_added_and_follows_the_input_size() {
    let d = cpu();
    let mut cfg = ModelConfig::small();
    cfg.prior = Some([32, 64]);
    let mut model = AttentionModel::new(&cfg, &d);
    // Silence the network, so the output is the prior alone.
    let [o, i, kh, kw] = model.segmentation_head.weight.val().dims();
    set(
        &mut model.segmentation_head,
        vec![0.0; o * i * kh * kw],
        vec![0.0],
        &d,
    );
    let (w, h) = (60usize, 30usize);
    let map: Vec<f32> = (0..w * h).map(|k| (k % 7) as f32 / 10.0).collect();
    let model = model.with_centre_prior(&map, (w, h), (64, 32));
    let out: Vec<f32> = model
        .forward(Tensor::<4>::zeros([2, 3, 32, 64], &d))
        .into_data()
        .try_to_vec()
        .expect("f32");
    assert_eq!(out.len(), 2 * 32 * 64);
    for b in 0..2 {
        for y in 0..32 {
            for x in 0..64 {
                let want = if x < w && y < h { map[y * w + x] } else { 0.0 };
                let got = out[b * 32 * 64 + y * 64 + x];
                assert!(
                    (got - want).abs() < 1e-6,
                    "b {b} ({x},{y}): {got} vs {want}"
                );
            }
        }
    }
    // Another input size gets the prior resized, not cut or repeated.
    let big: Vec<f32> = model
        .forward(Tensor::<4>::zeros([1, 3, 64, 128], &d))
        .into_data()
        .try_to_vec()
        .expect("f32");
    assert_eq!(big.len(), 64 * 128);
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    assert!(
        (mean(&big) - mean(&out)).abs() < 0.02,
        "{} vs {}",
        mean(&big),
        mean(&out)
    );
    assert!(big.iter().all(|&v| (-1e-5..=0.6 + 1e-5).contains(&v)));
}

#[test]
fn scse_on_a_hand_computed_case() {
    let d = cpu();
    // 16 channels (so the squeeze has 1 hidden unit), a 1x2 image.
    let mut s = Scse::new(16, &d);
    set(&mut s.cse_reduce, vec![0.1; 16], vec![0.0], &d);
    set(&mut s.cse_expand, vec![1.0; 16], vec![-1.0; 16], &d);
    set(&mut s.sse, vec![0.5; 16], vec![0.0], &d);
    // Channel c holds (c, -c) / 16.
    let mut v = Vec::new();
    for c in 0..16 {
        v.push(c as f32 / 16.0);
        v.push(-(c as f32) / 16.0);
    }
    let x = Tensor::<4>::from_data(TensorData::new(v.clone(), [1, 16, 1, 2]), &d);
    let out: Vec<f32> = s.forward(x).into_data().try_to_vec().expect("f32");
    // GAP is 0 for every channel -> hidden relu(0) = 0 -> cSE gate sigmoid(-1) for all.
    let sig = |z: f32| 1.0 / (1.0 + (-z).exp());
    let cse = sig(-1.0);
    // sSE at each pixel: 0.5 * sum_c x_c = +-0.5 * (0+1+...+15)/16 = +-3.75.
    for c in 0..16 {
        for (p, sse_z) in [(0usize, 3.75f32), (1, -3.75)] {
            let x = v[c * 2 + p];
            let want = x * cse + x * sig(sse_z);
            let got = out[c * 2 + p];
            assert!((got - want).abs() < 1e-5, "c {c} p {p}: {got} vs {want}");
        }
    }
}

#[test]
fn a_few_training_steps_reduce_the_loss_on_a_fixed_batch() {
    let d = cpu().autodiff();
    let mut cfg = ModelConfig::small();
    cfg.width = 8;
    cfg.decoder = [32, 16, 8, 8, 8];
    let mut model = AttentionModel::new(&cfg, &d);
    let n = 2 * 3 * 64 * 64;
    let x: Vec<f32> = (0..n)
        .map(|i| ((i * 7919) % 255) as f32 / 127.0 - 1.0)
        .collect();
    let x = Tensor::<4>::from_data(TensorData::new(x, [2, 3, 64, 64]), &d);
    // A target blob in the middle.
    let t: Vec<f32> = (0..2 * 64 * 64)
        .map(|i| {
            let (y, xx) = ((i % 4096) / 64, i % 64);
            let r2 = (y as f32 - 32.0).powi(2) + (xx as f32 - 32.0).powi(2);
            (-r2 / 100.0).exp()
        })
        .collect();
    let t = Tensor::<4>::from_data(TensorData::new(t, [2, 1, 64, 64]), &d);
    let loss_fn = SmoothL1LossConfig::new().init();
    let mut optim = AdamWConfig::new()
        .with_weight_decay(5e-5)
        .with_epsilon(1e-8)
        .init();
    let mut losses = Vec::new();
    for _ in 0..8 {
        let loss =
            loss_fn.forward_with_reduction(model.forward(x.clone()), t.clone(), Reduction::Mean);
        losses.push(loss.clone().into_scalar::<f32>());
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(3e-3, model, grads);
    }
    assert!(
        losses[7] < 0.5 * losses[0],
        "loss did not fall enough: {losses:?}"
    );
}

#[test]
fn save_and_load_give_identical_outputs() {
    let d = cpu();
    let cfg = ModelConfig::small();
    let model = AttentionModel::new(&cfg, &d);
    let x = Tensor::<4>::from_data(
        TensorData::new(
            (0..3 * 64 * 64)
                .map(|i| (i % 13) as f32 / 13.0)
                .collect::<Vec<f32>>(),
            [1, 3, 64, 64],
        ),
        &d,
    );
    let before: Vec<f32> = model
        .forward(x.clone())
        .into_data()
        .try_to_vec()
        .expect("f32");
    let dir = std::env::temp_dir().join(format!("gazeflow-attn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("model.bpk");
    model.save_file(&path).expect("save");
    let fresh = AttentionModel::new(&cfg, &d);
    let other: Vec<f32> = fresh
        .forward(x.clone())
        .into_data()
        .try_to_vec()
        .expect("f32");
    assert_ne!(before, other, "a fresh model differs");
    let loaded = AttentionModel::new(&cfg, &d).load_file(&path);
    let after: Vec<f32> = loaded.forward(x).into_data().try_to_vec().expect("f32");
    assert_eq!(before, after);
    std::fs::remove_dir_all(&dir).ok();
}

/// Tensor names in a safetensors file (its JSON header).
fn safetensors_names(path: &std::path::Path) -> Vec<String> {
    let bytes = std::fs::read(path).expect("read");
    let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes")) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).expect("header");
    let mut names: Vec<String> = header
        .as_object()
        .expect("object")
        .keys()
        .filter(|k| *k != "__metadata__")
        .cloned()
        .collect();
    names.sort();
    names
}

#[test]
fn smp_safetensors_round_trip_with_smp_names() {
    let d = cpu();
    let cfg = ModelConfig::paper_resnet18();
    let model = AttentionModel::new(&cfg, &d);
    let dir = std::env::temp_dir().join(format!("gazeflow-smp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("unetpp_resnet18_scse.safetensors");
    gazeflow_attention::import::save_smp(&model, &path).expect("export");
    let names = safetensors_names(&path);
    // smp's state_dict for this model has 386 entries, 42 of them num_batches_tracked.
    assert_eq!(names.len(), 386 - 42, "{names:?}");
    for want in [
        "encoder.conv1.weight",
        "encoder.bn1.running_var",
        "encoder.layer2.0.downsample.0.weight",
        "encoder.layer2.0.downsample.1.bias",
        "decoder.blocks.x_0_0.conv1.0.weight",
        "decoder.blocks.x_1_3.conv2.1.running_mean",
        "decoder.blocks.x_0_4.attention1.attention.cSE.1.weight",
        "decoder.blocks.x_2_2.attention2.attention.sSE.0.bias",
        "segmentation_head.0.bias",
    ] {
        assert!(names.iter().any(|n| n == want), "missing {want}");
    }
    let x = Tensor::<4>::from_data(
        TensorData::new(
            (0..3 * 64 * 64)
                .map(|i| (i % 11) as f32 / 11.0)
                .collect::<Vec<f32>>(),
            [1, 3, 64, 64],
        ),
        &d,
    );
    let want: Vec<f32> = model
        .forward(x.clone())
        .into_data()
        .try_to_vec()
        .expect("f32");
    let mut fresh = AttentionModel::new(&cfg, &d);
    let report = gazeflow_attention::import::load_smp(&mut fresh, &path).expect("import");
    assert_eq!(report.applied, 344);
    let got: Vec<f32> = fresh.forward(x).into_data().try_to_vec().expect("f32");
    assert_eq!(want, got);
    // A file for another encoder does not load silently.
    let mut r34 = AttentionModel::new(&ModelConfig::paper_resnet34(), &d);
    assert!(gazeflow_attention::import::load_smp(&mut r34, &path).is_err());
    std::fs::remove_dir_all(&dir).ok();
}
