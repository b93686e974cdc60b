//! Checkpoints on disk: burn's own record (`NAME.bpk`) with the model's configuration beside it
//! (`NAME.json`), so a checkpoint always rebuilds the network it was trained as; or an smp
//! `state_dict` as safetensors with a configuration named by the user.

use crate::config::ModelConfig;
use crate::import::{load_smp, ImportError};
use crate::model::AttentionModel;
use burn::module::Module;
use burn::tensor::Device;
use std::path::{Path, PathBuf};

/// Why a checkpoint could not be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// The configuration beside a record is missing or malformed.
    #[error("{path}: not a model configuration ({reason}); it belongs beside the .bpk record")]
    Config {
        /// The configuration file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// A PyTorch import failed.
    #[error(transparent)]
    Import(#[from] ImportError),
    /// A safetensors file needs a configuration.
    #[error("{0}: a safetensors checkpoint needs the model configuration (a preset)")]
    NeedsConfig(String),
}

/// The configuration file of a record.
pub fn config_path(record: &Path) -> PathBuf {
    record.with_extension("json")
}

/// Writes `model` to `path` (`.bpk`) and its configuration beside it.
pub fn save(model: &AttentionModel, cfg: &ModelConfig, path: &Path) -> Result<(), CheckpointError> {
    let io = |p: &Path, e: String| CheckpointError::Io {
        path: p.display().to_string(),
        reason: e,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e.to_string()))?;
    }
    let cfg_path = config_path(path);
    let text = serde_json::to_string_pretty(cfg).map_err(|e| io(&cfg_path, e.to_string()))?;
    std::fs::write(&cfg_path, text).map_err(|e| io(&cfg_path, e.to_string()))?;
    model
        .clone()
        .save_file(path)
        .map_err(|e| io(path, format!("{e:?}")))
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
    let cfg_path = config_path(path);
    let text = std::fs::read_to_string(&cfg_path).map_err(|e| CheckpointError::Config {
        path: cfg_path.display().to_string(),
        reason: e.to_string(),
    })?;
    let cfg: ModelConfig = serde_json::from_str(&text).map_err(|e| CheckpointError::Config {
        path: cfg_path.display().to_string(),
        reason: e.to_string(),
    })?;
    let model = AttentionModel::new(&cfg, device)
        .try_load_file(path)
        .map_err(|e| CheckpointError::Io {
            path: path.display().to_string(),
            reason: format!("{e:?}"),
        })?;
    Ok((model, cfg))
}
