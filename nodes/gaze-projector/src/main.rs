//! Gaze projector: eye-tracker gaze in scene pixels in, gaze in car pixels per car frame out.

use anyhow::{bail, Context, Result};
use gazeflow_gaze::sync::RunClock;
use gazeflow_node::msg::{GazePoint, ImageView, PixelEncoding};
use gazeflow_node::{Event, InputMessage, Lineage, Node, Output};
use gazeflow_projector::calibration::Calibration;
use gazeflow_projector::project::{
    FrameGaze, Mapping, Projector, ProjectorParams, SceneError, SceneGaze,
};
use gazeflow_projector::register::{RegisterParams, Registrar};
use gazeflow_projector::track::TrackParams;
use serde::Deserialize;
use std::time::{Duration, Instant};

mod file_gaze;

#[derive(Deserialize)]
struct Params {
    mode: String,
    calibration: String,
    display_latency_ms: f64,
    smoothing: f64,
    extrapolate_ms: f64,
    max_wait_frames: usize,
    stall_ms: f64,
    min_inliers: usize,
    max_rms_px: f64,
    report_secs: f64,
    gaze_file: String,
    run_file: String,
    sync_car_frame: i64,
    sync_scene_frame: i64,
    sync_offset_ms: f64,
    car_fps: f64,
    scene_fps: f64,
}

fn mapping(p: &Params) -> Result<Mapping> {
    match p.mode.as_str() {
        "register" => {
            if !(0.0..=0.95).contains(&p.smoothing) {
                bail!("smoothing must be in 0..=0.95, got {}", p.smoothing);
            }
            let reg = Registrar::new(RegisterParams {
                min_inliers: p.min_inliers.max(8),
                max_rms_px: p.max_rms_px,
                ..RegisterParams::default()
            });
            if !(0.0..=120.0).contains(&p.extrapolate_ms) {
                bail!(
                    "extrapolate_ms must be in 0..=120, got {}",
                    p.extrapolate_ms
                );
            }
            let track = TrackParams {
                smoothing: p.smoothing,
                extrapolate_ns: (p.extrapolate_ms * 1e6) as u64,
                ..TrackParams::default()
            };
            Ok(Mapping::Register(Box::new(reg), track))
        }
        "fixed" => {
            if p.calibration.is_empty() {
                bail!("mode fixed needs `calibration`: a JSON file with scene_to_car");
            }
            Ok(Mapping::Fixed(
                Calibration::load(&p.calibration)?.homography(),
            ))
        }
        other => bail!("unknown mode `{other}` (register or fixed)"),
    }
}

/// Rate-limited log of why scene frames failed.
struct FailureLog {
    shown: u64,
}

impl FailureLog {
    fn note(&mut self, scene_seq: u64, e: &SceneError, failed: u64) {
        // The first few, then every hundredth: a lost screen must not flood the log.
        if self.shown < 5 || failed.is_multiple_of(100) {
            tracing::warn!("scene frame {scene_seq} not registered: {e} (no points from it)");
            self.shown += 1;
        }
    }
}

fn rgb_view(msg: &InputMessage) -> Result<ImageView<'_>, String> {
    let (info, px) = msg.image().map_err(|e| e.to_string())?;
    match info.encoding {
        PixelEncoding::Rgb8 | PixelEncoding::Bgr8 => {
            ImageView::of_frame(&info, px).map_err(|e| e.to_string())
        }
        other => Err(format!(
            "{} frames are not supported (rgb8 or bgr8)",
            other.name()
        )),
    }
}

fn publish(
    out: &mut Output,
    frames: Vec<FrameGaze>,
    lineage_of: impl Fn(&FrameGaze) -> Lineage,
) -> Result<()> {
    for f in frames {
        let pts: Vec<GazePoint> = f
            .points
            .iter()
            .map(|p| GazePoint {
                x_px: p.x,
                y_px: p.y,
                stamp_ns: p.stamp_ns,
            })
            .collect();
        out.send(&GazePoint::encode_list(&pts), lineage_of(&f))?;
    }
    Ok(())
}

/// What the receive loop keeps between messages.
struct Loop {
    proj: Projector,
    recorded: Option<(file_gaze::FileGaze, RunClock)>,
    fails: FailureLog,
    rejected: u64,
    frame_ns: u64,
}

impl Loop {
    fn frame(&mut self, msg: &InputMessage) {
        match rgb_view(msg) {
            Ok(view) => {
                let (seq, t) = (msg.header.source_sequence, msg.header.capture_ns);
                self.proj.car_frame(seq, t, view);
                if let Some((file, clock)) = &mut self.recorded {
                    clock.car_frame(seq, t);
                    file.feed_until(clock, t + self.frame_ns, &mut self.proj);
                }
            }
            Err(e) => {
                self.rejected += 1;
                tracing::warn!("car frame {} rejected: {e}", msg.header.sequence);
            }
        }
    }

