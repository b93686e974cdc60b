//! Policy: camera frames (and, for a model trained with marks, their attention points) in,
//! drive commands out, newest frame first.

mod limits;

use anyhow::{bail, Context, Result};
use gazeflow_node::msg::{GazePoint, PixelEncoding};
use gazeflow_node::pairing::{Dropped, Pairing, MAX_PENDING};
use gazeflow_node::timing::Latencies;
use gazeflow_node::{Event, InputMessage, Lineage, Node, Output};
use gazeflow_policy::Policy;
use limits::Limits;
use serde::Deserialize;
use std::collections::VecDeque;
use std::path::Path;
use std::time::{Duration, Instant};

#[derive(Deserialize)]
struct Params {
    model: String,
    backend: String,
    max_steering_rad: f32,
    max_speed_mps: f32,
    points_wait_ms: f64,
    every_frame: bool,
    report_secs: f64,
}

/// A frame copied out of shared memory while it waits for its points.
struct Frame {
    rgb: Vec<u8>,
    width: usize,
    height: usize,
    stride: usize,
    lineage: Lineage,
}

/// Rate, latency and what was dropped or clamped.
#[derive(Default)]
struct Stats {
    received: u64,
    processed: u64,
    skipped: u64,
    rejected: u64,
    clamped: u64,
    infer: Latencies,
}

impl Stats {
    fn line(&self, since: Instant, dropped: Dropped) -> String {
        format!(
            "{} frames received, {} commands ({:.2} per s), {} skipped for newer ones, {} without their points in time, {} stray point lists, {} rejected, {} clamped to the limits; inference {}",
            self.received,
            self.processed,
            self.processed as f64 / since.elapsed().as_secs_f64().max(1e-9),
            self.skipped + dropped.for_newer,
            dropped.unpaired,
            dropped.stray,
            self.rejected,
            self.clamped,
            self.infer.summary()
        )
    }
}

/// The frame's pixels, if it is an rgb8 frame.
fn frame_of(msg: &InputMessage) -> Result<Frame, String> {
    let (info, px) = msg.image().map_err(|e| e.to_string())?;
    if info.encoding != PixelEncoding::Rgb8 {
        return Err(format!("{}, not rgb8", info.encoding.name()));
    }
    Ok(Frame {
        rgb: px.to_vec(),
        width: info.width as usize,
        height: info.height as usize,
        stride: info.stride as usize,
        lineage: msg.lineage(),
    })
}

struct Runner {
    policy: Policy,
    limits: Limits,
    out: Output,
    stats: Stats,
}

impl Runner {
    /// Runs the policy on `frame` with its points and publishes the clamped command.
    fn process(&mut self, frame: &Frame, points: &[(f32, f32)]) -> Result<()> {
        let t = Instant::now();
        let size = (frame.width, frame.height);
        let raw = match self.policy.command(&frame.rgb, size, frame.stride, points) {
            Ok(c) => c,
            Err(e) => {
                self.stats.rejected += 1;
                let seq = frame.lineage.source_sequence;
                tracing::warn!("frame {seq} rejected: {e}");
                return Ok(());
            }
        };
        let (cmd, clamped) = self.limits.apply(raw);
        self.stats.clamped += u64::from(clamped);
        self.out.send(&cmd.encode(), frame.lineage)?;
        self.stats.infer.since(t);
        self.stats.processed += 1;
        Ok(())
    }
}

/// Frames waiting to be processed, and how they are chosen.
struct Waiting {
    /// A model with marks pairs frames with their points.
    marks: bool,
    /// Every frame in order (lockstep closed loop), else the newest.
    every_frame: bool,
    pairing: Pairing<Frame, Vec<(f32, f32)>>,
    frames: VecDeque<Frame>,
}

impl Waiting {
    /// The next frame to process and its points.
    fn next(&mut self) -> Option<(Frame, Vec<(f32, f32)>)> {
        if self.marks {
            self.pairing.expire(Instant::now());
            let ready = if self.every_frame {
                self.pairing.take_oldest_ready()
            } else {
                self.pairing.take_ready()
            };
            return ready.map(|(_, f, p)| (f, p));
        }
        self.frames.pop_front().map(|f| (f, Vec::new()))
    }
}

