//! The ResNet encoder (He et al. 2016; torchvision's layout, so smp checkpoints map onto it):
//! a 7x7 stride-2 stem, a 3x3 max-pool and four stages of basic blocks, giving features at
//! 1/2, 1/4, 1/8, 1/16 and 1/32 of the input size. One implementation for every model that
//! encodes an image with a ResNet (the attention model's encoder, the policy's).

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, Initializer, PaddingConfig2d};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

use crate::conv::Activation;
use crate::fold::{conv_bn, conv_bn_act, fold};
use crate::stem::SpaceToDepth;

/// Per-channel mean of ImageNet RGB (0..1): the input normalisation torchvision's and smp's
/// ResNets expect, so every model's input is scaled one way.
pub const MEAN: [f32; 3] = [0.485, 0.456, 0.406];
/// Per-channel standard deviation of ImageNet RGB (0..1).
pub const STD: [f32; 3] = [0.229, 0.224, 0.225];

/// How deep the encoder is: the paper's models use ResNet18 (policy, small attention model)
/// and ResNet34 (attention model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Depth {
    /// Basic blocks [2, 2, 2, 2].
    ResNet18,
    /// Basic blocks [3, 4, 6, 3] (smp's default encoder).
    ResNet34,
}

impl Depth {
    /// Basic blocks per stage.
    pub fn blocks(self) -> [usize; 4] {
        match self {
            Depth::ResNet18 => [2, 2, 2, 2],
            Depth::ResNet34 => [3, 4, 6, 3],
        }
    }
}

/// torchvision initialises ResNet convolutions with Kaiming-normal, fan-out, ReLU gain.
fn kaiming_out() -> Initializer {
    Initializer::KaimingNormal {
        gain: std::f64::consts::SQRT_2,
        fan_out_only: true,
    }
}

fn conv(i: usize, o: usize, k: usize, stride: usize, device: &Device) -> Conv2d {
    let p = k / 2;
    Conv2dConfig::new([i, o], [k, k])
        .with_stride([stride, stride])
        .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
        .with_bias(false)
        .with_initializer(kaiming_out())
        .init(device)
}

/// The 1x1 projection of a block that changes size or width.
#[derive(Module, Debug)]
pub struct Downsample {
    /// 1x1 convolution with the block's stride.
    pub conv: Conv2d,
    /// Its batch norm (`None` once folded into the convolution).
    pub bn: Option<BatchNorm>,
}

/// Two 3x3 convolutions with a residual connection.
#[derive(Module, Debug)]
pub struct BasicBlock {
    /// First 3x3 convolution (carries the stride).
    pub conv1: Conv2d,
    /// Its batch norm (`None` once folded).
    pub bn1: Option<BatchNorm>,
    /// Second 3x3 convolution.
    pub conv2: Conv2d,
    /// Its batch norm (`None` once folded).
    pub bn2: Option<BatchNorm>,
    /// Projection of the shortcut, when needed.
    pub downsample: Option<Downsample>,
}

