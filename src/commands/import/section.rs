//! One section of a run into one recording: car frames, scene frames and gaze merged in car-clock
//! order and fed to the gaze projector (the node's own code), each car frame's projected gaze
//! to the heatmap aggregator, and the command in force at each frame written beside it.

use super::bag_data::command_at;
use super::sources::{self, Pic, Running, Want};
use super::write::{Of, Out, Writer};
use super::{CarSource, Plan};
use anyhow::Result;
use gazeflow_heatmap::{Aggregator, HeatmapParams};
use gazeflow_msg::{GazePoint, ImageView};
use gazeflow_projector::project::{FrameGaze, Projector, ProjectorParams, SceneGaze};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

/// Scene frames and gaze are taken from this long before the section's first frame and after
/// its last (registration and the track need a little lead).
const MARGIN_NS: i64 = 1_000_000_000;

/// What one section gave.
#[derive(Debug, Default, Clone)]
pub struct SectionReport {
    /// Car frames written.
    pub frames: u64,
    /// Car frames with at least one gaze point.
    pub frames_with_gaze: u64,
    /// Car frames with a command.
    pub frames_with_command: u64,
    /// Projector counters.
    pub stats: gazeflow_projector::project::ProjectorStats,
}

struct Run<'a> {
    plan: &'a Plan,
    w: Writer,
    projector: Projector,
    heat: Option<Aggregator>,
    report: SectionReport,
    scene_of: Of,
    /// Scene frames seen (each one's own number, as the glasses' camera would count).
    scenes: u64,
}

impl Run<'_> {
    fn capture(&self, rel_ns: i64) -> Option<u64> {
        u64::try_from(self.plan.epoch_ns as i64 + rel_ns)
            .ok()
            .filter(|&t| t > 0)
    }

    fn car(&mut self, p: &Pic, seq: u64) -> Result<()> {
        let rel = p.t_ns as i64 - self.plan.car_t0_ns as i64;
        let Some(capture_ns) = self.capture(rel) else {
            return Ok(());
        };
        let of = Of {
            sequence: seq,
            capture_ns,
        };
        self.w.image(Out::Frame, of, p.width, p.height, &p.rgb)?;
        if let Some(c) = command_at(&self.plan.commands, capture_ns, self.plan.max_age_ns) {
            self.w.command(of, c)?;
            self.report.frames_with_command += 1;
        }
        self.report.frames += 1;
        if self.heat.is_none() {
            let hp = HeatmapParams {
                sigma_px: self.plan.sigma_px,
                ..HeatmapParams::default()
            };
            self.heat = Some(Aggregator::new(p.width as usize, p.height as usize, hp));
        }
        let view = ImageView::packed(&p.rgb, (p.width as usize, p.height as usize), 3)?;
        self.projector.car_frame(seq, capture_ns, view);
        self.emit_ready()
    }

    fn scene(&mut self, p: &Pic) -> Result<()> {
        let rel = p.t_ns as i64 + self.plan.scene_to_car_ns;
        let Some(capture_ns) = self.capture(rel) else {
            return Ok(());
        };
        let view = ImageView::packed(&p.rgb, (p.width as usize, p.height as usize), 3)?;
        // A failed registration is counted by the projector; the frame is kept all the same.
        let _ = self.projector.scene_frame(capture_ns, view);
        let of = Of {
            sequence: self.scenes,
            capture_ns,
        };
        self.scenes += 1;
        self.scene_of = of;
        if !self.plan.no_scene {
            self.w.image(Out::Scene, of, p.width, p.height, &p.rgb)?;
        }
        Ok(())
    }

    fn gaze(&mut self, rel_ns: i64, x: f32, y: f32) -> Result<()> {
        let Some(stamp_ns) = self.capture(rel_ns) else {
            return Ok(());
        };
        self.projector.gaze(&[SceneGaze { stamp_ns, x, y }]);
        let point = GazePoint {
            x_px: x,
            y_px: y,
            stamp_ns,
        };
        self.w.gaze(Out::Gaze, self.scene_of, &[point])?;
        self.emit_ready()
    }

    fn emit_ready(&mut self) -> Result<()> {
        for fg in self.projector.ready() {
            self.emit(fg)?;
        }
        Ok(())
    }

    fn emit(&mut self, fg: FrameGaze) -> Result<()> {
        let of = Of {
            sequence: fg.sequence,
            capture_ns: fg.capture_ns,
        };
        let points: Vec<GazePoint> = fg
            .points
            .iter()
            .map(|g| GazePoint {
                x_px: g.x,
                y_px: g.y,
                stamp_ns: g.stamp_ns,
            })
            .collect();
        if !points.is_empty() {
            self.report.frames_with_gaze += 1;
        }
        self.w.gaze(Out::Points, of, &points)?;
        if let Some(heat) = self.heat.as_mut() {
            let xy: Vec<(f32, f32)> = points.iter().map(|p| (p.x_px, p.y_px)).collect();
            heat.update(&xy);
            let (w, h) = (heat.width() as u32, heat.height() as u32);
            let heat = &*heat;
            self.w.attention(of, w, h, |px| heat.write_mono8(px))?;
        }
        Ok(())
    }
}

