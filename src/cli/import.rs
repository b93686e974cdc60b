//! `gazeflow import`: the paper's released runs (and runs recorded the same way) as recordings.

use clap::{Args, Subcommand};
use std::path::PathBuf;

/// Imports.
#[derive(Debug, Subcommand)]
pub enum ImportCommand {
    /// A run folder in the paper's layout (run.yaml, the car video, the glasses' scene video and
    /// VPS 19 gaze, a ROS 1 bag): one recording per section with car frames, scene frames and
    /// gaze on the car clock, the projected gaze per frame, attention maps and the driver's
    /// commands. Steps in docs/car.md.
    Run(ImportRunArgs),
}

/// `gazeflow import run`.
#[derive(Debug, Args, Clone)]
pub struct ImportRunArgs {
    /// The run folder (holds run.yaml), or the run.yaml itself.
    pub dir: PathBuf,
    /// Where the recording goes (default: RUN/gazeflow/RUN.mcap); with several sections,
    /// `-sN` is put before `.mcap` for section N (1-based).
    pub out: Option<PathBuf>,
    /// Take the car frames from this image topic of the bag (sensor_msgs/Image or
    /// CompressedImage, capture time = header stamp) instead of the car video; section and
    /// sync frame numbers then count its messages.
    #[arg(long, value_name = "TOPIC")]
    pub frames_from_bag: Option<String>,
    /// The drive-command topic (AckermannDriveStamped or AckermannDrive; default: the F1TENTH
    /// mux output, then teleop input, `/drive`, `/nav`, or the bag's only Ackermann topic).
    #[arg(long, value_name = "TOPIC")]
    pub command_topic: Option<String>,
    /// Bag time of the car video's first frame, ns since the Unix epoch (default: the first
    /// message of the bag's camera topic when it has one, else the bag's first message).
    #[arg(long, value_name = "NS")]
    pub video_start_ns: Option<u64>,
    /// Added to scene-video and gaze times after the sync pair (ms; positive: the scene camera
    /// saw the screen later than the pair's frame numbers say).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub sync_offset_ms: f64,
    /// A command older than this at a frame's time is no label for it (ms).
    #[arg(long, default_value_t = 500)]
    pub command_max_age_ms: u64,
    /// How frames are stored: raw, jpeg (quality 90) or png.
    #[arg(long, default_value = "jpeg")]
    pub codec: gazeflow_record::ImageCodec,
    /// Leave the glasses' scene frames out (the projected gaze is kept; about half the size).
    #[arg(long)]
    pub no_scene: bool,
    /// Gaussian sigma of the attention maps, pixels.
    #[arg(long, default_value_t = gazeflow_heatmap::DEFAULT_SIGMA_PX)]
    pub sigma_px: f32,
}