    fn scene(&mut self, msg: &InputMessage) {
        match rgb_view(msg) {
            Ok(view) => {
                let t = match &mut self.recorded {
                    Some((_, clock)) => {
                        clock.scene_frame(msg.header.source_sequence, msg.header.capture_ns)
                    }
                    None => Some(msg.header.capture_ns),
                };
                let res = match t {
                    Some(t) => self.proj.scene_frame(t, view),
                    None => Err(SceneError::NoCarFrame),
                };
                if let Err(e) = res {
                    let failed = self.proj.stats().failed;
                    self.fails.note(msg.header.sequence, &e, failed);
                }
            }
            Err(e) => {
                self.rejected += 1;
                tracing::warn!("scene frame {} rejected: {e}", msg.header.sequence);
            }
        }
    }

    fn gaze(&mut self, msg: &InputMessage) {
        match GazePoint::decode_list(msg.payload()) {
            Ok(points) => {
                let samples: Vec<SceneGaze> = points
                    .iter()
                    .map(|g| SceneGaze {
                        stamp_ns: g.stamp_ns,
                        x: g.x_px,
                        y: g.y_px,
                    })
                    .collect();
                self.proj.gaze(&samples);
                if samples.is_empty() {
                    // A blink: the tracker is alive; its clock is at least the publish time
                    // of the car frame it was sent against.
                    self.proj.gaze_reached(msg.header.capture_ns);
                }
            }
            Err(e) => {
                self.rejected += 1;
                tracing::warn!("gaze message {} rejected: {e}", msg.header.sequence);
            }
        }
    }
}

/// The projector and the recorded gaze (if a file replaces the gaze input) from the params.
fn setup(node: &Node, p: &Params) -> Result<Loop> {
    let proj = Projector::new(ProjectorParams {
        mapping: mapping(p)?,
        display_latency_ns: (p.display_latency_ms.max(0.0) * 1e6) as u64,
        max_wait_frames: p.max_wait_frames.max(1),
    });
    let recorded = file_gaze::open(&file_gaze::RunParams {
        gaze_file: &p.gaze_file,
        run_file: &p.run_file,
        sync_car_frame: p.sync_car_frame,
        sync_scene_frame: p.sync_scene_frame,
        sync_offset_ms: p.sync_offset_ms,
        car_fps: p.car_fps,
        scene_fps: p.scene_fps,
    })?;
    if recorded.is_none() && !node.has_input("gaze") {
        bail!("no gaze: connect the `gaze` input or set gaze_file / run_file");
    }
    if proj.wants_scenes() && !node.has_input("scene") {
        bail!("mode register needs the `scene` input (the glasses' scene camera), or use mode fixed with a calibration");
    }
    Ok(Loop {
        proj,
        recorded,
        fails: FailureLog { shown: 0 },
        rejected: 0,
        frame_ns: (1e9 / p.car_fps.max(1e-3)) as u64,
    })
}

fn lineage_of(f: &FrameGaze) -> Lineage {
    Lineage {
        capture_ns: f.capture_ns,
        source_sequence: f.sequence,
    }
}

fn main() -> Result<()> {
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    let mut out = node
        .take_output("points")
        .context("gaze-projector needs its `points` output")?;
    let mut l = setup(&node, &p)?;
    let report_every = (p.report_secs > 0.0).then(|| Duration::from_secs_f64(p.report_secs));
    let mut last_report = Instant::now();
    let stall = Duration::from_secs_f64(p.stall_ms.max(1.0) / 1e3);
    let (mut last_gaze, mut last_scene) = (Instant::now(), Instant::now());
    while let Some(event) = node.recv()? {
        let Event::Input(msg) = event else { continue };
        let is_frame = &*msg.input == "frame";
        match &*msg.input {
            "frame" => l.frame(&msg),
            "scene" => {
                last_scene = Instant::now();
                if l.proj.wants_scenes() {
                    l.scene(&msg);
                }
            }
            "gaze" => {
                last_gaze = Instant::now();
                if l.recorded.is_none() {
                    l.gaze(&msg);
                }
            }
            _ => {}
        }
        drop(msg);
        publish(&mut out, l.proj.ready(), lineage_of)?;
        let quiet = (l.recorded.is_none() && last_gaze.elapsed() > stall)
            || (l.proj.wants_scenes() && last_scene.elapsed() > stall);
        if is_frame && quiet {
            publish(&mut out, l.proj.flush_stalled(), lineage_of)?;
        }
        if report_every.is_some_and(|d| last_report.elapsed() >= d) {
            last_report = Instant::now();
            report(&l.proj, l.rejected);
        }
    }
    publish(&mut out, l.proj.finish(), lineage_of)?;
    report(&l.proj, l.rejected);
    if let Some((file, _)) = &l.recorded {
        tracing::info!("{}", file.summary());
    }
    Ok(())
}

fn report(proj: &Projector, rejected: u64) {
    let s = proj.stats();
    tracing::info!(
        "{} car frames, {} scene frames ({} registered, {} failed), {} gaze samples: {} inside, {} outside the frame, {} without a registration, {} late; {} malformed messages rejected",
        s.frames, s.scenes, s.registered, s.failed, s.gaze, s.inside, s.outside, s.unregistered, s.late, rejected
    );
}
