//! Policy: camera frames (and, for a model trained with marks, their attention points) in,
//! drive commands out, newest frame first.

mod limits;

use anyhow::{bail, Context, Result};
use gazeflow_node::frame_loop::{self, FrameCounts, FrameModel, FrameQueue, OwnedFrame};
use gazeflow_node::msg::GazePoint;
use gazeflow_node::pairing::Dropped;
use gazeflow_node::{InputMessage, Node, NodeError, Output};
use gazeflow_policy::Policy;
use limits::Limits;
use serde::Deserialize;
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

/// The policy, the car's limits and the output.
struct Runner {
    policy: Policy,
    limits: Limits,
    out: Output,
    clamped: u64,
}

type Queue = FrameQueue<OwnedFrame, Vec<(f32, f32)>>;

impl FrameModel for Runner {
    type Frame = OwnedFrame;
    type Companion = Vec<(f32, f32)>;

    /// A frame waits for its points when the policy draws marks; point lists are its
    /// companions.
    fn file(&mut self, msg: InputMessage, queue: &mut Queue, counts: &mut FrameCounts) {
        frame_loop::file_frame_or(msg, queue, counts, "points", |m| {
            let points = GazePoint::decode_list(m.payload()).map_err(|e| e.to_string())?;
            Ok(points.iter().map(|p| (p.x_px, p.y_px)).collect())
        });
    }

    /// Runs the policy on `frame` with its points and publishes the clamped command.
    fn process(
        &mut self,
        frame: OwnedFrame,
        points: Option<Vec<(f32, f32)>>,
        counts: &mut FrameCounts,
    ) -> Result<(), NodeError> {
        let t = Instant::now();
        let points = points.unwrap_or_default();
        let raw = match self.policy.command(frame.view(), &points) {
            Ok(c) => c,
            Err(e) => {
                counts.reject("frame", frame.lineage.source_sequence, &e);
                return Ok(());
            }
        };
        let (cmd, clamped) = self.limits.apply(raw);
        self.clamped += u64::from(clamped);
        self.out.send(&cmd.encode(), frame.lineage)?;
        counts.infer.since(t);
        counts.processed += 1;
        Ok(())
    }

    fn line(&self, counts: &FrameCounts, since: Instant, dropped: Dropped) -> String {
        format!(
            "{}, {}, {} clamped to the limits; inference {}",
            counts.head(since, "commands", dropped),
            counts.paired(dropped, "points", "point lists"),
            self.clamped,
            counts.infer.summary()
        )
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
        clamped: 0,
    };
    let queue = if marks {
        FrameQueue::paired(
            Duration::from_secs_f64(p.points_wait_ms / 1e3),
            p.every_frame,
        )
    } else {
        FrameQueue::alone(p.every_frame)
    };
    let every = frame_loop::report_period(p.report_secs);
    frame_loop::run(&mut node, &mut runner, queue, every)?;
    Ok(())
}
