//! The reference's building blocks: `Conv` (convolution without bias, batch norm, LeakyReLU
//! 0.1), the ELAN-T block and the SPP-CSP block of YOLOv7-tiny.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, PaddingConfig2d};
use burn::tensor::{Device, Tensor};
use gazeflow_nn::conv::Activation;
use gazeflow_nn::fold::{conv_bn_act, fold};

/// Convolution (`k` x `k`, padding `k/2`, no bias) + batch norm + LeakyReLU(0.1).
#[derive(Module, Debug)]
pub struct Conv {
    /// The convolution.
    pub conv: Conv2d,
    /// Its batch norm (YOLO's epsilon 1e-3 and momentum 0.03; `None` once folded).
    pub bn: Option<BatchNorm>,
}

impl Conv {
    /// `i` → `o` channels, kernel `k`, stride `s`.
    pub fn new(i: usize, o: usize, k: usize, s: usize, device: &Device) -> Self {
        let p = k / 2;
        Self {
            conv: Conv2dConfig::new([i, o], [k, k])
                .with_stride([s, s])
                .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
                .with_bias(false)
                .init(device),
            bn: Some(
                BatchNormConfig::new(o)
                    .with_epsilon(1e-3)
                    .with_momentum(0.03)
                    .init(device),
            ),
        }
    }

    /// Applies the block.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        conv_bn_act(&self.conv, self.bn.as_ref(), x, Activation::Leaky(0.1))
    }

    /// The inference form: the batch norm folded into the convolution.
    pub fn fold(&mut self) {
        fold(&mut self.conv, &mut self.bn);
    }
}

/// ELAN-T: two 1x1 branches `a` and `b` to `c` channels, two 3x3 convolutions after `b`, the
/// four concatenated (last first, as the reference) and a 1x1 to `2c`.
#[derive(Module, Debug)]
pub struct Elan {
    /// 1x1 → c (branch a).
    pub a: Conv,
    /// 1x1 → c (branch b).
    pub b: Conv,
    /// 3x3 on b.
    pub b1: Conv,
    /// 3x3 on b1.
    pub b2: Conv,
    /// 1x1 over the concatenation (4c → 2c).
    pub out: Conv,
}

impl Elan {
    /// `i` input channels, branch width `c`, output `2c`.
    pub fn new(i: usize, c: usize, device: &Device) -> Self {
        Self {
            a: Conv::new(i, c, 1, 1, device),
            b: Conv::new(i, c, 1, 1, device),
            b1: Conv::new(c, c, 3, 1, device),
            b2: Conv::new(c, c, 3, 1, device),
            out: Conv::new(4 * c, 2 * c, 1, 1, device),
        }
    }

    /// The inference form of every convolution.
    pub fn fold(&mut self) {
        for c in [
            &mut self.a,
            &mut self.b,
            &mut self.b1,
            &mut self.b2,
            &mut self.out,
        ] {
            c.fold();
        }
    }

    /// Applies the block.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let a = self.a.forward(x.clone());
        let b = self.b.forward(x);
        let b1 = self.b1.forward(b.clone());
        let b2 = self.b2.forward(b1.clone());
        self.out.forward(Tensor::cat(vec![b2, b1, b, a], 1))
    }
}

fn pool(k: usize, s: usize) -> MaxPool2d {
    let p = if s == 1 { k / 2 } else { 0 };
    MaxPool2dConfig::new([k, k])
        .with_strides([s, s])
        .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
        .init()
}

/// The 2x2 stride-2 max-pool between backbone stages (the reference's `MP`).
pub fn downsample() -> MaxPool2d {
    pool(2, 2)
}

/// SPP-CSP of YOLOv7-tiny: a 1x1 shortcut, and a 1x1 into max-pools of 5, 9 and 13 (stride 1)
/// whose concatenation is reduced and joined with the shortcut.
#[derive(Module, Debug)]
pub struct SppCsp {
    /// 1x1 shortcut branch.
    pub shortcut: Conv,
    /// 1x1 into the pools.
    pub reduce: Conv,
    /// 1x1 over [pool13, pool9, pool5, reduce].
    pub pooled: Conv,
    /// 1x1 over [pooled, shortcut].
    pub out: Conv,
    pools: Vec<MaxPool2d>,
}

impl SppCsp {
    /// `i` input channels, `c` channels out.
    pub fn new(i: usize, c: usize, device: &Device) -> Self {
        Self {
            shortcut: Conv::new(i, c, 1, 1, device),
            reduce: Conv::new(i, c, 1, 1, device),
            pooled: Conv::new(4 * c, c, 1, 1, device),
            out: Conv::new(2 * c, c, 1, 1, device),
            pools: [5, 9, 13].iter().map(|&k| pool(k, 1)).collect(),
        }
    }

    /// The inference form of every convolution.
    pub fn fold(&mut self) {
        let convs = [
            &mut self.shortcut,
            &mut self.reduce,
            &mut self.pooled,
            &mut self.out,
        ];
        for c in convs {
            c.fold();
        }
    }

    /// Applies the block.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let shortcut = self.shortcut.forward(x.clone());
        let r = self.reduce.forward(x);
        let mut parts: Vec<Tensor<4>> = self
            .pools
            .iter()
            .rev()
            .map(|p| gazeflow_nn::pool::max_pool(p, r.clone()))
            .collect();
        parts.push(r);
        let pooled = self.pooled.forward(Tensor::cat(parts, 1));
        self.out.forward(Tensor::cat(vec![pooled, shortcut], 1))
    }
}
