//! Concurrent spatial and channel squeeze-and-excitation (scSE, Roy et al. 2018), as smp applies
//! it in every U-Net++ decoder block: `x * sigmoid(W2 relu(W1 gap(x))) + x * sigmoid(conv1x1(x))`.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::{Device, Tensor};

/// Channel reduction of the squeeze branch.
pub const REDUCTION: usize = 16;

/// One scSE block over `channels`.
#[derive(Module, Debug)]
pub struct Scse {
    /// Channel squeeze: C -> C/16 (1x1, bias).
    pub cse_reduce: Conv2d,
    /// Channel excitation: C/16 -> C (1x1, bias).
    pub cse_expand: Conv2d,
    /// Spatial gate: C -> 1 (1x1, bias).
    pub sse: Conv2d,
}

impl Scse {
    /// A block with PyTorch's default initialisation (as smp leaves it).
    pub fn new(channels: usize, device: &Device) -> Self {
        let hidden = (channels / REDUCTION).max(1);
        let c1 = |i, o| Conv2dConfig::new([i, o], [1, 1]).init(device);
        Self {
            cse_reduce: c1(channels, hidden),
            cse_expand: c1(hidden, channels),
            sse: c1(channels, 1),
        }
    }

    /// Applies both gates and adds them.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let [n, c, _, _] = x.dims();
        let gap = x.clone().mean_dim(3).mean_dim(2).reshape([n, c, 1, 1]);
        let cse = sigmoid(self.cse_expand.forward(relu(self.cse_reduce.forward(gap))));
        let sse = sigmoid(self.sse.forward(x.clone()));
        x.clone() * cse + x * sse
    }
}
