//! Node SDK: how a node process joins a gazeflow graph.
//!
//! [`Node::from_env`] reads the settings the launcher passed (or a file, when a node is started
//! by hand), creates every port, reports ready and waits for the start-up barrier, so no first
//! message is lost. [`Node::recv`] then sleeps until an input has data, a timer is due, an
//! upstream node finished, or a stop was requested; there is no busy polling. Outputs write in
//! place into shared memory. The SDK counts, per port, messages, bytes, drops (sequence gaps)
//! and malformed messages, and reports them to the launcher for `gazeflow list`.
//!
//! This crate must not depend on model or learning crates: every node links it.

mod control;
mod error;
mod event;
pub mod frame_loop;
mod input;
mod link;
mod node;
mod output;
pub mod pairing;
pub mod pattern;
mod ports;
mod signals;
pub mod timing;
pub mod view;

pub use signals::on_termination;
mod stats;

pub use control::{graph_state, proto};
pub use error::NodeError;
pub use event::{Event, InputMessage};
pub use gazeflow_graph::runtime::NodeConfig;
pub use gazeflow_msg as msg;
pub use gazeflow_transport::{ReceivedSample, MAX_BORROWED};
pub use link::{LinkCounter, Waker};
pub use node::{config_from_env, request_stop, Node};
pub use output::{Lineage, Output};
pub use stats::{InputStats, OutputStats};
