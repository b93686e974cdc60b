//! Weights from and to PyTorch `state_dict`s saved as safetensors, for every model: burn's
//! store with PyTorch's conventions (batch-norm `weight`/`bias` are burn's `gamma`/`beta`) and
//! a model's own list of key renamings, applied in order. Each model documents its mapping
//! (the attention model: segmentation_models_pytorch; the detector: the YOLOv7 reference).

use burn::module::Module;
use burn::store::{BurnToPyTorchAdapter, ModuleSnapshot, PyTorchToBurnAdapter, SafetensorsStore};
use std::path::Path;

/// What an import matched.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImportReport {
    /// Tensors loaded.
    pub applied: usize,
    /// Tensors in the file the model has no place for (e.g. `num_batches_tracked`).
    pub unused: Vec<String>,
}

/// Why weights could not be moved.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file could not be read or written, or a tensor did not fit.
    #[error("{path}: {reason}")]
    Store {
        /// The file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// The file lacks tensors the model needs (another architecture or configuration).
    #[error("{path}: {count} tensors missing for this model configuration, e.g. {first}")]
    Missing {
        /// The file.
        path: String,
        /// How many.
        count: usize,
        /// The first missing one (our name).
        first: String,
    },
}

/// Loads the safetensors `path` into `model`, the file's keys renamed by `remap` (regex,
/// replacement) first; every tensor the model has must be there.
pub fn load<M: Module + ModuleSnapshot>(
    model: &mut M,
    path: &Path,
    remap: &[(String, String)],
) -> Result<ImportReport, ImportError> {
    let name = path.display().to_string();
    let mut store = SafetensorsStore::from_file(path)
        .with_from_adapter(PyTorchToBurnAdapter)
        .allow_partial(true);
    for (a, b) in remap {
        store = store.with_key_remapping(a, b);
    }
    let res = model
        .load_from(&mut store)
        .map_err(|e| ImportError::Store {
            path: name.clone(),
            reason: e.to_string(),
        })?;
    if let Some(e) = res.errors.first() {
        return Err(ImportError::Store {
            path: name,
            reason: format!("{e:?}"),
        });
    }
    if let Some(first) = res.missing.first() {
        return Err(ImportError::Missing {
            path: name,
            count: res.missing.len(),
            first: format!("{first:?}"),
        });
    }
    Ok(ImportReport {
        applied: res.applied.len(),
        unused: res.unused.iter().map(|u| u.to_string()).collect(),
    })
}

/// Writes `model` to the safetensors `path`, our keys renamed by `remap` (for PyTorch).
pub fn save<M: Module + ModuleSnapshot>(
    model: &M,
    path: &Path,
    remap: &[(String, String)],
) -> Result<(), ImportError> {
    let mut store = SafetensorsStore::from_file(path)
        .with_to_adapter(BurnToPyTorchAdapter)
        .overwrite(true);
    for (a, b) in remap {
        store = store.with_key_remapping(a, b);
    }
    model.save_into(&mut store).map_err(|e| ImportError::Store {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}
