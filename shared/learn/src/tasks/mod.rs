//! The three models' trainers as [`crate::fit::Task`]s: each wraps its crate's `Trainer` with
//! the examples of its run, turns an epoch into its report row, and names the files its
//! weights go to. A fourth model is a fourth file here.

mod attention;
mod detector;
mod policy;

pub use attention::AttentionTask;
pub use detector::DetectorTask;
pub use policy::PolicyTask;
