//! The inference form of a stride-2 stem: the input rearranged space-to-depth (each 2x2 block of
//! pixels becomes 4 channels at half the size) and the kernel rewritten to match, so a 7x7
//! stride-2 convolution on 3 channels becomes a 4x4 stride-1 convolution on 12, the same sums in
//! another order. burn's CPU backend sends convolutions with at most 4 input and 16 output
//! channels to a direct per-plane path that runs a 7x7 stride-2 kernel at a third of the speed
//! of its im2col + gemm path (docs/performance.md); with 12 channels the stem takes the fast path,
//! and at inference [`crate::conv`]'s stacked taps (one product of depth 12 x 16).

use burn::module::Param;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::PaddingConfig2d;
use burn::tensor::ops::PadMode;
use burn::tensor::Tensor;

/// How the original stem padded and sized its kernel, which the input rearrangement needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SpaceToDepth {
    /// The original (odd) kernel size.
    pub kernel: usize,
    /// The original padding on every side.
    pub padding: usize,
}

impl SpaceToDepth {
    /// Whether `conv` takes burn's slow direct path (at most 4 input and 16 output channels,
    /// flex 0.22's thresholds), where the rewrite pays: measured 2.4x faster for the small
    /// models' 3 -> 16 stem, and no faster for the paper's 3 -> 64 one, which takes gemm already.
    pub fn pays(conv: &Conv2d) -> bool {
        let [o, c, _, _] = conv.weight.dims();
        c <= 4 && o <= 16
    }

    /// The rewritten convolution, when `conv` is a square stride-2 convolution with an odd
    /// kernel and symmetric padding (`None` otherwise: it stays as it is).
    pub fn rewrite(conv: &Conv2d) -> Option<(Self, Conv2d)> {
        let [o, c, kh, kw] = conv.weight.dims();
        let PaddingConfig2d::Explicit(top, left, bottom, right) = conv.padding else {
            return None;
        };
        let symmetric = top == left && top == bottom && top == right;
        let plain = conv.groups == 1 && conv.dilation == [1, 1] && conv.stride == [2, 2];
        if kh != kw || kh % 2 == 0 || !symmetric || !plain {
            return None;
        }
        let kk = kh.div_ceil(2);
        // Zero taps at the far edge make the kernel 2kk wide; then (ky = 2 by + dy) splits.
        let w = conv
            .weight
            .val()
            .pad([(0, 2 * kk - kh), (0, 2 * kk - kw)], PadMode::Constant(0.0));
        let w = w
            .reshape([o, c, kk, 2, kk, 2])
            .permute([0, 1, 3, 5, 2, 4])
            .reshape([o, 4 * c, kk, kk]);
        let mut out = Conv2dConfig::new([4 * c, o], [kk, kk])
            .with_bias(conv.bias.is_some())
            .init(&w.device());
        out.weight = Param::from_tensor(w);
        out.bias = conv.bias.as_ref().map(|b| Param::from_tensor(b.val()));
        Some((
            Self {
                kernel: kh,
                padding: top,
            },
            out,
        ))
    }

    /// Rewrites `conv` in place where that pays and its norm is folded already (`bn` is
    /// `None`), returning the input rearrangement its forward pass now needs.
    pub fn rewrite_in_place(conv: &mut Conv2d, bn: Option<&burn::nn::BatchNorm>) -> Option<Self> {
        if bn.is_some() || !Self::pays(conv) {
            return None;
        }
        let (s2d, rewritten) = Self::rewrite(conv)?;
        *conv = rewritten;
        Some(s2d)
    }

    /// `x` (`[N, C, H, W]`) padded as the original stem padded it (and to even sizes), then
    /// 2x2 blocks to channels: `[N, 4C, H', W']`, channel `4c + 2dy + dx`.
    pub fn arrange(&self, x: Tensor<4>) -> Tensor<4> {
        let [n, c, h, w] = x.dims();
        let (p, k) = (self.padding, self.kernel);
        let kk = k.div_ceil(2);
        // Output size of the original stem, plus the rewritten kernel's reach.
        let size = |s: usize| (s + 2 * p).saturating_sub(k) / 2 + kk;
        let (hs, ws) = (size(h), size(w));
        let x = x.pad(
            [(p, 2 * hs - h - p), (p, 2 * ws - w - p)],
            PadMode::Constant(0.0),
        );
        x.reshape([n, c, hs, 2, ws, 2])
            .permute([0, 1, 3, 5, 2, 4])
            .reshape([n, 4 * c, hs, ws])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, Distribution};

    #[test]
    fn the_rewritten_stem_computes_the_original() {
        let device = Device::default();
        for (k, (h, w)) in [(7, (90, 160)), (7, (91, 33)), (3, (20, 17))] {
            let conv = Conv2dConfig::new([3, 5], [k, k])
                .with_stride([2, 2])
                .with_padding(PaddingConfig2d::Explicit(k / 2, k / 2, k / 2, k / 2))
                .init(&device);
            let x = Tensor::<4>::random([2, 3, h, w], Distribution::Normal(0.0, 1.0), &device);
            let want = conv.forward(x.clone());
            let (s2d, rewritten) = SpaceToDepth::rewrite(&conv).expect("a stride-2 stem");
            let got = rewritten.forward(s2d.arrange(x));
            assert_eq!(got.dims(), want.dims(), "kernel {k}, input {w}x{h}");
            let diff = (got - want).abs().max().into_scalar::<f32>();
            assert!(diff < 1e-5, "kernel {k}, input {w}x{h}: differs by {diff}");
        }
        let stride1 = Conv2dConfig::new([3, 5], [3, 3]).init(&device);
        assert!(SpaceToDepth::rewrite(&stride1).is_none());
    }
}
