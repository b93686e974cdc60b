//! Policies on disk in the shared format (`gazeflow-nn`): `NAME.bpk` with its
//! [`PolicyConfig`] beside it as `NAME.json`, checked before a network is built from it.

use crate::config::PolicyConfig;
use crate::model::PolicyModel;
use burn::tensor::Device;
pub use gazeflow_nn::checkpoint::CheckpointError;
use std::path::Path;

/// Writes `model` and its configuration.
pub fn save(model: &PolicyModel, cfg: &PolicyConfig, path: &Path) -> Result<(), CheckpointError> {
    gazeflow_nn::checkpoint::save(model, cfg, path)
}

/// Reads a policy and its configuration.
pub fn load(path: &Path, device: &Device) -> Result<(PolicyModel, PolicyConfig), CheckpointError> {
    let cfg: PolicyConfig = gazeflow_nn::checkpoint::load_config(path)?;
    cfg.check().map_err(|e| CheckpointError::Config {
        path: gazeflow_nn::checkpoint::config_path(path)
            .display()
            .to_string(),
        reason: e.0,
    })?;
    gazeflow_nn::checkpoint::load(path, |c: &PolicyConfig| PolicyModel::new(c, device))
}
