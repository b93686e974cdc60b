//! YOLOv7-tiny (the reference's `cfg/training/yolov7-tiny.yaml`, layer numbers in the field
//! docs): backbone of ELAN-T stages to strides 8, 16, 32; SPP-CSP; a PAN neck (top-down with
//! nearest upsampling and 1x1 laterals, bottom-up with 3x3 stride-2 convolutions); 3x3
//! convolutions to 128/256/512 channels; and IDetect heads (1x1 convolution between the
//! implicit add and multiply terms) with 3 anchors x (4 box + 1 objectness + classes).

use crate::blocks::{downsample, Conv, Elan, SppCsp};
use crate::config::{DetectorConfig, ANCHORS_PER_LEVEL, STRIDES};
use burn::module::{Module, Param};
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::MaxPool2d;
use burn::tensor::module::interpolate;
use burn::tensor::ops::{InterpolateMode, InterpolateOptions};
use burn::tensor::{Device, Distribution, Tensor, TensorData};
use gazeflow_nn::pool::max_pool;
use gazeflow_nn::stem::SpaceToDepth;

/// One detection level's head: `x + implicit_add`, a 1x1 convolution with bias to
/// `3 * (5 + classes)` channels, then `* implicit_mul` (the reference's IDetect).
#[derive(Module, Debug)]
pub struct Head {
    /// `[1, c, 1, 1]`, initialised N(0, 0.02).
    pub implicit_add: Param<Tensor<4>>,
    /// The prediction convolution.
    pub conv: Conv2d,
    /// `[1, 3 * outputs, 1, 1]`, initialised N(1, 0.02).
    pub implicit_mul: Param<Tensor<4>>,
}

impl Head {
    fn new(c: usize, cfg: &DetectorConfig, stride: usize, device: &Device) -> Self {
        let no = cfg.outputs_per_anchor();
        let out = ANCHORS_PER_LEVEL * no;
        let mut conv = Conv2dConfig::new([c, out], [1, 1]).init(device);
        // The reference's bias prior: about 8 objects per 640x640 image, classes 0.6 / (nc - 0.99).
        let cells = (640.0 / stride as f64).powi(2);
        let obj = (8.0 / cells).ln();
        let cls = (0.6 / (cfg.classes as f64 - 0.99).max(0.01)).ln();
        if let Some(bias) = conv.bias.take() {
            let mut b: Vec<f32> = bias
                .val()
                .into_data()
                .try_to_vec::<f32>()
                .unwrap_or_else(|_| vec![0.0; out]);
            for a in 0..ANCHORS_PER_LEVEL {
                b[a * no + 4] += obj as f32;
                for k in 5..no {
                    b[a * no + k] += cls as f32;
                }
            }
            conv.bias = Some(Param::from_tensor(Tensor::from_data(
                TensorData::new(b, [out]),
                device,
            )));
        }
        Self {
            implicit_add: Param::from_tensor(Tensor::random(
                [1, c, 1, 1],
                Distribution::Normal(0.0, 0.02),
                device,
            )),
            conv,
            implicit_mul: Param::from_tensor(Tensor::random(
                [1, out, 1, 1],
                Distribution::Normal(1.0, 0.02),
                device,
            )),
        }
    }

    fn forward(&self, x: Tensor<4>, outputs: usize) -> Tensor<5> {
        let y = self.conv.forward(x + self.implicit_add.val()) * self.implicit_mul.val();
        let [n, _, h, w] = y.dims();
        y.reshape([n, ANCHORS_PER_LEVEL, outputs, h, w])
            .permute([0, 1, 3, 4, 2])
    }
}

