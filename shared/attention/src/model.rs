//! The attention model: ResNet encoder, U-Net++ decoder with scSE, and a 3x3 head to one
//! channel of logits (the attention map before clamping to 0..1).

use crate::config::ModelConfig;
use crate::resnet::ResNet;
use crate::unetpp::Decoder;
use burn::module::{Module, Param};
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{Initializer, PaddingConfig2d};
use burn::tensor::{Device, Tensor};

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
        }
    }

    /// Trainable parameters, as PyTorch counts them (burn's `num_params` adds the batch
    /// norms' running statistics).
    pub fn trainable_params(&self) -> usize {
        self.num_params() - self.encoder.running_stats() - self.decoder.running_stats()
    }

    /// `[N, 3, H, W]` normalised images (H, W multiples of 32) to `[N, 1, H, W]` logits.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let features = self.encoder.forward(x);
        self.segmentation_head
            .forward(self.decoder.forward(features))
    }
}
