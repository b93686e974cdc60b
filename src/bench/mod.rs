//! `gazeflow bench NAME`: measurements that print a table, or one JSON object per case.

#[cfg(feature = "learn")]
pub mod attention;
#[cfg(feature = "learn")]
pub mod detector;
pub mod foxglove;
pub mod graph;
pub mod heatmap;
pub mod logger;
#[cfg(feature = "learn")]
mod model_case;
#[cfg(feature = "learn")]
pub mod policy;
pub mod projector;
pub mod remote;
pub mod sim;
pub mod transport;

#[cfg(feature = "learn")]
pub use model_case::{forward_ms, print_model_cases, time_runs, ModelCase};

/// Percentile `q` (0..1) of sorted values: the one definition, `gazeflow_stats`'.
pub use gazeflow_stats::quantile_sorted as percentile;
