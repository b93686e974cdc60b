//! A zenoh session for one machine of a graph: peer mode, explicit endpoints only (no multicast
//! scouting, no gossip), a short lease so a dead link is noticed within seconds, and retries
//! that bring a dropped link back by itself.

use zenoh::{Config, Session, Wait};

/// Why a session could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// A configuration value zenoh refused.
    #[error("zenoh configuration `{key}`: {reason}")]
    Config {
        /// The key.
        key: String,
        /// zenoh's words.
        reason: String,
    },
    /// zenoh could not open the session (an endpoint it cannot listen on, say).
    #[error("cannot open the zenoh session: {0}")]
    Open(String),
}

/// Where a machine listens and whom it dials.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Endpoints {
    /// Locators to listen on, e.g. `tcp/0.0.0.0:7447`.
    pub listen: Vec<String>,
    /// Locators to connect to, e.g. `tcp/10.0.0.1:7447`.
    pub connect: Vec<String>,
}

/// The zenoh configuration for `endpoints`.
pub fn config(endpoints: &Endpoints) -> Result<Config, SessionError> {
    let mut c = Config::default();
    let list = |v: &[String]| {
        let quoted: Vec<String> = v.iter().map(|s| format!("{s:?}")).collect();
        format!("[{}]", quoted.join(","))
    };
    let settings = [
        ("mode", "\"peer\"".to_string()),
        ("listen/endpoints", list(&endpoints.listen)),
        ("connect/endpoints", list(&endpoints.connect)),
        ("scouting/multicast/enabled", "false".into()),
        ("scouting/gossip/enabled", "false".into()),
        ("transport/link/tx/lease", "3000".into()),
        // `retry` is an optional section: set as a whole, not key by key.
        (
            "connect/retry",
            "{period_init_ms: 200, period_max_ms: 2000, period_increase_factor: 2}".into(),
        ),
    ];
    for (key, value) in settings {
        c.insert_json5(key, &value)
            .map_err(|e| SessionError::Config {
                key: key.into(),
                reason: e.to_string(),
            })?;
    }
    Ok(c)
}

/// Opens a session for `endpoints`.
pub fn open(endpoints: &Endpoints) -> Result<Session, SessionError> {
    zenoh::open(config(endpoints)?)
        .wait()
        .map_err(|e| SessionError::Open(e.to_string()))
}
