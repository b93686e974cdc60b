//! Errors a node can hit while joining or running in a graph.

use gazeflow_transport::TransportError;

/// Why the SDK could not do what was asked.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// `GAZEFLOW_NODE_CONFIG` is missing, or the settings name what this graph lacks.
    #[error("node settings: {0}")]
    Config(String),
    /// The settings file named by `GAZEFLOW_NODE_CONFIG=@FILE` cannot be read.
    #[error("node settings: {path}: {source}")]
    ConfigFile {
        /// The file.
        path: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The settings are not the JSON the launcher writes.
    #[error("node settings: invalid GAZEFLOW_NODE_CONFIG: {0}")]
    ConfigJson(#[source] serde_json::Error),
    /// The node's own `node.yaml` (built into it) does not read.
    #[error("node settings: {0}")]
    Manifest(#[from] gazeflow_graph::manifest::ManifestError),
    /// A port's message kind is not one this SDK knows.
    #[error("node settings: {0}")]
    Kind(#[from] gazeflow_msg::UnknownKind),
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
    /// The launcher refused or broke the control protocol.
    #[error("control channel: {0}")]
    Control(String),
    /// The launcher's control socket (or a thread serving it) failed.
    #[error("control channel {socket}: {source}")]
    ControlIo {
        /// The socket, or the thread.
        socket: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A control message could not be written or read.
    #[error("control channel, {what}: {source}")]
    ControlMessage {
        /// Which message.
        what: &'static str,
        /// What the parser said.
        #[source]
        source: serde_json::Error,
    },
    /// A payload did not fit the declared layout.
    #[error("payload: {0}")]
    Payload(#[from] gazeflow_msg::PayloadError),
}
