//! The inference form (batch norms folded into their convolutions) computes the map the trained
//! form does: the shipped checkpoint, both ways, on one input.

use burn::module::Module;
use burn::tensor::{Device, Distribution, Tensor};
use gazeflow_attention::checkpoint;
use std::path::PathBuf;

#[test]
fn the_folded_shipped_model_predicts_the_same_map() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/attention-small.bpk");
    let device = Device::default();
    let (model, cfg) = checkpoint::load(&path, None, &device).expect("shipped checkpoint");
    let (w, h) = cfg.input.plan(848, 480).padded;
    let x = Tensor::<4>::random([1, 3, h, w], Distribution::Normal(0.0, 1.0), &device);
    let model = model.valid();
    let trained = model.forward(x.clone());
    let folded = model.fold();
    let diff = (folded.forward(x) - trained.clone())
        .abs()
        .max()
        .into_scalar::<f32>();
    let spread = (trained.clone().max() - trained.min()).into_scalar::<f32>();
    assert!(spread > 0.05, "the map is not flat: {spread}");
    assert!(diff <= 1e-5, "folded differs by {diff}");
}
