//! The detector's commands: `gazeflow train detector` and `gazeflow eval detector`.

mod data;
pub mod eval;
pub mod train;
