//! A gazeflow process speaking ROS 1 beside an unchanged car stack: one publisher or subscriber
//! per link, over roslibrust's native TCPROS, kept up by a supervisor on its own thread.
//!
//! The graph must never wait for ROS: sends never block (a full queue drops and counts), a
//! master that is down at start is retried, a master that goes away leaves the existing
//! peer-to-peer connections running, and a master that comes back (a restarted `roscore`
//! forgets every registration) gets ours again, so nodes started after the restart find us.

mod config;
mod publisher;
mod status;
mod subscriber;
mod supervise;

pub use config::{Config, DEFAULT_MASTER_URI};
pub use publisher::PublisherLink;
pub use status::LinkStatus;
pub use subscriber::SubscriberLink;

/// Why a link could not be started.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The master URI, node name or topic is not usable.
    #[error("{0}")]
    Config(String),
    /// The link's thread or runtime could not be started.
    #[error("cannot start the ROS link: {0}")]
    Start(#[from] std::io::Error),
}
