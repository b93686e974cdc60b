//! The one checkpoint format of every model: burn's own record (`NAME.bpk`) with the model's
//! configuration beside it as JSON (`NAME.json`), so a checkpoint always rebuilds the network
//! it was trained as. Models add their own importers (PyTorch safetensors) on top.

use burn::module::Module;
use serde::{de::DeserializeOwned, Serialize};
use std::path::{Path, PathBuf};

/// Why a checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// A file or folder could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The configuration beside a record is missing or malformed.
    #[error("{path}: not a model configuration ({reason}); it belongs beside the .bpk record")]
    Config {
        /// The configuration file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// burn could not write or read the record (or its tensors do not fit the configuration).
    #[error("{path}: {source}")]
    Record {
        /// The record.
        path: String,
        /// burn's error.
        #[source]
        source: burn::store::RecordError,
    },
}

/// An optimiser's state file (momenta, for a resumed run) could not be written or read.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct OptimizerFileError {
    /// The file.
    pub path: String,
    /// burn's error.
    #[source]
    pub source: burn::store::RecordError,
}

impl OptimizerFileError {
    /// The error of `path` from burn's `source`.
    pub fn new(path: &Path, source: burn::store::RecordError) -> Self {
        Self {
            path: path.display().to_string(),
            source,
        }
    }
}

/// The configuration file of a record.
pub fn config_path(record: &Path) -> PathBuf {
    record.with_extension("json")
}

fn io(path: &Path, source: std::io::Error) -> CheckpointError {
    CheckpointError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Writes `model` to `path` (`.bpk`) and its configuration `cfg` beside it.
pub fn save<M: Module, C: Serialize>(
    model: &M,
    cfg: &C,
    path: &Path,
) -> Result<(), CheckpointError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    }
    let cfg_path = config_path(path);
    let text = serde_json::to_string_pretty(cfg).map_err(|e| CheckpointError::Config {
        path: cfg_path.display().to_string(),
        reason: e.to_string(),
    })?;
    std::fs::write(&cfg_path, text).map_err(|e| io(&cfg_path, e))?;
    model
        .clone()
        .save_file(path)
        .map_err(|source| CheckpointError::Record {
            path: path.display().to_string(),
            source,
        })
}

/// Reads the configuration beside the record `path`.
pub fn load_config<C: DeserializeOwned>(path: &Path) -> Result<C, CheckpointError> {
    let cfg_path = config_path(path);
    let bad = |reason: String| CheckpointError::Config {
        path: cfg_path.display().to_string(),
        reason,
    };
    let text = std::fs::read_to_string(&cfg_path).map_err(|e| bad(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| bad(e.to_string()))
}

/// Loads the record `path` into the network `build` makes from its configuration.
pub fn load<M: Module, C: DeserializeOwned>(
    path: &Path,
    build: impl FnOnce(&C) -> M,
) -> Result<(M, C), CheckpointError> {
    let cfg: C = load_config(path)?;
    let model = build(&cfg)
        .try_load_file(path)
        .map_err(|source| CheckpointError::Record {
            path: path.display().to_string(),
            source,
        })?;
    Ok((model, cfg))
}
