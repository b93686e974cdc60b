//! The inference form (batch norms folded into their convolutions) gives the raw predictions
//! the trained form does: the shipped checkpoint, both ways, on one input.

use burn::module::Module;
use burn::tensor::{Device, Distribution, Tensor};
use gazeflow_detect::checkpoint;
use std::path::PathBuf;

#[test]
fn the_folded_shipped_detector_predicts_the_same() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/detector-small.bpk");
    let device = Device::default();
    let (model, cfg) = checkpoint::load(&path, &device).expect("shipped checkpoint");
    let [w, h] = cfg.input;
    let x = Tensor::<4>::random(
        [1, cfg.in_channels, h, w],
        Distribution::Uniform(0.0, 1.0),
        &device,
    );
    let model = model.valid();
    let trained = model.forward(x.clone());
    let folded = model.fold().forward(x);
    assert_eq!(trained.len(), folded.len());
    for (t, f) in trained.into_iter().zip(folded) {
        let scale = t.clone().abs().max().into_scalar::<f32>().max(1.0);
        let diff = (f - t).abs().max().into_scalar::<f32>();
        assert!(
            diff <= 1e-5 * scale,
            "folded differs by {diff} (logits up to {scale})"
        );
    }
}
