//! A graph's namespace in shared memory: the file prefix that tells its files apart from other
//! iceoryx2 users (and from other graphs), and the iceoryx2 configuration that uses it. The
//! session and the clean-up both start from here.

use crate::error::TransportError;
use iceoryx2::prelude::*;

/// The prefix of every shared-memory file of graph `namespace`, so files of one graph can be
/// told apart from other iceoryx2 users and cleaned up after a crash.
///
/// It ends in `.`, which a namespace never holds (graph and machine names are letters, digits
/// and `_`, joined by `-`), so no graph's prefix is a prefix of another's: cleaning up `a`
/// never touches `a_b` or `a-car`.
pub fn shm_prefix(namespace: &str) -> String {
    let clean: String = namespace
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(24)
        .collect();
    format!("gzf_{clean}.")
}

/// The iceoryx2 configuration of graph `namespace`: the default with our file prefix.
pub(crate) fn config_for(namespace: &str) -> Result<Config, TransportError> {
    let mut config = Config::default();
    let prefix = shm_prefix(namespace);
    config.global.prefix = FileName::new(prefix.as_bytes()).map_err(|e| TransportError::Name {
        name: prefix.clone(),
        source: Box::new(e),
    })?;
    Ok(config)
}
