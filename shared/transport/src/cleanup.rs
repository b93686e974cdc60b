//! Finding and removing what crashed processes of a graph left in shared memory.

use crate::session::{config_for, shm_prefix, TransportError};
use crate::Ipc;
use iceoryx2::prelude::*;

/// Removes the resources of dead iceoryx2 nodes of graph `namespace`; returns how many nodes
/// were cleaned. Called by the launcher before start and after stop, so `kill -9` of any
/// process leaves nothing behind for long.
pub fn cleanup_stale(namespace: &str) -> Result<usize, TransportError> {
    let config = config_for(namespace)?;
    let mut cleaned = 0;
    let result = Node::<Ipc>::list(&config, |state| {
        if let NodeState::Dead(view) = state {
            if view.try_remove_stale_resources().is_ok() {
                cleaned += 1;
            }
        }
        CallbackProgression::Continue
    });
    result.map_err(|e| TransportError::Node {
        node: "(cleanup)".into(),
        reason: format!("{e:?}"),
    })?;
    Ok(cleaned)
}

/// Paths in `/dev/shm` that belong to graph `namespace`.
pub fn shm_files(namespace: &str) -> Vec<std::path::PathBuf> {
    let prefix = shm_prefix(namespace);
    let Ok(dir) = std::fs::read_dir("/dev/shm") else {
        return Vec::new();
    };
    dir.filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .map(|e| e.path())
        .collect()
}
