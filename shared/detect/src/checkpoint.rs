//! A detector's checkpoint: the shared format (`NAME.bpk` + its [`DetectorConfig`] as
//! `NAME.json`), or a reference `state_dict` as `NAME.safetensors` with the same JSON beside it
//! ([`crate::import`]). The configuration is checked before a network is built from it, so a
//! hand-edited or foreign file gives an error instead of a panic or an absurd allocation.

use crate::import::{load_reference, ImportError};
use crate::{Detector, DetectorConfig};
use burn::tensor::Device;
use gazeflow_nn::checkpoint::{config_path, CheckpointError};
use std::path::Path;

/// Why a detector could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The record or its configuration.
    #[error(transparent)]
    Format(#[from] CheckpointError),
    /// A safetensors file in the reference's names.
    #[error(transparent)]
    Import(#[from] ImportError),
}

/// Writes `model` and `cfg`.
pub fn save(model: &Detector, cfg: &DetectorConfig, path: &Path) -> Result<(), CheckpointError> {
    gazeflow_nn::checkpoint::save(model, cfg, path)
}

/// Reads a detector and its configuration onto `device`.
pub fn load(path: &Path, device: &Device) -> Result<(Detector, DetectorConfig), LoadError> {
    let cfg: DetectorConfig = gazeflow_nn::checkpoint::load_config(path)?;
    cfg.validate().map_err(|e| CheckpointError::Config {
        path: config_path(path).display().to_string(),
        reason: e.to_string(),
    })?;
    if path.extension().is_some_and(|e| e == "safetensors") {
        let mut model = Detector::new(&cfg, device);
        load_reference(&mut model, path)?;
        return Ok((model, cfg));
    }
    Ok(gazeflow_nn::checkpoint::load(
        path,
        |c: &DetectorConfig| Detector::new(c, device),
    )?)
}
