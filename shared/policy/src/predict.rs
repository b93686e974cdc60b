//! A frame and its attention points to a drive command: the path the node and the closed-loop
//! evaluation share with training (the same scaling, marks and normalisation).

use crate::config::{MarkSource, PolicyConfig};
use crate::examples::{planes, Example};
use crate::input::InputError;
use crate::model::PolicyModel;
use burn::tensor::{Device, Tensor, TensorData};
use gazeflow_msg::ImageView;

/// A loaded policy on its device.
pub struct Policy {
    model: PolicyModel,
    cfg: PolicyConfig,
    device: Device,
}

impl Policy {
    /// Wraps a model in its inference form (evaluation mode, batch norms folded) with its
    /// configuration.
    pub fn new(model: PolicyModel, cfg: PolicyConfig, device: &Device) -> Self {
        Self {
            model: burn::module::Module::valid(&model).fold(),
            cfg,
            device: device.clone(),
        }
    }

    /// Loads a checkpoint.
    pub fn load(
        path: &std::path::Path,
        device: &Device,
    ) -> Result<Self, crate::checkpoint::CheckpointError> {
        let (model, cfg) = crate::checkpoint::load(path, device)?;
        Ok(Self::new(model, cfg, device))
    }

    /// The configuration it was trained with.
    pub fn config(&self) -> &PolicyConfig {
        &self.cfg
    }

    /// Whether it needs the frame's attention points.
    pub fn wants_points(&self) -> bool {
        self.cfg.marks != MarkSource::None
    }

    /// (steering rad, speed m/s) for an RGB8 frame and its points in frame pixels; not
    /// clamped (the car's limits are the caller's).
    pub fn command(
        &self,
        frame: ImageView<'_>,
        points: &[(f32, f32)],
    ) -> Result<(f32, f32), InputError> {
        let ex = Example::from_frame(frame, points, (0.0, 0.0), &self.cfg)?;
        let [w, h] = self.cfg.input;
        let mut x = vec![0.0f32; 3 * w * h];
        planes(&ex, &self.cfg, &mut x);
        let x = Tensor::from_data(TensorData::new(x, [1, 3, h, w]), &self.device);
        let out: Vec<f32> = self
            .model
            .forward(x)
            .into_data()
            .try_to_vec::<f32>()
            .unwrap_or_default();
        let y = [
            out.first().copied().unwrap_or(0.0),
            out.get(1).copied().unwrap_or(0.0),
        ];
        Ok(self.cfg.output.denormalise(y))
    }
}
