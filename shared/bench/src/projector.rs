//! Gaze projection on simulated drives, where the truth is known: the projector sees what the
//! node sees (car frames, scene views, gaze in scene pixels, in stream order) and every point
//! it hands out is compared with the simulator's exact gaze in car pixels.

use super::percentile;
use anyhow::Result;
use gazeflow_msg::ImageView;
use gazeflow_projector::project::{Mapping, Projector, ProjectorParams, SceneGaze};
use gazeflow_projector::track::TrackParams;
use gazeflow_sim::{Due, Sim, SimConfig};
use serde::Serialize;
use std::collections::HashMap;
use std::time::Instant;

#[derive(Serialize)]
struct Case {
    seed: u64,
    smoothing: f64,
    extrapolate_ms: f64,
    frames: u64,
    scenes: u64,
    registered_pct: f64,
    gaze_samples: u64,
    compared: usize,
    median_err_px: f64,
    p95_err_px: f64,
    max_err_px: f64,
    outside: u64,
    unregistered: u64,
    /// Simulated time from a car frame's capture to its points going out: what the
    /// projector waits for (the frame's display window, gaze, registration), not compute.
    wait_p50_ms: f64,
    wait_p99_ms: f64,
    ms_per_frame: f64,
    fps: f64,
}

/// One simulated drive through the projector: errors against the truth, waits, busy time.
struct Drive {
    sim: Sim,
    cfg: SimConfig,
    proj: Projector,
    truth: HashMap<u64, (f32, f32)>,
    errs: Vec<f64>,
    waits: Vec<f64>,
    busy: f64,
    frames: u64,
}

impl Drive {
    fn compare(&mut self, out: Vec<gazeflow_projector::project::FrameGaze>) {
        for f in out {
            for p in f.points {
                if let Some(&(x, y)) = self.truth.get(&p.stamp_ns) {
                    self.errs.push(((p.x - x) as f64).hypot((p.y - y) as f64));
                }
            }
        }
    }

    /// Feeds one simulator event; false at the end of the drive.
    fn step(&mut self, frame: &mut [u8], scene: &mut [u8], frames: u64) -> Result<bool> {
        let due = self.sim.advance();
        let t_ns = self.sim.event_time_ns();
        let (fw, fh) = (self.cfg.width, self.cfg.height);
        let (sw, sh) = (self.cfg.scene_width, self.cfg.scene_height);
        match due {
            Due::Frame if self.frames >= frames => return Ok(false),
            Due::Frame => {
                self.sim.render_frame(frame);
                let t = Instant::now();
                let view = ImageView::packed(frame, (fw as usize, fh as usize), 3)?;
                self.proj.car_frame(self.frames, t_ns, view);
                self.busy += t.elapsed().as_secs_f64();
                self.frames += 1;
            }
            Due::Scene => {
                self.sim.render_scene(scene);
                let t = Instant::now();
                let view = ImageView::packed(scene, (sw as usize, sh as usize), 3)?;
                let _ = self.proj.scene_frame(t_ns, view);
                self.busy += t.elapsed().as_secs_f64();
            }
            Due::Gaze => {
                let g = self.sim.gaze();
                let t = Instant::now();
                match (g.scene_px, g.car_px) {
                    (Some(s), Some(c)) => {
                        self.truth.insert(t_ns, (c.x, c.y));
                        let sample = SceneGaze {
                            stamp_ns: t_ns,
                            x: s.x,
                            y: s.y,
                        };
                        self.proj.gaze(&[sample]);
                    }
                    _ => self.proj.gaze_reached(t_ns),
                }
                self.busy += t.elapsed().as_secs_f64();
            }
        }
        let t = Instant::now();
        let out = self.proj.ready();
        self.busy += t.elapsed().as_secs_f64();
        let waits = out
            .iter()
            .map(|f| t_ns.saturating_sub(f.capture_ns) as f64 / 1e6);
        self.waits.extend(waits);
        self.compare(out);
        Ok(true)
    }
}

