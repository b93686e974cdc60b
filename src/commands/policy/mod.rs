//! `gazeflow train policy`: the imitation policy from recorded drives.

pub mod data;
pub mod report;
pub mod train;
