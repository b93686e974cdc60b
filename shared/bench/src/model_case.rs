//! The one row and table of every model benchmark (attention, detector, policy).

use super::percentile;

/// The camera's frame size every model benchmark feeds (the car camera's 848x480).
pub const WIDTH: usize = 848;
/// See [`WIDTH`].
pub const HEIGHT: usize = 480;

/// An RGB camera frame with structure in it (its content does not change the cost).
pub fn camera_frame() -> Vec<u8> {
    (0..WIDTH * HEIGHT * 3)
        .map(|i| ((i * 31 + (i / (WIDTH * 3)) * 7) % 251) as u8)
        .collect()
}

/// One timed case of a model benchmark (attention, detector): the same keys and table for
/// every model.
#[derive(serde::Serialize)]
pub struct ModelCase {
    /// `inference` (the node's whole path), `forward_unfolded` / `forward_folded` (the network
    /// alone, as trained and in its inference form) or `train_step`.
    pub case: &'static str,
    /// The configuration's name.
    pub preset: String,
    /// Input channels, where a model has a choice.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channels: Option<usize>,
    /// Device.
    pub backend: String,
    /// Trainable parameters.
    pub params: usize,
    /// Network input, `WxH`.
    pub input: String,
    /// Frames or samples per timed run.
    pub batch: usize,
    /// Timed runs.
    pub runs: usize,
    /// Mean time per frame or sample.
    pub ms_per_frame: f64,
    /// Median time per run.
    pub p50_ms: f64,
    /// 99th percentile per run.
    pub p99_ms: f64,
    /// Frames or samples per second.
    pub fps: f64,
}

impl ModelCase {
    /// A case from its timed runs `ms` (each of `batch` frames or samples).
    pub fn timed(
        (case, preset, channels): (&'static str, &str, Option<usize>),
        (backend, params, input): (&str, usize, String),
        batch: usize,
        mut ms: Vec<f64>,
    ) -> Self {
        let runs = ms.len();
        let per_frame = ms.iter().sum::<f64>() / runs.max(1) as f64 / batch.max(1) as f64;
        ms.sort_by(f64::total_cmp);
        Self {
            case,
            preset: preset.into(),
            channels,
            backend: backend.into(),
            params,
            input,
            batch,
            runs,
            ms_per_frame: per_frame,
            p50_ms: percentile(&ms, 0.5),
            p99_ms: percentile(&ms, 0.99),
            fps: 1e3 / per_frame.max(1e-9),
        }
    }
}

/// Times `runs` calls of `f` after one warm-up call (allocations, kernel selection), in ms.
pub fn time_runs(
    runs: usize,
    mut f: impl FnMut() -> anyhow::Result<()>,
) -> anyhow::Result<Vec<f64>> {
    f()?;
    let mut ms = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = std::time::Instant::now();
        f()?;
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok(ms)
}

/// The network's forward pass alone on `x`, read back to the host (which waits for a GPU).
pub fn forward_ms<const D: usize>(
    runs: usize,
    forward: impl Fn(gazeflow_nn::burn::tensor::Tensor<4>) -> Vec<gazeflow_nn::burn::tensor::Tensor<D>>,
    x: &gazeflow_nn::burn::tensor::Tensor<4>,
) -> anyhow::Result<Vec<f64>> {
    time_runs(runs, || {
        for y in forward(x.clone()) {
            y.into_data();
        }
        Ok(())
    })
}

/// Prints `cases` as JSON lines, or as a table under `title`.
pub fn print_model_cases(json: bool, title: &str, cases: &[ModelCase]) -> anyhow::Result<()> {
    if json {
        for c in cases {
            println!("{}", serde_json::to_string(c)?);
        }
        return Ok(());
    }
    println!("{title}");
    println!(
        "{:<16} {:<9} {:>3} {:>11} {:>8} {:>6} {:>5} {:>13} {:>9} {:>9} {:>8}",
        "case",
        "preset",
        "ch",
        "params",
        "input",
        "batch",
        "runs",
        "ms_per_frame",
        "p50_ms",
        "p99_ms",
        "fps"
    );
    for c in cases {
        let ch = c
            .channels
            .map_or_else(|| "-".to_string(), |c| c.to_string());
        println!(
            "{:<16} {:<9} {:>3} {:>11} {:>8} {:>6} {:>5} {:>13.1} {:>9.1} {:>9.1} {:>8.2}",
            c.case,
            c.preset,
            ch,
            c.params,
            c.input,
            c.batch,
            c.runs,
            c.ms_per_frame,
            c.p50_ms,
            c.p99_ms,
            c.fps
        );
    }
    println!(
        "(train_step: p50_ms/p99_ms per step of the whole batch; ms_per_frame and fps per example)"
    );
    Ok(())
}
