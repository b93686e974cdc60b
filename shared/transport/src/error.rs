//! What can go wrong in the transport, with iceoryx2's own error kept as the source.

/// iceoryx2's error behind a [`TransportError`].
pub type Cause = Box<dyn std::error::Error + Send + Sync>;

/// Anything that can go wrong setting up or using shared-memory ports.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// A name iceoryx2 cannot use (too long, bad characters).
    #[error("invalid name `{name}`: {source}")]
    Name {
        /// The rejected name.
        name: String,
        /// Why.
        #[source]
        source: Cause,
    },
    /// Creating the process's iceoryx2 node failed.
    #[error("cannot create the shared-memory node `{node}`: {source}")]
    Node {
        /// Node name.
        node: String,
        /// iceoryx2's error.
        #[source]
        source: Cause,
    },
    /// Opening or creating a service failed (often: settings disagree with a running graph).
    #[error("cannot open service `{service}`: {source} (is another graph with the same name running with other settings?)")]
    Service {
        /// Service name.
        service: String,
        /// iceoryx2's error.
        #[source]
        source: Cause,
    },
    /// Creating a publisher, subscriber, notifier or listener failed.
    #[error("cannot create a port on `{service}`: {source}")]
    Port {
        /// Service name.
        service: String,
        /// iceoryx2's error.
        #[source]
        source: Cause,
    },
    /// Loaning, sending or receiving failed.
    #[error("shared-memory {what} on `{service}` failed: {source}")]
    Io {
        /// Service name.
        service: String,
        /// The operation (`send`, `receive`, `loan of N bytes`, ...).
        what: String,
        /// iceoryx2's error.
        #[source]
        source: Cause,
    },
}