/// Files an arriving frame or point list.
fn take(msg: &InputMessage, stats: &mut Stats, w: &mut Waiting) {
    let seq = msg.header.source_sequence;
    if &*msg.input == "frame" {
        stats.received += 1;
        match frame_of(msg) {
            Ok(f) if w.marks => w.pairing.frame(seq, f, Instant::now()),
            Ok(f) => {
                if !w.every_frame || w.frames.len() >= MAX_PENDING {
                    stats.skipped += w.frames.len() as u64;
                    w.frames.clear();
                }
                w.frames.push_back(f);
            }
            Err(e) => {
                stats.rejected += 1;
                tracing::warn!("frame {} rejected: {e}", msg.header.sequence);
            }
        }
    } else if w.marks {
        match GazePoint::decode_list(msg.payload()) {
            Ok(p) => w
                .pairing
                .companion(seq, p.iter().map(|p| (p.x_px, p.y_px)).collect()),
            Err(e) => {
                stats.rejected += 1;
                tracing::warn!("points {} rejected: {e}", msg.header.sequence);
            }
        }
    }
}

/// Loads the policy named by the params; whether it takes attention marks.
fn load(node: &Node, p: &Params) -> Result<(Policy, bool)> {
    let dev = gazeflow_nn::backend::device(&p.backend)?;
    let policy = Policy::load(Path::new(&p.model), &dev)
        .with_context(|| format!("policy model {}", p.model))?;
    let marks = policy.wants_points();
    if marks && !node.has_input("points") {
        bail!(
            "{} was trained with {} attention marks: wire the `points` input",
            p.model,
            policy.config().marks.name()
        );
    }
    let cfg = policy.config();
    tracing::info!(
        "{} (marks {}, {}x{} input) on {}; limits ±{} rad, 0..{} m/s",
        p.model,
        cfg.marks.name(),
        cfg.input[0],
        cfg.input[1],
        p.backend,
        p.max_steering_rad,
        p.max_speed_mps
    );
    Ok((policy, marks))
}

fn main() -> Result<()> {
    gazeflow_nn::alloc::keep_freed_memory();
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    if !(p.points_wait_ms.is_finite() && p.points_wait_ms >= 0.0) {
        bail!("points_wait_ms must be 0 or more");
    }
    let limits = Limits::new(p.max_steering_rad, p.max_speed_mps)?;
    let (policy, marks) = load(&node, &p)?;
    let out = node
        .take_output("command")
        .context("policy needs its `command` output")?;
    let mut runner = Runner {
        policy,
        limits,
        out,
        stats: Stats::default(),
    };
    let wait = Duration::from_secs_f64(p.points_wait_ms / 1e3);
    let mut w = Waiting {
        marks,
        every_frame: p.every_frame,
        pairing: Pairing::new(wait),
        frames: VecDeque::new(),
    };
    let start = Instant::now();
    let mut last = Instant::now();
    let every = (p.report_secs > 0.0).then(|| Duration::from_secs_f64(p.report_secs));
    // Everything already queued is read before anything runs, so the newest frame (or the
    // newest frame with its points) is the one processed.
    let mut drained = false;
    loop {
        let timeout = if drained {
            w.pairing
                .next_deadline()
                .map_or(Duration::from_millis(100), |d| {
                    d.saturating_duration_since(Instant::now())
                })
        } else {
            Duration::ZERO
        };
        match node.recv_timeout(timeout)? {
            Some(Event::Input(msg)) => {
                drained = false;
                take(&msg, &mut runner.stats, &mut w);
            }
            Some(_) => drained = false,
            None if node.is_finished() && w.frames.is_empty() => break,
            None => {
                drained = true;
                if let Some((f, points)) = w.next() {
                    runner.process(&f, &points)?;
                    drained = false;
                }
            }
        }
        if every.is_some_and(|d| last.elapsed() >= d) {
            last = Instant::now();
            tracing::info!("{}", runner.stats.line(start, w.pairing.dropped));
        }
    }
    tracing::info!("{}", runner.stats.line(start, w.pairing.dropped));
    Ok(())
}
