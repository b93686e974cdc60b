//! The CPU's inference path for every convolution of the models but their 1x1s at stride 1:
//! 3x3 with padding 1 at stride 1 or 2, 1x1 at stride 2 (a ResNet stage's projection), and the
//! rewritten stems (4x4 and 2x2 unpadded, see [`crate::stem`]); any square kernel up to 7. burn's
//! CPU backend runs a convolution as a tiled im2col (nine copies of the input for a 3x3, each
//! tile's buffer allocated and zeroed, from an NHWC copy of the input, its copy loop scalar)
//! then a gemm, then a scatter of each tile's result: at these channel counts the copies cost
//! about as much as the products (docs/performance.md). Here the input is laid out once
//! (padded; at stride 2 split into its pixel phases) and each tap reads the layout in place
//! through a shifted view: one accumulating gemm (the `gemm` crate burn links) per tap, or, for
//! few input channels, the taps' views stacked into one panel and one deeper product. NCHW in
//! and out, bias and activation fused into the last pass.
//! - [`geometry`]: where each tap reads;
//! - [`weights`]: the weights in the order the products read, arranged once per buffer;
//! - `products`: the gemm calls, cut into tasks for rayon's threads.

pub mod geometry;
mod products;
pub mod weights;

pub use geometry::Shape;
pub use products::convolution;
pub use weights::Weights;

use crate::host::{self, Host};
use burn::nn::conv::Conv2d;
use burn::nn::PaddingConfig2d;
use burn::tensor::{Device, Tensor};

/// The activation applied in the convolution's last pass, so it costs no pass of its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation {
    /// None: the convolution's output as it is.
    Identity,
    /// max(x, 0).
    Relu,
    /// x for x >= 0, slope * x below (YOLO's LeakyReLU, slope 0.1).
    Leaky(f32),
}

impl Activation {
    /// The activation of a tensor, as burn computes it.
    pub fn on(self, y: Tensor<4>) -> Tensor<4> {
        match self {
            Self::Identity => y,
            Self::Relu => burn::tensor::activation::relu(y),
            Self::Leaky(slope) => burn::tensor::activation::leaky_relu(y, f64::from(slope)),
        }
    }

    /// The activation of one value.
    #[inline]
    pub fn apply(self, v: f32) -> f32 {
        match self {
            Self::Identity => v,
            Self::Relu => v.max(0.0),
            Self::Leaky(slope) => {
                if v >= 0.0 {
                    v
                } else {
                    slope * v
                }
            }
        }
    }
}

/// `act(conv(x))`, through [`convolution`] where it applies (see [`applies`]); burn's own
/// convolution and activation everywhere else (training, the GPU, other shapes). The input's
/// and the weights' buffers are read where they lie ([`crate::host`]).
pub fn forward(conv: &Conv2d, x: Tensor<4>, act: Activation) -> Tensor<4> {
    let Some((kernel, stride, pad)) = taken(conv, &x) else {
        return act.on(conv.forward(x));
    };
    let [cout, cin, _, _] = conv.weight.dims();
    let [n, _, h, w] = x.dims();
    let device = x.device();
    let input = Host::of(&x);
    let weight = Host::of(&conv.weight.val());
    let bias = match &conv.bias {
        None => Some(None),
        Some(b) => Host::of(&b.val()).map(Some),
    };
    let (Some(input), Some(weight), Some(bias)) = (input, weight, bias) else {
        // Not f32 (a half-precision model): burn's convolution.
        return act.on(conv.forward(x));
    };
    drop(x);
    let shape = Shape {
        n,
        cin,
        cout,
        h,
        w,
        kernel,
        stride,
        pad,
    };
    let (oh, ow) = shape.out();
    let bias = bias.as_ref().map(Host::values);
    let arranged = weights::arranged(&weight, &shape);
    let weight = match &arranged {
        Some(tap_major) => Weights::TapMajor(tap_major),
        None => Weights::Burn(weight.values()),
    };
    let out = convolution(input.values(), weight, bias, shape, act);
    host::tensor(out, [n, cout, oh, ow], &device)
}

/// Whether [`forward`] takes the fast path for `conv` on `x`: a square kernel, the same stride
/// both ways and the same padding on every side that [`Shape::supported`] takes, ungrouped and
/// undilated, f32 data on burn's CPU backend (flex) outside autodiff.
pub fn applies(conv: &Conv2d, x: &Tensor<4>) -> bool {
    taken(conv, x).is_some()
}

