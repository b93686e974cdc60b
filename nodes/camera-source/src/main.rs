//! Camera source: the simulator, an image directory, a video file or an MCAP recording, written straight into
//! loaned shared-memory frames.

mod closed_loop;
mod images;
mod pacing;
#[cfg(any(feature = "v4l2", test))]
mod pixels;
mod replay;
#[cfg(feature = "ros")]
mod ros;
mod sim_source;
#[cfg(feature = "v4l2")]
mod v4l2;
mod video;

use anyhow::{bail, Result};
use gazeflow_node::Node;
use serde::Deserialize;

/// The node's params (see node.yaml for what each means).
#[derive(Debug, Deserialize)]
pub struct Params {
    backend: String,
    path: String,
    topic_prefix: String,
    frames: u64,
    pace: String,
    fps: f64,
    seed: u64,
    width: u32,
    height: u32,
    gaze_hz: f64,
    scene_width: u32,
    scene_height: u32,
    scene_fps: f64,
    boxes: usize,
    cars: usize,
    brightness: f32,
    tint: Vec<f32>,
    lighting_jitter: f32,
    fourcc: String,
    #[cfg_attr(not(feature = "ros"), allow(dead_code))]
    master_uri: String,
    actuation_delay_frames: u64,
    command_timeout_ms: f64,
}

fn main() -> Result<()> {
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    let (realtime, lockstep) = match p.pace.as_str() {
        "realtime" => (true, false),
        "fast" => (false, false),
        "lockstep" if p.backend == "sim" => (false, true),
        "lockstep" => bail!("pace lockstep is for the sim backend (closed loop)"),
        other => bail!("pace must be `realtime`, `fast` or `lockstep`, not `{other}`"),
    };
    if !(p.fps > 0.0 && p.fps.is_finite()) {
        bail!("fps must be positive, got {}", p.fps);
    }
    if !matches!(p.fourcc.as_str(), "YUYV" | "MJPG") {
        bail!("fourcc must be YUYV or MJPG, not `{}`", p.fourcc);
    }
    match p.backend.as_str() {
        "sim" => sim_source::run(&mut node, &p, realtime, lockstep),
        "images" => images::run(&mut node, &p, realtime),
        "video" => video::run(&mut node, &p, realtime),
        "mcap" => replay::run(&mut node, &p, realtime),
        #[cfg(feature = "v4l2")]
        "v4l2" => v4l2::run(&mut node, &p),
        #[cfg(not(feature = "v4l2"))]
        "v4l2" => bail!(
            "this camera-source was built without V4L2: cargo build --release -p camera-source --features v4l2"
        ),
        #[cfg(feature = "ros")]
        "ros" => ros::run(&mut node, &p),
        #[cfg(not(feature = "ros"))]
        "ros" => bail!(
            "this camera-source was built without ROS: export GAZEFLOW_FEATURES=camera-source/ros and build the launcher with --features $GAZEFLOW_FEATURES (needs libssl-dev, pkg-config)"
        ),
        other => bail!("unknown backend `{other}` (sim, images, video, mcap, v4l2, ros)"),
    }
}
