//! A detector's checkpoint: the shared format (`NAME.bpk` + its [`DetectorConfig`] as
//! `NAME.json`), with the configuration checked before a network is built from it, so a
//! hand-edited or foreign file gives an error instead of a panic or an absurd allocation.

use crate::{Detector, DetectorConfig};
use burn::tensor::Device;
use gazeflow_nn::checkpoint::CheckpointError;
use std::path::Path;

/// Writes `model` and `cfg`.
pub fn save(model: &Detector, cfg: &DetectorConfig, path: &Path) -> Result<(), CheckpointError> {
    gazeflow_nn::checkpoint::save(model, cfg, path)
}

/// Reads a detector and its configuration onto `device`.
pub fn load(path: &Path, device: &Device) -> Result<(Detector, DetectorConfig), CheckpointError> {
    let cfg: DetectorConfig = gazeflow_nn::checkpoint::load_config(path)?;
    cfg.validate().map_err(|e| CheckpointError::Config {
        path: gazeflow_nn::checkpoint::config_path(path)
            .display()
            .to_string(),
        reason: e.to_string(),
    })?;
    gazeflow_nn::checkpoint::load(path, |c: &DetectorConfig| Detector::new(c, device))
}
