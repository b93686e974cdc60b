//! Edges between machines over zenoh. Only this crate links zenoh: the graph crate plans which
//! edges cross machines, the bridge node moves their messages, and nothing else changes.

pub mod session;
