//! Finding and removing what crashed processes of a graph left in shared memory.

use crate::error::TransportError;
use crate::namespace::{config_for, shm_prefix};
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
        source: Box::new(e),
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

/// Once no process of graph `namespace` is alive, removes what iceoryx2 keeps on purpose (the
/// persistent node-counter segment) and anything else under the graph's prefix, so a clean
/// stop leaves nothing of ours in `/dev/shm`. Returns the files removed; does nothing while any
/// node of the graph still lives.
pub fn remove_idle_namespace(namespace: &str) -> Result<usize, TransportError> {
    let config = config_for(namespace)?;
    let mut alive = 0;
    Node::<Ipc>::list(&config, |state| {
        if matches!(
            state,
            NodeState::Alive(_) | NodeState::Inaccessible(_) | NodeState::Undefined(_)
        ) {
            alive += 1;
        }
        CallbackProgression::Continue
    })
    .map_err(|e| TransportError::Node {
        node: "(cleanup)".into(),
        source: Box::new(e),
    })?;
    if alive > 0 {
        return Ok(0);
    }
    let files = shm_files(namespace);
    let n = files
        .iter()
        .filter(|f| std::fs::remove_file(f).is_ok())
        .count();
    Ok(n)
}
