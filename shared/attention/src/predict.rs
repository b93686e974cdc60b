//! One camera frame in, one attention map out: the inference path the node and the benchmarks
//! share (preprocess, forward, postprocess on one device).

use crate::config::ModelConfig;
use crate::input::{frame_to_input, output_to_mono8};
use crate::model::AttentionModel;
use burn::tensor::{Device, Tensor, TensorData};
use gazeflow_msg::ImageView;

/// Why a frame gave no map.
#[derive(Debug, thiserror::Error)]
pub enum PredictError {
    /// The frame is not RGB8, or the map's buffer is shorter than the frame.
    #[error("frame {w}x{h} ({bytes_per_pixel} bytes a pixel) cannot be the model's input for a {out}-byte map")]
    BadFrame {
        /// Width.
        w: usize,
        /// Height.
        h: usize,
        /// Bytes per pixel (RGB8: 3).
        bytes_per_pixel: usize,
        /// Bytes of map given.
        out: usize,
    },
    /// The backend failed.
    #[error("model output unreadable: {0}")]
    Backend(#[source] burn::tensor::DataError),
}

/// A model ready to predict on a device.
pub struct Predictor {
    model: AttentionModel,
    cfg: ModelConfig,
    device: Device,
}

impl Predictor {
    /// Wraps a loaded model in its inference form (evaluation mode, batch norms folded).
    pub fn new(model: AttentionModel, cfg: ModelConfig, device: Device) -> Self {
        Self {
            model: burn::module::Module::valid(&model).fold(),
            cfg,
            device,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &ModelConfig {
        &self.cfg
    }

    /// Predicts the map of an RGB8 frame into `out` (mono8, `w * h` bytes).
    pub fn predict(&self, frame: ImageView<'_>, out: &mut [u8]) -> Result<(), PredictError> {
        let (w, h) = frame.size();
        let plan = self.cfg.input.plan(w, h);
        let bad = || PredictError::BadFrame {
            w,
            h,
            bytes_per_pixel: frame.bytes_per_pixel(),
            out: out.len(),
        };
        if out.len() < w * h {
            return Err(bad());
        }
        let input = frame_to_input(&frame, &plan).ok_or_else(bad)?;
        let (pw, ph) = plan.padded;
        let x = Tensor::<4>::from_data(TensorData::new(input, [1, 3, ph, pw]), &self.device);
        let y: Vec<f32> = self
            .model
            .forward(x)
            .into_data()
            .try_to_vec()
            .map_err(PredictError::Backend)?;
        output_to_mono8(&y, w, h, &plan, out);
        Ok(())
    }
}
