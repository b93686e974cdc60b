//! Opening a machine's zenoh session from the configuration the graph planned
//! (`gazeflow_graph::zenoh_config::zenoh_config`): peer mode, explicit endpoints, short lease.

use zenoh::{Config, Session, Wait};

/// Why a session could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// A configuration zenoh refused.
    #[error("zenoh configuration: {0}")]
    Config(#[source] zenoh::Error),
    /// zenoh could not open the session (an endpoint it cannot listen on, unreadable
    /// certificates).
    #[error("cannot open the zenoh session: {0}")]
    Open(#[source] zenoh::Error),
}

/// The zenoh [`Config`] for a planned configuration (JSON of zenoh's own keys).
pub fn config(json: &serde_json::Value) -> Result<Config, SessionError> {
    Config::from_json5(&json.to_string()).map_err(SessionError::Config)
}

/// Opens a session; returns once zenoh listens, while dialling goes on in the background (a
/// peer that is not there yet is redialled until it is).
pub fn open(json: &serde_json::Value) -> Result<Session, SessionError> {
    zenoh::open(config(json)?)
        .wait()
        .map_err(SessionError::Open)
}
