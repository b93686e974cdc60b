//! The network against the reference: parameter counts (computed from the reference's own
//! PyTorch model, trainable parameters only), output shapes, and a checkpoint round trip.

use burn::module::Module;
use burn::tensor::{Device, Distribution, Tensor};
use gazeflow_detect::{Detector, DetectorConfig};

#[test]
fn tiny_has_the_reference_parameter_counts() {
    let d = Device::flex();
    for (channels, classes, expected) in [(3, 80, 6_228_762), (3, 2, 6_017_694), (4, 2, 6_017_982)]
    {
        let cfg = DetectorConfig::tiny(channels, classes);
        let n = Detector::new(&cfg, &d).trainable_params();
        assert_eq!(n, expected, "{channels} channels, {classes} classes");
    }
}

#[test]
fn the_small_preset_is_about_a_sixteenth_of_tiny() {
    let d = Device::flex();
    let n = Detector::new(&DetectorConfig::small(4, 2), &d).trainable_params();
    // Documented in the crate and models/README.md.
    assert_eq!(n, 382_926, "update the documented count");
}

#[test]
fn heads_have_the_reference_shapes_for_3_and_4_channels() {
    let d = Device::flex();
    for channels in [3, 4] {
        let cfg = DetectorConfig::tiny(channels, 2);
        let model = Detector::new(&cfg, &d).valid();
        let x = Tensor::random([1, channels, 384, 640], Distribution::Uniform(0.0, 1.0), &d);
        let dims: Vec<[usize; 5]> = model.forward(x).iter().map(|t| t.dims()).collect();
        assert_eq!(
            dims,
            vec![[1, 3, 48, 80, 7], [1, 3, 24, 40, 7], [1, 3, 12, 20, 7]]
        );
    }
    let cfg = DetectorConfig::small(4, 2);
    let model = Detector::new(&cfg, &d).valid();
    let x = Tensor::random([2, 4, 192, 320], Distribution::Uniform(0.0, 1.0), &d);
    let dims: Vec<[usize; 5]> = model.forward(x).iter().map(|t| t.dims()).collect();
    assert_eq!(
        dims,
        vec![[2, 3, 24, 40, 7], [2, 3, 12, 20, 7], [2, 3, 6, 10, 7]]
    );
}

#[test]
fn a_saved_checkpoint_gives_identical_outputs() {
    let d = Device::flex();
    let cfg = DetectorConfig::small(4, 2);
    let model = Detector::new(&cfg, &d).valid();
    let dir = std::env::temp_dir().join(format!("gazeflow-detect-ckpt-{}", std::process::id()));
    let path = dir.join("det.bpk");
    gazeflow_nn::checkpoint::save(&model, &cfg, &path).expect("save");
    let (loaded, cfg2): (Detector, DetectorConfig) =
        gazeflow_nn::checkpoint::load(&path, |c: &DetectorConfig| Detector::new(c, &d))
            .expect("load");
    assert_eq!(cfg2, cfg);
    let loaded = loaded.valid();
    let x = Tensor::random([1, 4, 192, 320], Distribution::Uniform(0.0, 1.0), &d);
    for (a, b) in model.forward(x.clone()).into_iter().zip(loaded.forward(x)) {
        let diff: f32 = (a - b).abs().max().into_scalar();
        assert_eq!(diff, 0.0);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
