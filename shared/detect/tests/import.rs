//! Weights in the reference implementation's names: a detector written as a reference
//! `state_dict` (safetensors) has the reference's keys, and loads back into a fresh network
//! with identical outputs; a file of another configuration is refused.

use burn::module::Module;
use burn::tensor::{Device, Distribution, Tensor};
use gazeflow_detect::import::{load_reference, save_reference};
use gazeflow_detect::{Detector, DetectorConfig};
use std::collections::BTreeMap;

/// The tensor names and shapes in a safetensors file's header.
fn keys(path: &std::path::Path) -> BTreeMap<String, Vec<u64>> {
    let bytes = std::fs::read(path).expect("read");
    let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes")) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).expect("header");
    header
        .as_object()
        .expect("object")
        .iter()
        .filter(|(k, _)| *k != "__metadata__")
        .map(|(k, v)| {
            let shape = v["shape"].as_array().expect("shape");
            (k.clone(), shape.iter().filter_map(|d| d.as_u64()).collect())
        })
        .collect()
}

#[test]
fn reference_names_round_trip_and_another_configuration_is_refused() {
    let d = Device::flex();
    let dir = std::env::temp_dir().join(format!("gazeflow-detect-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("yolov7-tiny.safetensors");
    let cfg = DetectorConfig::small(4, 2);
    let model = Detector::new(&cfg, &d).valid();
    save_reference(&model, &path).expect("save");
    let k = keys(&path);
    // The reference's names and shapes (small: a quarter of the channels).
    assert_eq!(
        k.get("model.0.conv.weight"),
        Some(&vec![8, 4, 3, 3]),
        "{:?}",
        k.keys()
    );
    assert_eq!(k.get("model.37.bn.running_var"), Some(&vec![64]));
    assert_eq!(k.get("model.77.m.2.weight"), Some(&vec![21, 128, 1, 1]));
    assert_eq!(k.get("model.77.ia.0.implicit"), Some(&vec![1, 32, 1, 1]));
    assert_eq!(k.get("model.77.im.1.implicit"), Some(&vec![1, 21, 1, 1]));
    assert!(k.keys().all(|n| n.starts_with("model.")), "{:?}", k.keys());
    // The 55 layers with a convolution (2 stem, 8 ELAN-T blocks of 5, 4 in the SPP-CSP, 4 in the
    // PAN, 3 outputs) and the IDetect layer 77.
    let layers: std::collections::BTreeSet<&str> =
        k.keys().filter_map(|n| n.split('.').nth(1)).collect();
    assert_eq!(layers.len(), 56, "{layers:?}");

    d.seed(99);
    let mut fresh = Detector::new(&cfg, &d);
    let report = load_reference(&mut fresh, &path).expect("load");
    assert!(report.applied > 200, "{report:?}");
    let x = Tensor::random([1, 4, 192, 320], Distribution::Uniform(0.0, 1.0), &d);
    for (a, b) in model
        .forward(x.clone())
        .into_iter()
        .zip(fresh.valid().forward(x))
    {
        let diff: f32 = (a - b).abs().max().into_scalar();
        assert_eq!(diff, 0.0);
    }
    // As a checkpoint: the safetensors file with its configuration beside it.
    std::fs::write(
        dir.join("yolov7-tiny.json"),
        serde_json::to_string(&cfg).expect("json"),
    )
    .expect("config");
    let (loaded, cfg2) = gazeflow_detect::checkpoint::load(&path, &d).expect("checkpoint");
    assert_eq!(cfg2, cfg);
    let x = Tensor::random([1, 4, 192, 320], Distribution::Uniform(0.0, 1.0), &d);
    for (a, b) in model
        .forward(x.clone())
        .into_iter()
        .zip(loaded.valid().forward(x))
    {
        let diff: f32 = (a - b).abs().max().into_scalar();
        assert_eq!(diff, 0.0);
    }
    // A 3-channel network cannot take these weights.
    let mut other = Detector::new(&DetectorConfig::small(3, 2), &d);
    let e = load_reference(&mut other, &path).expect_err("shape mismatch");
    assert!(e.to_string().contains("yolov7-tiny.safetensors"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
