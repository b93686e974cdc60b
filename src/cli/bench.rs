//! Options of `gazeflow bench`: one subcommand a benchmark.

#[cfg(feature = "learn")]
pub use super::model_bench::{AttentionBenchArgs, DetectorBenchArgs, PolicyBenchArgs};
use clap::Subcommand;
use std::path::PathBuf;

/// Benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    #[cfg(feature = "learn")]
    /// Attention model: inference time per 848x480 frame for each configuration and one
    /// training step at batch 16, on the CPU (flex) or a GPU (wgpu).
    Attention(AttentionBenchArgs),
    #[cfg(feature = "learn")]
    /// Detector: inference time per 848x480 frame for `small` and `tiny` with 3 and 4
    /// channels (the node's whole path), and one training step of `small` at batch 16.
    Detector(DetectorBenchArgs),
    #[cfg(feature = "learn")]
    /// Policy: inference time per 848x480 frame for `small` and `paper` (the node's whole
    /// path), one training step of `small` at batch 32, and the closed loop in lockstep
    /// (simulator + policy) per frame. Run with RAYON_NUM_THREADS=1 for one core.
    Policy(PolicyBenchArgs),
    /// Glass to command: runs a graph (the default) for a while with the shipped policy in
    /// open loop, then per stage the latency from a car frame's capture to the stage's output
    /// (p50, p99, max) and the share of frames it handled.
    Graph {
        /// One JSON object per stage.
        #[arg(long)]
        json: bool,
        /// The graph to run: it needs a `camera` and a `log` node.
        #[arg(long, default_value = "dataflow.yaml")]
        file: PathBuf,
        /// Simulated seconds to drive (30 frames each).
        #[arg(long, default_value_t = 30)]
        secs: u32,
        /// Leave the policy out.
        #[arg(long)]
        no_policy: bool,
        /// Do not run cargo; start the node binaries that are there (to compare two builds'
        /// binaries in turn).
        #[arg(long)]
        no_build: bool,
    },
    /// Live view: publish-to-arrival latency of 848x480 frames at 30 FPS in 1 and 3 clients of
    /// the Foxglove WebSocket protocol (its own JavaScript client, run by Node.js: `npm ci
    /// --prefix tests/foxglove` first), raw and JPEG, and the bridge's CPU share.
    Foxglove {
        /// One JSON object per case.
        #[arg(long)]
        json: bool,
        /// Seconds the clients watch per case.
        #[arg(long, default_value_t = 10)]
        secs: u32,
    },
    /// Time per 848x480 attention-map frame with 16 focus points: this crate vs a naive version.
    Heatmap {
        /// One JSON object per case.
        #[arg(long)]
        json: bool,
        /// Frames per case.
        #[arg(long, default_value_t = 300)]
        frames: usize,
    },
    /// Frames per second of the built-in simulator on one core (car camera, scene view, all
    /// streams together).
    Sim {
        /// One JSON object per case.
        #[arg(long)]
        json: bool,
        /// Car frames to simulate.
        #[arg(long, default_value_t = 600)]
        frames: usize,
        /// Seed of the drive.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Gaze projection accuracy and speed on simulated drives: projected gaze against the
    /// simulator's exact gaze in car pixels (median, p95), share of scene frames registered,
    /// frames per second on one core.
    Projector {
        /// One JSON object per case.
        #[arg(long)]
        json: bool,
        /// Car frames per drive (30 per simulated second).
        #[arg(long, default_value_t = 900)]
        frames: u64,
        /// Drives (seeds), comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = vec![1, 2, 3])]
        seeds: Vec<u64>,
        /// Smoothing settings to compare (0 = none), comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = vec![0.3])]
        smoothing: Vec<f64>,
        /// How far past the newest registration gaze is extrapolated (ms; 0 = wait for the
        /// next scene frame, the old behaviour), comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = vec![0.0, 40.0])]
        extrapolate_ms: Vec<f64>,
    },
    /// Recording throughput: the recorder alone on drive content (zstd, lz4, none), and the
    /// logger node behind a camera at ~300 MB/s, with its drops.
    Logger {
        /// One JSON object per case.
        #[arg(long)]
        json: bool,
        /// Passes over 30 frames of drive content (3.6 MB each) per recorder case.
        #[arg(long, default_value_t = 4)]
        rounds: usize,
        /// Car frames of the simulated drive replayed into the logger (all streams).
        #[arg(long, default_value_t = 600)]
        drive_frames: u64,
        /// Where to write the recordings (default: .gazeflow/bench); a disk, not a tmpfs, to
        /// measure what a car would get.
        #[arg(long)]
        dir: Option<std::path::PathBuf>,
    },
    /// A graph split across two machines (two network namespaces on a veth pair when run as
    /// root, loopback otherwise): one-way latency and throughput of 1.2 MB raw frames and of
    /// JPEG frames, plain and over a link shaped like car Wi-Fi.
    Remote {
        /// One JSON object per case.
        #[arg(long)]
        json: bool,
        /// Frames per case (the flood case sends three times as many).
        #[arg(long, default_value_t = 300)]
        frames: u64,
        /// JPEG quality.
        #[arg(long, default_value_t = 80)]
        quality: u8,
        /// Rate of the shaped link, Mbit/s.
        #[arg(long, default_value_t = 100)]
        rate_mbit: u32,
        /// Only the case of this name, or the cases whose names contain it (`flood`, `shaped`).
        #[arg(long)]
        only: Option<String>,
        /// Runs of each case (a raw one each time right after zenoh alone); from 2 on, the
        /// median of the gazeflow / zenoh ratios is the verdict (this machine's speed drifts).
        #[arg(long, default_value_t = 1)]
        repeat: usize,
    },
    /// One-way latency between two processes over the SDK, per payload size.
    Transport {
        /// One JSON object per case.
        #[arg(long)]
        json: bool,
        /// Messages per size.
        #[arg(long, default_value_t = 5000)]
        count: usize,
        /// Messages per second sent (0 = as fast as the reader keeps up).
        #[arg(long, default_value_t = 1000.0)]
        rate: f64,
        /// Payload sizes in bytes (default: 1 KB, 1.2 MB, 8 MB, 24.9 MB).
        #[arg(long, value_delimiter = ',')]
        sizes: Vec<usize>,
        /// Where writer and reader run: `same-core` (both pinned to CPU 0, no cross-CPU wake-up)
        /// and/or `any-core` (the scheduler decides). Default: both.
        #[arg(long, value_delimiter = ',')]
        placement: Vec<String>,
        /// Internal: run as the reader process.
        #[arg(long, hide = true)]
        reader: Option<String>,
    },
}