/// Kernel, stride and padding of a convolution the fast path takes.
fn taken(conv: &Conv2d, x: &Tensor<4>) -> Option<(usize, usize, usize)> {
    let [_, cin, kh, kw] = conv.weight.dims();
    let [n, c, h, w] = x.dims();
    let [sy, sx] = conv.stride;
    let pad = match conv.padding {
        PaddingConfig2d::Explicit(t, l, b, r) if [l, b, r] == [t; 3] => t,
        PaddingConfig2d::Valid => 0,
        PaddingConfig2d::Same if sy == 1 && kh % 2 == 1 => kh / 2,
        _ => return None,
    };
    let plain = conv.dilation == [1, 1] && conv.groups == 1 && kh == kw && sy == sx;
    let fits = h + 2 * pad >= kh && w + 2 * pad >= kh && n > 0 && c == cin;
    let device = x.device();
    let cpu = !device.is_autodiff() && device == Device::flex();
    (plain && fits && cpu && Shape::supported(kh, sy, pad)).then_some((kh, sy, pad))
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::conv::Conv2dConfig;
    use burn::tensor::Distribution;

    /// The kernels, strides and paddings of the models (3x3 at stride 1 and 2, the ResNet
    /// projections, the rewritten stems: 4x4 and 2x2 unpadded) and a 5x5 at stride 2, as burn
    /// convolutions.
    fn convs(cin: usize, cout: usize) -> Vec<Conv2d> {
        let device = Device::flex();
        let mut all = Vec::new();
        for (k, s, p) in [
            (3, 1, 1),
            (3, 2, 1),
            (1, 2, 0),
            (4, 1, 0),
            (2, 1, 0),
            (5, 2, 2),
        ] {
            let conv = Conv2dConfig::new([cin, cout], [k, k])
                .with_stride([s, s])
                .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
                .init(&device);
            all.push(conv);
        }
        // A ResNet projection as burn's default padding makes it (none).
        let projection = Conv2dConfig::new([cin, cout], [1, 1]).with_stride([2, 2]);
        all.push(projection.init(&device));
        all
    }

    /// burn's convolution and activation against the fast path, for each shape in turn on the
    /// calling thread (the largest first, so the smaller ones reuse its dirty scratch buffers).
    fn check_against_burn() {
        let device = Device::flex();
        // More pixels than a block; one channel and one pixel; odd sizes, a batch of two;
        // enough channels for one product per tap (tap-major weights) rather than stacked taps.
        let cases = [
            (16, 24, 40, 37, 1),
            (1, 1, 1, 1, 1),
            (3, 5, 7, 6, 2),
            (40, 12, 9, 11, 1),
        ];
        for (cin, cout, h, w, n) in cases {
            let x = Tensor::<4>::random([n, cin, h, w], Distribution::Normal(0.0, 1.0), &device);
            for conv in convs(cin, cout) {
                let [k, _] = conv.kernel_size;
                let p = match conv.padding {
                    PaddingConfig2d::Explicit(p, ..) => p,
                    _ => 0,
                };
                if h.min(w) + 2 * p < k {
                    // Smaller than the kernel: no output (burn refuses it too).
                    assert!(!applies(&conv, &x));
                    continue;
                }
                for act in [
                    Activation::Identity,
                    Activation::Relu,
                    Activation::Leaky(0.1),
                ] {
                    let want = act.on(conv.forward(x.clone()));
                    let case = format!(
                        "{cin}->{cout} {w}x{h} k{:?} s{:?} {act:?}",
                        conv.kernel_size, conv.stride
                    );
                    assert!(applies(&conv, &x), "{case}");
                    let got = forward(&conv, x.clone(), act);
                    assert_eq!(got.dims(), want.dims(), "{case}");
                    let size = want.clone().abs().max().into_scalar::<f32>();
                    let diff = (got - want).abs().max().into_scalar::<f32>();
                    assert!(diff <= 1e-5 * size.max(1.0), "{case}: {diff}");
                }
            }
        }
    }

    #[test]
    fn computes_what_burn_computes() {
        check_against_burn();
    }

    #[test]
    fn computes_what_burn_computes_on_two_threads() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build();
        pool.expect("a pool of two threads")
            .install(check_against_burn);
    }

    #[test]
    fn convolutions_inside_parallel_tasks_each_get_buffers() {
        use rayon::prelude::*;
        // A thread waiting inside one convolution's blocks may run another task's convolution.
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build();
        pool.expect("a pool of two threads").install(|| {
            (0..4).into_par_iter().for_each(|_| check_against_burn());
        });
    }

    #[test]
    fn new_weights_are_used_at_once() {
        use burn::module::Param;
        let device = Device::flex();
        let mut conv = Conv2dConfig::new([40, 8], [3, 3])
            .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
            .init(&device);
        let x = Tensor::<4>::random([1, 40, 6, 7], Distribution::Normal(0.0, 1.0), &device);
        assert!(applies(&conv, &x));
        for round in 0..3 {
            let got = forward(&conv, x.clone(), Activation::Identity);
            let want = conv.forward(x.clone());
            let diff = (got - want).abs().max().into_scalar::<f32>();
            assert!(diff <= 1e-4, "round {round}: {diff}");
            // Other values for the next round (a trained or reloaded model's).
            conv.weight = Param::from_tensor(conv.weight.val() * -1.5 + 0.25);
        }
    }

    #[test]
    fn other_convolutions_are_left_to_burn() {
        let device = Device::flex();
        let x = Tensor::<4>::random([1, 4, 9, 9], Distribution::Normal(0.0, 1.0), &device);
        let config = |k: usize| Conv2dConfig::new([4, 4], [k, k]);
        let rejected = [
            config(9)
                .with_padding(PaddingConfig2d::Explicit(4, 4, 4, 4))
                .init(&device),
            config(3).with_stride([3, 3]).init(&device), // stride 3
            config(1).with_stride([1, 2]).init(&device), // unequal strides
            config(1).init(&device),                     // 1x1 at stride 1: burn's
            config(3)
                .with_padding(PaddingConfig2d::Explicit(2, 2, 2, 2))
                .init(&device),
            config(3)
                .with_padding(PaddingConfig2d::Explicit(1, 0, 1, 0))
                .init(&device),
            config(3)
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .with_dilation([2, 2])
                .init(&device),
            config(3)
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .with_groups(2)
                .init(&device),
        ];
        for conv in rejected {
            assert!(!applies(&conv, &x), "{:?}", conv.kernel_size);
            // burn's answer all the same.
            let want = conv.forward(x.clone());
            let got = forward(&conv, x.clone(), Activation::Identity);
            assert_eq!((got - want).abs().max().into_scalar::<f32>(), 0.0);
        }
        let training = device.autodiff();
        let trained = Conv2dConfig::new([4, 4], [3, 3])
            .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
            .init(&training);
        let xa = Tensor::<4>::random([1, 4, 9, 9], Distribution::Normal(0.0, 1.0), &training);
        assert!(!applies(&trained, &xa));
    }
}
