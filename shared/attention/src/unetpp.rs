//! The U-Net++ decoder (Zhou et al. 2018) exactly as segmentation_models_pytorch builds it: nodes
//! x_{depth}_{layer} on nested dense skip paths, each a decoder block (nearest 2x upsampling,
//! concatenation with its skips, scSE, two 3x3 conv-BN-ReLU, scSE).

use crate::scse::Scse;
use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, Initializer, PaddingConfig2d};
use burn::tensor::module::interpolate;
use burn::tensor::ops::{InterpolateMode, InterpolateOptions};
use burn::tensor::{Device, Tensor};
use gazeflow_nn::conv::Activation;
use gazeflow_nn::fold::{conv_bn_act, fold};

/// A 3x3 convolution without bias, batch norm and ReLU (smp's `Conv2dReLU`).
#[derive(Module, Debug)]
pub struct ConvBnRelu {
    /// The convolution.
    pub conv: Conv2d,
    /// Its batch norm (`None` once folded into the convolution).
    pub bn: Option<BatchNorm>,
}

impl ConvBnRelu {
    fn new(i: usize, o: usize, device: &Device) -> Self {
        Self {
            conv: Conv2dConfig::new([i, o], [3, 3])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .with_bias(false)
                // smp: kaiming-uniform, fan-in, ReLU gain.
                .with_initializer(Initializer::KaimingUniform {
                    gain: std::f64::consts::SQRT_2,
                    fan_out_only: false,
                })
                .init(device),
            bn: Some(BatchNormConfig::new(o).init(device)),
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        conv_bn_act(&self.conv, self.bn.as_ref(), x, Activation::Relu)
    }

    fn fold(&mut self) {
        fold(&mut self.conv, &mut self.bn);
    }
}

/// One node of the decoder.
#[derive(Module, Debug)]
pub struct DecoderBlock {
    /// scSE over the concatenated input (built for the last node too, where smp never applies
    /// it, so smp checkpoints load without gaps).
    pub attention1: Option<Scse>,
    /// First conv (input + skips -> out).
    pub conv1: ConvBnRelu,
    /// Second conv (out -> out).
    pub conv2: ConvBnRelu,
    /// scSE over the output.
    pub attention2: Option<Scse>,
}

impl DecoderBlock {
    fn new(i: usize, skip: usize, o: usize, scse: bool, device: &Device) -> Self {
        Self {
            attention1: scse.then(|| Scse::new(i + skip, device)),
            conv1: ConvBnRelu::new(i + skip, o, device),
            conv2: ConvBnRelu::new(o, o, device),
            attention2: scse.then(|| Scse::new(o, device)),
        }
    }