impl BasicBlock {
    fn new(i: usize, o: usize, stride: usize, device: &Device) -> Self {
        let downsample = (stride != 1 || i != o).then(|| Downsample {
            conv: conv(i, o, 1, stride, device),
            bn: Some(BatchNormConfig::new(o).init(device)),
        });
        Self {
            conv1: conv(i, o, 3, stride, device),
            bn1: Some(BatchNormConfig::new(o).init(device)),
            conv2: conv(o, o, 3, 1, device),
            bn2: Some(BatchNormConfig::new(o).init(device)),
            downsample,
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let y = conv_bn_act(&self.conv1, self.bn1.as_ref(), x.clone(), Activation::Relu);
        let y = conv_bn(&self.conv2, self.bn2.as_ref(), y);
        let shortcut = match &self.downsample {
            Some(d) => conv_bn(&d.conv, d.bn.as_ref(), x),
            None => x,
        };
        relu(y + shortcut)
    }

    fn fold(&mut self) {
        fold(&mut self.conv1, &mut self.bn1);
        fold(&mut self.conv2, &mut self.bn2);
        if let Some(d) = &mut self.downsample {
            fold(&mut d.conv, &mut d.bn);
        }
    }
}

/// The encoder; field names follow torchvision (`conv1`, `bn1`, `layer1`..`layer4`).
#[derive(Module, Debug)]
pub struct ResNet {
    /// 7x7 stride-2 stem.
    pub conv1: Conv2d,
    /// Its batch norm (`None` once folded).
    pub bn1: Option<BatchNorm>,
    maxpool: MaxPool2d,
    /// Stage 1 (width w, 1/4).
    pub layer1: Vec<BasicBlock>,
    /// Stage 2 (2w, 1/8).
    pub layer2: Vec<BasicBlock>,
    /// Stage 3 (4w, 1/16).
    pub layer3: Vec<BasicBlock>,
    /// Stage 4 (8w, 1/32).
    pub layer4: Vec<BasicBlock>,
    /// The stem's input rearrangement once the stem is rewritten (the inference form).
    #[module(skip)]
    stem_s2d: Option<SpaceToDepth>,
}

impl ResNet {
    /// An encoder of the given depth whose stem and first stage have `width` channels.
    pub fn new(depth: Depth, width: usize, device: &Device) -> Self {
        let blocks = depth.blocks();
        let stage = |n: usize, i: usize, o: usize, stride: usize| -> Vec<BasicBlock> {
            (0..n)
                .map(|k| {
                    if k == 0 {
                        BasicBlock::new(i, o, stride, device)
                    } else {
                        BasicBlock::new(o, o, 1, device)
                    }
                })
                .collect()
        };
        let w = width;
        Self {
            conv1: conv(3, w, 7, 2, device),
            bn1: Some(BatchNormConfig::new(w).init(device)),
            maxpool: MaxPool2dConfig::new([3, 3])
                .with_strides([2, 2])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(),
            layer1: stage(blocks[0], w, w, 1),
            layer2: stage(blocks[1], w, 2 * w, 2),
            layer3: stage(blocks[2], 2 * w, 4 * w, 2),
            layer4: stage(blocks[3], 4 * w, 8 * w, 2),
            stem_s2d: None,
        }
    }

    /// Features f1..f5 (the input itself is f0 and not repeated here).
    pub fn forward(&self, x: Tensor<4>) -> [Tensor<4>; 5] {
        let run = |layer: &[BasicBlock], x: Tensor<4>| layer.iter().fold(x, |x, b| b.forward(x));
        let x = match &self.stem_s2d {
            Some(s2d) => s2d.arrange(x),
            None => x,
        };
        let f1 = conv_bn_act(&self.conv1, self.bn1.as_ref(), x, Activation::Relu);
        let f2 = run(
            &self.layer1,
            crate::pool::max_pool(&self.maxpool, f1.clone()),
        );
        let f3 = run(&self.layer2, f2.clone());
        let f4 = run(&self.layer3, f3.clone());
        let f5 = run(&self.layer4, f4.clone());
        [f1, f2, f3, f4, f5]
    }

    /// The inference form: every batch norm folded into its convolution (see [`crate::fold`])
    /// and the stem rewritten on a space-to-depth input (see [`crate::stem`]).
    pub fn fold(&mut self) {
        fold(&mut self.conv1, &mut self.bn1);
        if let Some(s2d) = SpaceToDepth::rewrite_in_place(&mut self.conv1, self.bn1.as_ref()) {
            self.stem_s2d = Some(s2d);
        }
        for block in [
            &mut self.layer1,
            &mut self.layer2,
            &mut self.layer3,
            &mut self.layer4,
        ]
        .into_iter()
        .flatten()
        {
            block.fold();
        }
    }
}
