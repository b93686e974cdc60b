//! What every gazeflow model shares in burn, so the attention model, the detector and the
//! policy accept the same backend names, store their weights one way and augment their images
//! with one seeded generator:
//! - [`adamw`]: the one trainer of the models that learn with AdamW over examples (the
//!   attention model, the policy), each model's [`adamw::Recipe`] beside it;
//! - [`alloc`]: the C allocator told to keep freed memory (tensors are reused sizes);
//! - [`augment`]: flip and YOLOv7's HSV jitter, and the seeded generator (rand_pcg's PCG);
//! - [`backend`]: the burn device by name (flex on the CPU; wgpu on a GPU with the `wgpu`
//!   feature);
//! - [`checkpoint`]: a burn record with the model's configuration beside it as JSON;
//! - [`conv`]: the CPU's inference path for 1x1 and 3x3 convolutions (a gemm per tap, no im2col);
//! - [`host`]: tensors' buffers borrowed on the CPU backend, for those two paths;
//! - [`fold`]: batch norm folded into the convolution before it, the inference form;
//! - [`optimise`]: a model in training: its autodiff weights, burn's optimiser, the run's
//!   position, and the seeded epoch order;
//! - [`params`]: parameter counts as papers give them;
//! - [`pool`]: the CPU's inference path for max pooling (two passes of row-wise maxima);
//! - [`resnet`]: the ResNet encoder (torchvision's layout) of the attention model and the policy;
//! - [`stem`]: a stride-2 stem rewritten on a space-to-depth input, the inference form;
//! - [`schedule`]: warm-up + cosine learning rates and a run's position, for resuming;
//! - [`pytorch`]: weights from and to PyTorch `state_dict`s (safetensors), renamed per model.

pub mod adamw;
pub mod alloc;
pub mod augment;
pub mod backend;
pub mod checkpoint;
pub mod conv;
pub mod fold;
pub mod host;
pub mod optimise;
pub mod params;
pub mod pool;
pub mod pytorch;
pub mod resnet;
pub mod schedule;
pub mod stem;

pub use burn;
pub use burn::tensor::Device;