    fn forward(&self, x: Tensor<4>, skips: Option<Tensor<4>>) -> Tensor<4> {
        let x = interpolate(
            x,
            InterpolateOptions::new(InterpolateMode::Nearest).with_scale_factor([2.0, 2.0]),
        );
        let x = match skips {
            Some(s) => {
                let x = Tensor::cat(vec![x, s], 1);
                match &self.attention1 {
                    Some(a) => a.forward(x),
                    None => x,
                }
            }
            None => x,
        };
        let x = self.conv2.forward(self.conv1.forward(x));
        match &self.attention2 {
            Some(a) => a.forward(x),
            None => x,
        }
    }
}

/// Node names in the order the blocks are stored (smp's `decoder.blocks.x_d_l`).
pub const NODES: [&str; 11] = [
    "x_0_0", "x_0_1", "x_1_1", "x_0_2", "x_1_2", "x_2_2", "x_0_3", "x_1_3", "x_2_3", "x_3_3",
    "x_0_4",
];

fn slot(depth: usize, layer: usize) -> usize {
    if layer == 4 {
        return 10;
    }
    // Layers 0..3 hold 1, 2, 3, 4 nodes.
    layer * (layer + 1) / 2 + depth
}

/// Input, skip and output channels of every node, computed as smp does from the encoder's
/// channels (f0..f5) and the decoder widths.
pub fn node_channels(encoder: [usize; 6], decoder: [usize; 5]) -> [(usize, usize, usize); 11] {
    // Encoder features without f0, deepest first.
    let enc = [encoder[5], encoder[4], encoder[3], encoder[2], encoder[1]];
    let in_ch = [enc[0], decoder[0], decoder[1], decoder[2], decoder[3]];
    let skip = [enc[1], enc[2], enc[3], enc[4], 0];
    let mut out = [(0, 0, 0); 11];
    for layer in 0..4 {
        for depth in 0..=layer {
            out[slot(depth, layer)] = if depth == 0 {
                (in_ch[layer], skip[layer] * (layer + 1), decoder[layer])
            } else {
                (
                    skip[layer - 1],
                    skip[layer] * (layer + 1 - depth),
                    skip[layer],
                )
            };
        }
    }
    out[10] = (in_ch[4], 0, decoder[4]);
    out
}

/// The decoder.
#[derive(Module, Debug)]
pub struct Decoder {
    /// Blocks in [`NODES`] order.
    pub blocks: Vec<DecoderBlock>,
}

impl Decoder {
    /// A decoder for the given encoder channels and decoder widths.
    pub fn new(encoder: [usize; 6], decoder: [usize; 5], scse: bool, device: &Device) -> Self {
        let blocks = node_channels(encoder, decoder)
            .iter()
            .map(|&(i, s, o)| DecoderBlock::new(i, s, o, scse, device))
            .collect();
        Self { blocks }
    }

    /// The inference form: every batch norm folded into its convolution.
    pub fn fold(&mut self) {
        for b in &mut self.blocks {
            b.conv1.fold();
            b.conv2.fold();
        }
    }

    /// Encoder features f1..f5 in, the last node's output (full input resolution) out.
    pub fn forward(&self, features: [Tensor<4>; 5]) -> Tensor<4> {
        let [f1, f2, f3, f4, f5] = features;
        // Deepest first, as smp indexes them.
        let feats = [f5, f4, f3, f2, f1];
        let mut dense: Vec<Option<Tensor<4>>> = vec![None; 11];
        let get = |dense: &[Option<Tensor<4>>], d: usize, l: usize| {
            dense[slot(d, l)]
                .clone()
                .expect("decoder nodes run in dependency order")
        };
        for layer in 0..4 {
            for depth in 0..(4 - layer) {
                let out = if layer == 0 {
                    self.blocks[slot(depth, depth)]
                        .forward(feats[depth].clone(), Some(feats[depth + 1].clone()))
                } else {
                    let l = depth + layer;
                    let mut cat: Vec<Tensor<4>> =
                        ((depth + 1)..=l).map(|idx| get(&dense, idx, l)).collect();
                    cat.push(feats[l + 1].clone());
                    self.blocks[slot(depth, l)]
                        .forward(get(&dense, depth, l - 1), Some(Tensor::cat(cat, 1)))
                };
                let l = depth + layer;
                dense[slot(depth, l)] = Some(out);
            }
        }
        self.blocks[10].forward(get(&dense, 0, 3), None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_channels_match_the_reference_table() {
        let ch = node_channels([3, 64, 64, 128, 256, 512], [256, 128, 64, 32, 16]);
        let want = [
            ("x_0_0", (512, 256, 256)),
            ("x_1_1", (256, 128, 128)),
            ("x_2_2", (128, 64, 64)),
            ("x_3_3", (64, 64, 64)),
            ("x_0_1", (256, 256, 128)),
            ("x_1_2", (128, 128, 64)),
            ("x_2_3", (64, 128, 64)),
            ("x_0_2", (128, 192, 64)),
            ("x_1_3", (64, 192, 64)),
            ("x_0_3", (64, 256, 32)),
            ("x_0_4", (32, 0, 16)),
        ];
        for (name, c) in want {
            let i = NODES.iter().position(|n| *n == name).expect("node");
            assert_eq!(ch[i], c, "{name}");
        }
    }
}