/// The backbone: stem to stride 4, then ELAN-T stages at strides 4, 8, 16, 32.
#[derive(Module, Debug)]
pub struct Backbone {
    /// Layer 0: 3x3 stride 2 (the only layer that sees the input channels).
    pub stem1: Conv,
    /// Layer 1: 3x3 stride 2.
    pub stem2: Conv,
    /// Layers 2-7 (stride 4).
    pub stage1: Elan,
    /// Layers 9-14 (stride 8, P3).
    pub stage2: Elan,
    /// Layers 16-21 (stride 16, P4).
    pub stage3: Elan,
    /// Layers 23-28 (stride 32, P5).
    pub stage4: Elan,
    pool: MaxPool2d,
    /// The stem's input rearrangement once the stem is rewritten (the inference form).
    #[module(skip)]
    stem_s2d: Option<SpaceToDepth>,
}

impl Backbone {
    fn new(cfg: &DetectorConfig, device: &Device) -> Self {
        let c = |n| cfg.ch(n);
        Self {
            stem1: Conv::new(cfg.in_channels, c(32), 3, 2, device),
            stem2: Conv::new(c(32), c(64), 3, 2, device),
            stage1: Elan::new(c(64), c(32), device),
            stage2: Elan::new(c(64), c(64), device),
            stage3: Elan::new(c(128), c(128), device),
            stage4: Elan::new(c(256), c(256), device),
            pool: downsample(),
            stem_s2d: None,
        }
    }

    fn fold(&mut self) {
        self.stem1.fold();
        let stem = &mut self.stem1;
        if let Some(s2d) = SpaceToDepth::rewrite_in_place(&mut stem.conv, stem.bn.as_ref()) {
            self.stem_s2d = Some(s2d);
        }
        self.stem2.fold();
        for stage in [
            &mut self.stage1,
            &mut self.stage2,
            &mut self.stage3,
            &mut self.stage4,
        ] {
            stage.fold();
        }
    }

    /// P3, P4, P5.
    fn forward(&self, x: Tensor<4>) -> [Tensor<4>; 3] {
        let x = match &self.stem_s2d {
            Some(s2d) => s2d.arrange(x),
            None => x,
        };
        let x = self
            .stage1
            .forward(self.stem2.forward(self.stem1.forward(x)));
        let p3 = self.stage2.forward(max_pool(&self.pool, x));
        let p4 = self.stage3.forward(max_pool(&self.pool, p3.clone()));
        let p5 = self.stage4.forward(max_pool(&self.pool, p4.clone()));
        [p3, p4, p5]
    }
}

/// SPP-CSP and the PAN neck, with the output convolutions of each level.
#[derive(Module, Debug)]
pub struct Neck {
    /// Layers 29-37.
    pub spp: SppCsp,
    /// Layer 38: 1x1 before the first upsampling.
    pub up4: Conv,
    /// Layer 40: 1x1 lateral from P4.
    pub lateral4: Conv,
    /// Layers 42-47.
    pub top4: Elan,
    /// Layer 48: 1x1 before the second upsampling.
    pub up3: Conv,
    /// Layer 50: 1x1 lateral from P3.
    pub lateral3: Conv,
    /// Layers 52-57 (the stride-8 features).
    pub top3: Elan,
    /// Layer 58: 3x3 stride 2 from stride 8 to 16.
    pub down4: Conv,
    /// Layers 60-65 (the stride-16 features).
    pub bottom4: Elan,
    /// Layer 66: 3x3 stride 2 from stride 16 to 32.
    pub down5: Conv,
    /// Layers 68-73 (the stride-32 features).
    pub bottom5: Elan,
    /// Layers 74-76: 3x3 to 128, 256, 512 channels.
    pub outputs: Vec<Conv>,
}

fn up2(x: Tensor<4>) -> Tensor<4> {
    let [_, _, h, w] = x.dims();
    interpolate(
        x,
        InterpolateOptions::new(InterpolateMode::Nearest).with_output_size([2 * h, 2 * w]),
    )
}

