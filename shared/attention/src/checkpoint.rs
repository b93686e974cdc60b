//! Checkpoints on disk: the format every gazeflow model shares (`gazeflow-nn`: burn's record
//! `NAME.bpk` with the configuration beside it as `NAME.json`), or an smp `state_dict` as
//! safetensors with a configuration named by the user.

use crate::config::ModelConfig;
use crate::import::{load_smp, ImportError};
use crate::model::AttentionModel;
use burn::tensor::Device;
use std::path::Path;

/// Why a checkpoint could not be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The record or its configuration could not be written or read.
    #[error(transparent)]
    Format(#[from] gazeflow_nn::checkpoint::CheckpointError),
    /// A PyTorch import failed.
    #[error(transparent)]
    Import(#[from] ImportError),
    /// A safetensors file needs a configuration.
    #[error("{0}: a safetensors checkpoint needs the model configuration (a preset)")]
    NeedsConfig(String),
}

pub use gazeflow_nn::checkpoint::config_path;

/// Writes `model` to `path` (`.bpk`) and its configuration beside it.
pub fn save(model: &AttentionModel, cfg: &ModelConfig, path: &Path) -> Result<(), CheckpointError> {
    Ok(gazeflow_nn::checkpoint::save(model, cfg, path)?)
}

/// Loads a checkpoint: a `.bpk` record with its `.json` configuration, or a `.safetensors`
/// smp `state_dict` for the configuration `preset`.
pub fn load(
    path: &Path,
    preset: Option<&ModelConfig>,
    device: &Device,
) -> Result<(AttentionModel, ModelConfig), CheckpointError> {
    if path.extension().is_some_and(|e| e == "safetensors") {
        let cfg = preset
            .cloned()
            .ok_or_else(|| CheckpointError::NeedsConfig(path.display().to_string()))?;
        let mut model = AttentionModel::new(&cfg, device);
        load_smp(&mut model, path)?;
        return Ok((model, cfg));
    }
    Ok(gazeflow_nn::checkpoint::load(path, |cfg: &ModelConfig| {
        AttentionModel::new(cfg, device)
    })?)
}
