//! The inference form (the encoder's batch norms folded into their convolutions) gives the
//! commands the trained form does: the shipped checkpoint, both ways, on one batch.

use burn::module::Module;
use burn::tensor::{Device, Distribution, Tensor};
use gazeflow_policy::checkpoint;
use std::path::PathBuf;

#[test]
fn the_folded_shipped_policy_gives_the_same_outputs() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/policy-small.bpk");
    let device = Device::default();
    let (model, cfg) = checkpoint::load(&path, &device).expect("shipped checkpoint");
    let [w, h] = cfg.input;
    let x = Tensor::<4>::random([4, 3, h, w], Distribution::Normal(0.0, 1.0), &device);
    let model = model.valid();
    let trained = model.forward(x.clone());
    let folded = model.fold().forward(x);
    let scale = trained.clone().abs().max().into_scalar::<f32>().max(1.0);
    let diff = (folded - trained).abs().max().into_scalar::<f32>();
    assert!(
        diff <= 1e-5 * scale,
        "folded differs by {diff} (outputs up to {scale})"
    );
}
