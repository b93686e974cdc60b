//! `gazeflow bench NAME`: measurements that print a table, or one JSON object per case
//! (snake_case keys with the unit in the name). Each benchmark is an entry point of the CLI
//! and reports what went wrong as `anyhow` errors with their context, as the binary does; it
//! depends on the libraries it measures and on no command of the CLI, which only parses the
//! options into the structs below and calls `main`.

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
pub mod netns;
#[cfg(feature = "learn")]
pub mod policy;
pub mod projector;
pub mod remote;
pub mod sim;
mod stages;
pub mod transport;

#[cfg(feature = "learn")]
pub use model_case::{forward_ms, print_model_cases, time_runs, ModelCase};

/// Percentile `q` (0..1) of sorted values: the one definition, `gazeflow_stats`'.
pub use gazeflow_stats::quantile_sorted as percentile;

/// What every model benchmark is told.
#[derive(Debug, Clone)]
pub struct ModelBench {
    /// One JSON object per case.
    pub json: bool,
    /// Device: flex (CPU) or wgpu.
    pub backend: String,
    /// Timed frames per configuration (after one warm-up frame).
    pub frames: usize,
    /// Timed training steps (after one warm-up step).
    pub steps: usize,
    /// Examples per training step.
    pub batch: usize,
}

impl ModelBench {
    /// `(json, backend, frames, steps, batch)`, checked: every count at least 1.
    pub fn parts(&self) -> anyhow::Result<(bool, &str, usize, usize, usize)> {
        self.check()?;
        Ok((
            self.json,
            &self.backend,
            self.frames,
            self.steps,
            self.batch,
        ))
    }

    /// Every count at least 1.
    pub fn check(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.frames > 0 && self.steps > 0 && self.batch > 0,
            "--frames, --steps and --batch must be at least 1"
        );
        Ok(())
    }
}
