//! Errors a node can hit while joining or running in a graph.

use gazeflow_transport::TransportError;

/// Why the SDK could not do what was asked.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// `GAZEFLOW_NODE_CONFIG` is missing or unreadable.
    #[error("node settings: {0}")]
    Config(String),
    /// A param is missing or has the wrong type.
    #[error("param `{name}`: {reason}")]
    Param {
        /// Param name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// The graph has no such port for this node.
    #[error("node `{node}` has no {what} `{name}` in this graph (have: {have})")]
    NoPort {
        /// This node.
        node: String,
        /// "input" or "output".
        what: &'static str,
        /// Requested name.
        name: String,
        /// Names available.
        have: String,
    },
    /// Shared-memory transport failure.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The launcher's control socket failed.
    #[error("control channel: {0}")]
    Control(String),
    /// A payload did not fit the declared layout.
    #[error("payload: {0}")]
    Payload(#[from] gazeflow_msg::PayloadError),
}
