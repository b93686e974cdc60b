//! Commands on recordings and the simulator: `mcap`, `export`, `gaze`, `sim`.

use clap::Subcommand;

/// Recording tools.
#[derive(Debug, Subcommand)]
pub enum McapCommand {
    /// Channels, schemas, message counts, rates, duration, drops and latency per topic: the last
    /// edge (log time − publish time) and the pipeline (publish time − capture time).
    Info {
        /// The recording.
        file: std::path::PathBuf,
        /// One JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Rewrite a file whose writer was killed (no summary, maybe a cut-off last chunk) with
    /// everything up to its last complete chunk, indexes and a summary.
    Recover {
        /// The damaged recording.
        input: std::path::PathBuf,
        /// Where to write the repaired one.
        output: std::path::PathBuf,
    },
}

/// Exports.
#[derive(Debug, Subcommand)]
pub enum ExportCommand {
    /// The paper pipeline's own outputs: `OUT/marked_frames/NNNNNN.png` (car frames with the
    /// gaze marked) and `OUT/transformed_coords.csv` (gaze in car pixels; columns in
    /// docs/recording.md).
    Paper {
        /// The recording (a simulated drive, a logged graph).
        recording: std::path::PathBuf,
        /// The output folder.
        out: std::path::PathBuf,
        /// Car frames' topic (default: the one ending in /frame).
        #[arg(long)]
        frames: Option<String>,
        /// Gaze topic in car pixels (default: */points, else */gaze_truth).
        #[arg(long)]
        points: Option<String>,
        /// Write every N-th marked frame (0 = none, only the CSV).
        #[arg(long, default_value_t = 1)]
        every: u64,
        /// Radius of a mark in pixels.
        #[arg(long, default_value_t = 5)]
        radius: i32,
    },
}

/// Gaze tools.
#[derive(Debug, Subcommand)]
pub enum GazeCommand {
    /// Print the homography from a scene-camera image to a car frame and its quality (matches,
    /// RANSAC inliers, RMS error), for checking a calibration by hand. With --json the output is
    /// a calibration file the gaze projector's fixed mode reads.
    Register {
        /// The eye tracker's scene-camera image (PNG or JPEG) showing the screen.
        scene: std::path::PathBuf,
        /// The car frame shown on that screen (PNG or JPEG).
        car: std::path::PathBuf,
        /// One JSON object (usable as `calibration` of the gaze-projector node).
        #[arg(long)]
        json: bool,
    },
}

/// Simulator tools.
#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Drive at full speed and write every stream (car frames, scene view, gaze in scene and car
    /// pixels, obstacle labels, expert commands) to an MCAP file under the camera-source's topic
    /// names (`camera/frame`, ...), for data sets and replay.
    Record(SimRecordArgs),
}

/// Options of `gazeflow sim record`.
#[derive(Debug, clap::Args)]
pub struct SimRecordArgs {
    /// The MCAP file to write.
    pub out: std::path::PathBuf,
    /// Car frames to record (30 per simulated second).
    #[arg(long, default_value_t = 1800)]
    pub frames: u64,
    /// Seed of the drive: track, obstacles, lighting, head motion, eyes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Chunk compression: zstd, lz4 or none.
    #[arg(long, default_value = "zstd")]
    pub compression: gazeflow_record::Compression,
    /// Leave out the glasses' scene view (the largest stream).
    #[arg(long)]
    pub no_scene: bool,
    /// Cardboard boxes on the track.
    #[arg(long, default_value_t = 5)]
    pub boxes: usize,
    /// Other cars on the track.
    #[arg(long, default_value_t = 2)]
    pub cars: usize,
    /// Time of the first frame, ns since the Unix epoch (default: now). Pin it to get a
    /// byte-identical file for a seed.
    #[arg(long)]
    pub epoch_ns: Option<u64>,
    /// Topic prefix (the node id the recording stands in for).
    #[arg(long, default_value = "camera")]
    pub node: String,
    /// One lighting for the drive: the simulator's per-drive exposure and tint variation
    /// (±15 %) off, so the frames are as painted.
    #[arg(long)]
    pub fixed_lighting: bool,
    /// Another driver's eyes on the same drive: the same frames, car and head motion as
    /// `--seed`, the gaze drawn from this seed (`gazeflow eval observers` compares drivers).
    #[arg(long)]
    pub gaze_seed: Option<u64>,
}
