//! The paper's imitation policy: an end-to-end agent from a camera frame to steering and speed.
//! A ResNet18 encoder (`gazeflow-nn`'s, shared with the attention model), an embedding and
//! fully connected layers; with Agent+Att the frame's attention points are drawn into the
//! image as marks (no fourth channel), as the paper does. One crate for training, the node and
//! the closed-loop evaluation, so all three prepare a frame the same way:
//! - [`config`]: presets (`paper`, `small`), the marks, the output scaling;
//! - [`input`]: frame scaling, marks, normalisation, the peaks of a predicted map;
//! - [`model`]: the network; [`checkpoint`]: the shared format;
//! - [`examples`]: examples, label-true augmentation, batches, budget subsets;
//! - [`train`]: the recipe and a resumable trainer; [`predict`]: frame → command.

pub mod checkpoint;
pub mod config;
pub mod examples;
pub mod input;
pub mod model;
pub mod predict;
pub mod train;

pub use burn::tensor::Device;
pub use config::{ConfigError, MarkSource, PolicyConfig};
pub use model::PolicyModel;
pub use predict::Policy;
