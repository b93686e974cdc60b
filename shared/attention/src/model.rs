//! The attention model: ResNet encoder, U-Net++ decoder with scSE, a 3x3 head to one channel
//! of logits (the attention map before clamping to 0..1), and optionally a learned centre
//! prior added to them.

use crate::config::ModelConfig;
use crate::unetpp::Decoder;
use burn::module::{Module, Param};
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{Initializer, PaddingConfig2d};
use burn::tensor::module::interpolate;
use burn::tensor::ops::{InterpolateMode, InterpolateOptions};
use burn::tensor::{Device, Tensor};
use gazeflow_nn::resnet::ResNet;

/// Encoder, decoder and head; field names follow smp (`encoder`, `decoder`,
/// `segmentation_head`) so imported checkpoints map onto it by rule.
#[derive(Module, Debug)]
pub struct AttentionModel {
    /// ResNet features.
    pub encoder: ResNet,
    /// U-Net++ decoder.
    pub decoder: Decoder,
    /// 3x3 convolution to one channel, with bias.
    pub segmentation_head: Conv2d,
    /// `[1, 1, H, W]` added to the head's output (resized when the input size differs).
    pub centre_prior: Option<Param<Tensor<4>>>,
}

impl AttentionModel {
    /// A freshly initialised model (smp's initialisation: Kaiming for the decoder, Xavier for
    /// the head, zero biases; torchvision's for the encoder).
    pub fn new(cfg: &ModelConfig, device: &Device) -> Self {
        let enc = cfg.encoder_channels();
        let last = cfg.decoder[4];
        let mut head = Conv2dConfig::new([last, 1], [3, 3])
            .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
            .with_initializer(Initializer::XavierUniform { gain: 1.0 })
            .init(device);
        head.bias = Some(Param::from_tensor(Tensor::zeros([1], device)));
        Self {
            encoder: ResNet::new(cfg.depth, cfg.width, device),
            decoder: Decoder::new(enc, cfg.decoder, cfg.scse, device),
            segmentation_head: head,
            centre_prior: cfg
                .prior
                .map(|[h, w]| Param::from_tensor(Tensor::zeros([1, 1, h, w], device))),
        }
    }

    /// The inference form: every batch norm folded into its convolution (the same map, fewer
    /// operations; see [`gazeflow_nn::fold`]). Not for training: the norms are gone.
    pub fn fold(mut self) -> Self {
        self.encoder.fold();
        self.decoder.fold();
        self
    }

    /// Sets the centre prior to `map` (`width` x `height` values in 0..1, the mean training
    /// target) inside a `padded` (width, height) prior, zero beyond it; a model without a
    /// prior is left as it is. Training starts from there, so the network begins as good as
    /// the centre bias.
    pub fn with_centre_prior(
        mut self,
        map: &[f32],
        (width, height): (usize, usize),
        (pw, ph): (usize, usize),
    ) -> Self {
        let Some(prior) = &self.centre_prior else {
            return self;
        };
        let device = prior.val().device();
        let mut values = vec![0.0f32; ph * pw];
        for y in 0..height.min(ph) {
            for x in 0..width.min(pw) {
                values[y * pw + x] = map.get(y * width + x).copied().unwrap_or(0.0);
            }
        }
        self.centre_prior = Some(Param::from_tensor(Tensor::from_data(
            burn::tensor::TensorData::new(values, [1, 1, ph, pw]),
            &device,
        )));
        self
    }

    /// Trainable parameters, as PyTorch counts them (burn's `num_params` adds the batch
    /// norms' running statistics).
    pub fn trainable_params(&self) -> usize {
        gazeflow_nn::params::trainable_params(self)
    }

    /// `[N, 3, H, W]` normalised images (H, W multiples of 32) to `[N, 1, H, W]` logits.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let features = self.encoder.forward(x);
        let y = self
            .segmentation_head
            .forward(self.decoder.forward(features));
        let Some(prior) = &self.centre_prior else {
            return y;
        };
        let [n, _, h, w] = y.dims();
        let mut p = prior.val();
        if p.dims()[2..] != [h, w] {
            p = interpolate(
                p,
                InterpolateOptions::new(InterpolateMode::Bilinear).with_output_size([h, w]),
            );
        }
        y + p.expand([n, 1, h, w])
    }
}