impl Neck {
    fn new(cfg: &DetectorConfig, device: &Device) -> Self {
        let c = |n| cfg.ch(n);
        Self {
            spp: SppCsp::new(c(512), c(256), device),
            up4: Conv::new(c(256), c(128), 1, 1, device),
            lateral4: Conv::new(c(256), c(128), 1, 1, device),
            top4: Elan::new(c(256), c(64), device),
            up3: Conv::new(c(128), c(64), 1, 1, device),
            lateral3: Conv::new(c(128), c(64), 1, 1, device),
            top3: Elan::new(c(128), c(32), device),
            down4: Conv::new(c(64), c(128), 3, 2, device),
            bottom4: Elan::new(c(256), c(64), device),
            down5: Conv::new(c(128), c(256), 3, 2, device),
            bottom5: Elan::new(c(512), c(128), device),
            outputs: vec![
                Conv::new(c(64), c(128), 3, 1, device),
                Conv::new(c(128), c(256), 3, 1, device),
                Conv::new(c(256), c(512), 3, 1, device),
            ],
        }
    }

    fn fold(&mut self) {
        self.spp.fold();
        let convs = [
            &mut self.up4,
            &mut self.lateral4,
            &mut self.up3,
            &mut self.lateral3,
            &mut self.down4,
            &mut self.down5,
        ];
        convs
            .into_iter()
            .chain(&mut self.outputs)
            .for_each(Conv::fold);
        let elans = [
            &mut self.top4,
            &mut self.top3,
            &mut self.bottom4,
            &mut self.bottom5,
        ];
        elans.into_iter().for_each(Elan::fold);
    }

    fn forward(&self, [p3, p4, p5]: [Tensor<4>; 3]) -> Vec<Tensor<4>> {
        let s5 = self.spp.forward(p5);
        let t4 = self.top4.forward(Tensor::cat(
            vec![self.lateral4.forward(p4), up2(self.up4.forward(s5.clone()))],
            1,
        ));
        let t3 = self.top3.forward(Tensor::cat(
            vec![self.lateral3.forward(p3), up2(self.up3.forward(t4.clone()))],
            1,
        ));
        let b4 = self
            .bottom4
            .forward(Tensor::cat(vec![self.down4.forward(t3.clone()), t4], 1));
        let b5 = self
            .bottom5
            .forward(Tensor::cat(vec![self.down5.forward(b4.clone()), s5], 1));
        self.outputs
            .iter()
            .zip([t3, b4, b5])
            .map(|(conv, x)| conv.forward(x))
            .collect()
    }
}

/// The whole detector.
#[derive(Module, Debug)]
pub struct Detector {
    /// Stem and ELAN-T stages.
    pub backbone: Backbone,
    /// SPP-CSP, PAN and the output convolutions.
    pub neck: Neck,
    /// One IDetect head per level (strides 8, 16, 32).
    pub heads: Vec<Head>,
    outputs: usize,
}

impl Detector {
    /// A freshly initialised detector for `cfg` (burn's default initialisation, the
    /// reference's head biases).
    pub fn new(cfg: &DetectorConfig, device: &Device) -> Self {
        let heads = [128, 256, 512]
            .iter()
            .zip(STRIDES)
            .map(|(&c, s)| Head::new(cfg.ch(c), cfg, s, device))
            .collect();
        Self {
            backbone: Backbone::new(cfg, device),
            neck: Neck::new(cfg, device),
            heads,
            outputs: cfg.outputs_per_anchor(),
        }
    }

    /// Raw predictions per level, `[n, 3, h, w, 5 + classes]` at strides 8, 16, 32 (logits;
    /// [`crate::decode`] turns them into boxes).
    pub fn forward(&self, x: Tensor<4>) -> Vec<Tensor<5>> {
        let features = self.neck.forward(self.backbone.forward(x));
        self.heads
            .iter()
            .zip(features)
            .map(|(h, f)| h.forward(f, self.outputs))
            .collect()
    }

    /// The inference form: every batch norm folded into its convolution (the same boxes,
    /// fewer operations; see [`gazeflow_nn::fold`]). Not for training: the norms are gone.
    pub fn fold(mut self) -> Self {
        self.backbone.fold();
        self.neck.fold();
        self
    }

    /// Trainable values, as PyTorch's `parameters()` counts them.
    pub fn trainable_params(&self) -> usize {
        gazeflow_nn::params::trainable_params(self)
    }
}