fn start_car(plan: &Plan, frames: Range<usize>) -> Result<Running> {
    let keep: sources::Filter = Box::new(move |i, _| {
        if i >= frames.end {
            Want::Stop
        } else if i >= frames.start {
            Want::Keep
        } else {
            Want::Skip
        }
    });
    match &plan.car {
        CarSource::Video(path) => sources::video(path.clone(), keep),
        CarSource::Bag { path, topic } => sources::bag_images(path.clone(), topic.clone(), keep),
    }
}

fn start_scene(plan: &Plan, window: (i64, i64)) -> Result<Option<Running>> {
    let Some(path) = plan.scene.clone() else {
        return Ok(None);
    };
    let shift = plan.scene_to_car_ns;
    let keep: sources::Filter = Box::new(move |_, pts| {
        let rel = pts as i64 + shift;
        if rel > window.1 {
            Want::Stop
        } else if rel >= window.0 {
            Want::Keep
        } else {
            Want::Skip
        }
    });
    sources::video(path, keep).map(Some)
}

/// Feeds the three streams in car-clock order until all are spent.
fn merge(
    run: &mut Run<'_>,
    car: &Running,
    scene: Option<&Running>,
    gaze: &[(i64, f32, f32)],
    bar: &indicatif::ProgressBar,
) -> Result<()> {
    let plan = run.plan;
    let mut gaze = gaze.iter().peekable();
    let mut next_car = car.rx.recv().ok();
    let mut next_scene = scene.and_then(|s| s.rx.recv().ok());
    let mut seq = 0u64;
    loop {
        let tc = next_car
            .as_ref()
            .map(|p| p.t_ns as i64 - plan.car_t0_ns as i64);
        let ts = next_scene
            .as_ref()
            .map(|p| p.t_ns as i64 + plan.scene_to_car_ns);
        let tg = gaze.peek().map(|g| g.0);
        let Some(t) = [tc, ts, tg].into_iter().flatten().min() else {
            return Ok(());
        };
        if tc == Some(t) {
            if let Some(p) = next_car.take() {
                run.car(&p, seq)?;
                seq += 1;
                bar.inc(1);
            }
            next_car = car.rx.recv().ok();
        } else if ts == Some(t) {
            if let Some(p) = next_scene.take() {
                run.scene(&p)?;
            }
            next_scene = scene.and_then(|s| s.rx.recv().ok());
        } else if let Some(&(t, x, y)) = gaze.next() {
            run.gaze(t, x, y)?;
        }
    }
}

/// Imports car frames `frames` into `out`; `bar` counts frames.
pub fn import(
    plan: &Plan,
    frames: Range<usize>,
    out: &Path,
    bar: &indicatif::ProgressBar,
    mut facts: BTreeMap<String, String>,
) -> Result<SectionReport> {
    let rel = |i: usize| plan.car_times[i] as i64 - plan.car_t0_ns as i64;
    let window = (
        rel(frames.start) - MARGIN_NS,
        rel(frames.end - 1) + MARGIN_NS,
    );
    let mut outs = vec![
        Out::Frame,
        Out::Gaze,
        Out::Points,
        Out::Attention,
        Out::Expert,
    ];
    if !plan.no_scene && plan.scene.is_some() {
        outs.insert(1, Out::Scene);
    }
    let mut run = Run {
        plan,
        w: Writer::create(out, &outs, plan.codec)?,
        projector: Projector::new(ProjectorParams::default()),
        heat: None,
        report: SectionReport::default(),
        scene_of: Of {
            sequence: 0,
            capture_ns: 0,
        },
        scenes: 0,
    };
    let car = start_car(plan, frames.clone())?;
    let scene = start_scene(plan, window)?;
    let g0 = plan.gaze.partition_point(|g| g.0 < window.0);
    let g1 = plan.gaze.partition_point(|g| g.0 <= window.1);
    merge(&mut run, &car, scene.as_ref(), &plan.gaze[g0..g1], bar)?;
    for fg in run.projector.finish() {
        run.emit(fg)?;
    }
    car.join()?;
    if let Some(s) = scene {
        s.join()?;
    }
    run.report.stats = run.projector.stats();
    let r = &run.report;
    for (k, v) in [
        ("frames", r.frames),
        ("frames_with_gaze", r.frames_with_gaze),
        ("frames_with_command", r.frames_with_command),
    ] {
        facts.insert(k.into(), v.to_string());
    }
    let report = run.report.clone();
    run.w.finish(facts)?;
    Ok(report)
}
