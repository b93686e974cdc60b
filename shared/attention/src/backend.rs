//! Which burn device runs the model: the one choice every gazeflow model shares
//! (`gazeflow-nn`), here so the attention crate's users need no second import.

pub use gazeflow_nn::backend::*;