fn run_case(seed: u64, frames: u64, smoothing: f64, extrapolate_ms: f64) -> Result<Case> {
    let cfg = SimConfig {
        seed,
        ..SimConfig::default()
    };
    let sim = Sim::new(cfg.clone())?;
    let mut frame = vec![0u8; sim.frame_len()];
    let mut scene = vec![0u8; sim.scene_len()];
    let track = TrackParams {
        smoothing,
        extrapolate_ns: (extrapolate_ms.max(0.0) * 1e6) as u64,
        ..TrackParams::default()
    };
    let proj = Projector::new(ProjectorParams {
        mapping: Mapping::Register(Box::default(), track),
        ..ProjectorParams::default()
    });
    let mut d = Drive {
        sim,
        cfg,
        proj,
        truth: HashMap::new(),
        errs: Vec::new(),
        waits: Vec::new(),
        busy: 0.0,
        frames: 0,
    };
    while d.step(&mut frame, &mut scene, frames)? {}
    let rest = d.proj.finish();
    d.compare(rest);
    d.errs.sort_by(f64::total_cmp);
    d.waits.sort_by(f64::total_cmp);
    let st = d.proj.stats();
    let ms = d.busy * 1e3 / d.frames.max(1) as f64;
    let (errs, waits) = (&d.errs, &d.waits);
    Ok(Case {
        seed,
        smoothing,
        extrapolate_ms,
        frames: d.frames,
        scenes: st.scenes,
        registered_pct: 100.0 * st.registered as f64 / st.scenes.max(1) as f64,
        gaze_samples: st.gaze,
        compared: errs.len(),
        median_err_px: percentile(errs, 0.5),
        p95_err_px: percentile(errs, 0.95),
        max_err_px: errs.last().copied().unwrap_or(0.0),
        outside: st.outside,
        unregistered: st.unregistered,
        wait_p50_ms: percentile(waits, 0.5),
        wait_p99_ms: percentile(waits, 0.99),
        ms_per_frame: ms,
        fps: 1e3 / ms.max(1e-9),
    })
}

/// Entry point of `gazeflow bench projector`.
pub fn main(
    json: bool,
    frames: u64,
    seeds: &[u64],
    smoothing: &[f64],
    extrapolate_ms: &[f64],
) -> Result<i32> {
    let mut cases = Vec::new();
    for &seed in seeds {
        for &s in smoothing {
            for &x in extrapolate_ms {
                let c = run_case(seed, frames, s, x)?;
                if json {
                    println!("{}", serde_json::to_string(&c)?);
                }
                cases.push(c);
            }
        }
    }
    if json {
        return Ok(0);
    }
    println!("gaze projector on simulated drives (848x480 car, 960x540 scene view, 60 Hz gaze), one core;");
    println!("error = projected gaze vs the simulator's exact gaze in car pixels; targets: median <= 2 px, p95 <= 6 px, >= 98% registered, >= 30 fps");
    println!(
        "{:>5} {:>6} {:>6} {:>6} {:>11} {:>8} {:>11} {:>9} {:>8} {:>8} {:>8} {:>9} {:>9} {:>13} {:>7}",
        "seed",
        "smooth",
        "extrap",
        "frames",
        "registered",
        "compared",
        "median_px",
        "p95_px",
        "max_px",
        "outside",
        "unreg",
        "wait_p50",
        "wait_p99",
        "ms_per_frame",
        "fps"
    );
    for c in &cases {
        println!(
            "{:>5} {:>6.2} {:>6.0} {:>6} {:>10.1}% {:>8} {:>11.3} {:>9.3} {:>8.2} {:>8} {:>8} {:>9.1} {:>9.1} {:>13.2} {:>7.1}",
            c.seed,
            c.smoothing,
            c.extrapolate_ms,
            c.frames,
            c.registered_pct,
            c.compared,
            c.median_err_px,
            c.p95_err_px,
            c.max_err_px,
            c.outside,
            c.unregistered,
            c.wait_p50_ms,
            c.wait_p99_ms,
            c.ms_per_frame,
            c.fps
        );
    }
    Ok(0)
}
