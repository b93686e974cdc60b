//! The inference form of a convolution followed by batch norm. At inference a batch norm is a
//! fixed per-channel scale and shift, `y = (x - mean) * gamma / sqrt(var + eps) + beta`, which
//! folds into the convolution before it: its weights scaled per output channel and a bias
//! added. On burn's CPU backend the norm costs four passes over the activation (subtract,
//! divide, multiply, add, each a new tensor); folded it costs none. Every model keeps its
//! norms as `Option<BatchNorm>`: `Some` as trained (and as stored: record paths do not change),
//! `None` once folded into the convolution, so training and checkpoints see one structure.

use crate::conv::{self, Activation};
use burn::module::Param;
use burn::nn::conv::Conv2d;
use burn::nn::BatchNorm;
use burn::tensor::Tensor;

/// `bn(conv(x))`, or `conv(x)` once the norm is folded into the convolution (then through
/// [`crate::conv`] where that applies).
pub fn conv_bn(conv: &Conv2d, bn: Option<&BatchNorm>, x: Tensor<4>) -> Tensor<4> {
    conv_bn_act(conv, bn, x, Activation::Identity)
}

/// `act(conv_bn(conv, bn, x))`, the activation fused into the convolution's last pass where
/// [`crate::conv`] applies.
pub fn conv_bn_act(
    conv: &Conv2d,
    bn: Option<&BatchNorm>,
    x: Tensor<4>,
    act: Activation,
) -> Tensor<4> {
    match bn {
        Some(bn) => act.on(bn.forward(conv.forward(x))),
        None => conv::forward(conv, x, act),
    }
}

/// Takes the norm out of `bn` and folds it into `conv`; nothing happens when it is folded
/// already. Call on a model in evaluation form (the running statistics are what is folded).
pub fn fold(conv: &mut Conv2d, bn: &mut Option<BatchNorm>) {
    let Some(norm) = bn.take() else {
        return;
    };
    let scale = norm
        .gamma
        .val()
        .div(norm.running_var.value().add_scalar(norm.epsilon).sqrt());
    let [out] = scale.dims();
    let weight = conv.weight.val().mul(scale.clone().reshape([out, 1, 1, 1]));
    let shift = norm.running_mean.value().neg();
    let shift = match &conv.bias {
        Some(b) => shift.add(b.val()),
        None => shift,
    };
    let bias = shift.mul(scale).add(norm.beta.val());
    conv.weight = Param::from_tensor(weight);
    conv.bias = Some(Param::from_tensor(bias));
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::conv::Conv2dConfig;
    use burn::nn::{BatchNormConfig, PaddingConfig2d};
    use burn::tensor::{Device, Distribution};

    #[test]
    fn a_folded_convolution_computes_what_the_pair_did() {
        let device = Device::default();
        let mut conv = Conv2dConfig::new([3, 5], [3, 3])
            .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
            .with_bias(false)
            .init(&device);
        let mut bn = BatchNormConfig::new(5).with_epsilon(1e-3).init(&device);
        // Statistics and affine parameters far from the identity the norm starts as.
        let rand =
            |lo: f64, hi: f64| Tensor::<1>::random([5], Distribution::Uniform(lo, hi), &device);
        bn.gamma = Param::from_tensor(rand(0.5, 2.0));
        bn.beta = Param::from_tensor(rand(-1.0, 1.0));
        bn.running_mean = burn::module::RunningState::new(rand(-0.5, 0.5));
        bn.running_var = burn::module::RunningState::new(rand(0.1, 3.0));
        let x = Tensor::<4>::random([2, 3, 7, 6], Distribution::Normal(0.0, 1.0), &device);
        let mut bn = Some(bn);
        let unfolded = conv_bn(&conv, bn.as_ref(), x.clone());
        fold(&mut conv, &mut bn);
        assert!(bn.is_none());
        assert!(conv.bias.is_some());
        let folded = conv_bn(&conv, bn.as_ref(), x);
        let diff = (folded - unfolded.clone()).abs().max().into_scalar::<f32>();
        let size = unfolded.abs().max().into_scalar::<f32>();
        assert!(size > 0.5, "the test's activations are not trivial: {size}");
        assert!(diff < 1e-5 * size.max(1.0), "folded differs by {diff}");
        // Folding twice is a no-op.
        let before = conv.weight.val();
        fold(&mut conv, &mut bn);
        let same = (conv.weight.val() - before)
            .abs()
            .max()
            .into_scalar::<f32>();
        assert_eq!(same, 0.0);
    }
}
