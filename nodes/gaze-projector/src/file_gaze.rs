//! Gaze replayed from an eye-tracker export (a recorded run) instead of a live input, with
//! scene frames and gaze moved onto the car frames' clock by the run's sync pair.

use anyhow::{Context, Result};
use gazeflow_gaze::run_file::RunFile;
use gazeflow_gaze::sync::{RunClock, SyncPair};
use gazeflow_gaze::vps19::Vps19Tsv;
use gazeflow_gaze::{GazeSample, GazeSource};
use gazeflow_projector::project::{Projector, SceneGaze};
use std::path::Path;

/// Where a recorded run's gaze and clocks come from (node params).
pub struct RunParams<'a> {
    pub gaze_file: &'a str,
    pub run_file: &'a str,
    pub sync_car_frame: i64,
    pub sync_scene_frame: i64,
    pub sync_offset_ms: f64,
    pub car_fps: f64,
    pub scene_fps: f64,
}

/// A gaze file being replayed, one sample of look-ahead.
pub struct FileGaze {
    source: Vps19Tsv,
    next: Option<GazeSample>,
    done: bool,
    /// Samples before the car video's start (dropped).
    pub before_start: u64,
}

/// Opens the run's gaze file and clock, or `None` when the params name no recorded run.
pub fn open(p: &RunParams) -> Result<Option<(FileGaze, RunClock)>> {
    let manual = p.sync_car_frame >= 0 || p.sync_scene_frame >= 0;
    if p.gaze_file.is_empty() && p.run_file.is_empty() {
        if manual {
            anyhow::bail!("sync_car_frame/sync_scene_frame need gaze_file or run_file");
        }
        return Ok(None);
    }
    if !(p.car_fps > 0.0 && p.scene_fps > 0.0) {
        anyhow::bail!("car_fps and scene_fps must be > 0");
    }
    let run = if p.run_file.is_empty() {
        None
    } else {
        Some(RunFile::open(Path::new(p.run_file))?)
    };
    let tsv = if p.gaze_file.is_empty() {
        run.as_ref()
            .map(|r| r.gaze_tsv.clone())
            .context("no gaze file")?
    } else {
        p.gaze_file.into()
    };
    let pair = if manual {
        SyncPair {
            car_frame: p.sync_car_frame.max(0) as usize,
            scene_frame: p.sync_scene_frame.max(0) as usize,
        }
    } else {
        run.as_ref()
            .and_then(|r| r.sync.first().copied())
            .unwrap_or(SyncPair {
                car_frame: 0,
                scene_frame: 0,
            })
    };
    let clock = RunClock::new(
        pair,
        p.car_fps,
        p.scene_fps,
        (p.sync_offset_ms * 1e6).round() as i64,
    );
    let source = Vps19Tsv::open(&tsv)?;
    tracing::info!(
        "gaze from {}; car frame {} = scene frame {} (offset {:.3} ms)",
        source.describe(),
        pair.car_frame,
        pair.scene_frame,
        clock.offset_ns as f64 / 1e6
    );
    Ok(Some((
        FileGaze {
            source,
            next: None,
            done: false,
            before_start: 0,
        },
        clock,
    )))
}

impl FileGaze {
    /// Hands the projector every sample up to `t_end` (car clock) and says gaze got there.
    pub fn feed_until(&mut self, clock: &RunClock, t_end: u64, proj: &mut Projector) {
        loop {
            if self.next.is_none() && !self.done {
                match self.source.next_sample() {
                    Ok(Some(s)) => self.next = Some(s),
                    Ok(None) => self.done = true,
                    Err(e) => {
                        tracing::warn!("gaze file stops here: {e}");
                        self.done = true;
                    }
                }
            }
            let Some(s) = self.next else { break };
            let Some(t) = clock.scene_time(s.video_time_ns) else {
                self.before_start += 1;
                self.next = None;
                continue;
            };
            if t >= t_end {
                break;
            }
            proj.gaze(&[SceneGaze {
                stamp_ns: t,
                x: s.scene_px.0,
                y: s.scene_px.1,
            }]);
            self.next = None;
        }
        proj.gaze_reached(t_end);
    }

    /// What the reader skipped, for the end-of-run summary.
    pub fn summary(&self) -> String {
        let k = self.source.skipped;
        format!(
            "gaze file: {} rows without gaze, {} malformed{}, {} before the car video's start",
            k.no_gaze,
            k.malformed,
            self.source
                .first_problem
                .as_ref()
                .map(|p| format!(" (first: {p})"))
                .unwrap_or_default(),
            self.before_start
        )
    }
}
