//! Edges between machines over zenoh. Only this crate (and the bridge node using it) links
//! zenoh: the graph crate plans which edges cross machines, the bridge moves their messages,
//! and no node changes.

pub mod codec;
pub mod session;
pub mod wire;

pub use zenoh;
