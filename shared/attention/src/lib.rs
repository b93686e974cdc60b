//! The paper's attention model: a U-Net++ (segmentation_models_pytorch's layout) with scSE
//! attention in the decoder over a ResNet18 or ResNet34 encoder, predicting the human attention
//! map from a camera frame. One crate for training and inference so both build the same network
//! from the same [`config::ModelConfig`]; it runs on any burn device (Flex on the CPU, wgpu on a
//! GPU with the `wgpu` feature), and the same weights load on each.

pub mod backend;
pub mod checkpoint;
pub mod config;
pub mod examples;
pub mod import;
pub mod input;
pub mod model;
pub mod predict;
pub mod scse;
pub mod train;
pub mod unetpp;
pub mod validation;

pub use burn::tensor::Device;
pub use config::ModelConfig;
pub use gazeflow_nn::resnet;
pub use model::AttentionModel;
