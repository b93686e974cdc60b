//! The agent: a ResNet encoder (the one of `gazeflow-nn`, torchvision's layout), global
//! average pooling, an embedding, fully connected layers with ReLU, and a linear head to
//! (steering, speed) in training units.

use crate::config::PolicyConfig;
use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};
use gazeflow_nn::resnet::ResNet;

/// Encoder, embedding, hidden layers and head.
#[derive(Module, Debug)]
pub struct PolicyModel {
    /// ResNet features; only the last stage is used.
    pub encoder: ResNet,
    /// Pooled features to the embedding.
    pub embedding: Linear,
    /// Fully connected layers after the embedding.
    pub fc: Vec<Linear>,
    /// To the two outputs.
    pub head: Linear,
}

impl PolicyModel {
    /// A freshly initialised policy (torchvision's initialisation for the encoder, burn's
    /// Kaiming-uniform for the linear layers, as PyTorch's `nn.Linear`).
    pub fn new(cfg: &PolicyConfig, device: &Device) -> Self {
        let mut width = cfg.embedding;
        let fc = cfg
            .hidden
            .iter()
            .map(|&n| {
                let layer = LinearConfig::new(width, n).init(device);
                width = n;
                layer
            })
            .collect();
        Self {
            encoder: ResNet::new(cfg.depth, cfg.width, device),
            embedding: LinearConfig::new(cfg.encoder_channels(), cfg.embedding).init(device),
            fc,
            head: LinearConfig::new(width, 2).init(device),
        }
    }

    /// The inference form: the encoder's batch norms folded into their convolutions (the
    /// same outputs, fewer operations; see [`gazeflow_nn::fold`]). Not for training.
    pub fn fold(mut self) -> Self {
        self.encoder.fold();
        self
    }

    /// Trainable parameters, as PyTorch counts them.
    pub fn trainable_params(&self) -> usize {
        gazeflow_nn::params::trainable_params(self)
    }

    /// `[N, 3, H, W]` normalised images to `[N, 2]` (steering, speed) in training units.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let [.., f5] = self.encoder.forward(x);
        let [n, c, _, _] = f5.dims();
        let pooled = f5.mean_dim(3).mean_dim(2).reshape([n, c]);
        let y = relu(self.embedding.forward(pooled));
        let y = self.fc.iter().fold(y, |y, l| relu(l.forward(y)));
        self.head.forward(y)
    }
}
