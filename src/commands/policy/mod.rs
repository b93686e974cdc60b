//! `gazeflow train policy` and `gazeflow eval policy`: the imitation policy from recorded
//! drives, and its closed-loop drives in the simulator.

pub mod dagger;
pub mod data;
pub mod eval;
pub mod select;
pub mod train;
