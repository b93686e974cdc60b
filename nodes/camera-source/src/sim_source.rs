//! The `sim` backend: the built-in simulator's car camera plus everything the car and the
//! glasses would publish, each stream at its own rate and in time order.

use crate::closed_loop::ClosedLoop;
use crate::pacing::Pacer;
use crate::Params;
use anyhow::{bail, Context, Result};
use gazeflow_node::msg::{time::now_ns, FrameInfo};
use gazeflow_node::{Lineage, Node, NodeError, Output};
use gazeflow_sim::lighting::Lighting;
use gazeflow_sim::streams::{drive, FrameRef, Sink, Stream};
use gazeflow_sim::world::ObstacleCounts;
use gazeflow_sim::Steering;
use gazeflow_sim::{Sim, SimConfig};

fn config(p: &Params) -> Result<SimConfig> {
    let [r, g, b] = p.tint[..] else {
        bail!("tint needs three gains [r, g, b], got {:?}", p.tint);
    };
    Ok(SimConfig {
        seed: p.seed,
        width: p.width,
        height: p.height,
        fps: p.fps,
        gaze_hz: p.gaze_hz,
        scene_width: p.scene_width,
        scene_height: p.scene_height,
        scene_fps: p.scene_fps,
        obstacles: ObstacleCounts {
            boxes: p.boxes,
            cars: p.cars,
        },
        lighting: Lighting {
            brightness: p.brightness,
            tint: [r, g, b],
            jitter: p.lighting_jitter,
        },
        ..SimConfig::default()
    })
}

/// Publishes each stream to its output, when the graph wires one.
struct OutputSink<'a> {
    node: &'a mut Node,
    outputs: Vec<(Stream, Output)>,
    pacer: Pacer,
    closed: Option<ClosedLoop>,
}

impl OutputSink<'_> {
    fn output(&mut self, stream: Stream) -> Option<&mut Output> {
        self.outputs
            .iter_mut()
            .find(|(s, _)| *s == stream)
            .map(|(_, o)| o)
    }
}

fn lineage(of: FrameRef) -> Lineage {
    Lineage {
        capture_ns: of.capture_ns,
        source_sequence: of.sequence,
    }
}

impl Sink for OutputSink<'_> {
    type Error = NodeError;

    fn wants(&self, stream: Stream) -> bool {
        self.outputs
            .iter()
            .any(|(s, o)| *s == stream && (stream != Stream::Scene || o.reader_count() > 0))
    }

    fn before(&mut self, event_ns: u64) -> bool {
        self.pacer.wait_until(event_ns);
        !self.node.should_stop()
    }

    fn image(
        &mut self,
        stream: Stream,
        info: FrameInfo,
        of: FrameRef,
        render: &mut dyn FnMut(&mut [u8]),
    ) -> Result<(), NodeError> {
        match self.output(stream) {
            Some(out) => out.send_image(info, lineage(of), render),
            None => Ok(()),
        }
    }

    fn message(&mut self, stream: Stream, payload: &[u8], of: FrameRef) -> Result<(), NodeError> {
        match self.output(stream) {
            Some(out) => out.send(payload, lineage(of)),
            None => Ok(()),
        }
    }

    fn steer(&mut self, sequence: u64) -> Result<Steering, NodeError> {
        match self.closed.as_mut() {
            Some(c) => c.steer(self.node, sequence),
            None => Ok(Steering::Expert),
        }
    }
}

/// Publishes the simulated drive until `frames` car frames went out or stop is requested;
/// in closed loop when the `command` input is wired.
pub fn run(node: &mut Node, p: &Params, realtime: bool, lockstep: bool) -> Result<()> {
    let closed = if node.has_input("command") {
        let c = ClosedLoop::new(p.actuation_delay_frames, p.command_timeout_ms, lockstep)?;
        tracing::info!(
            "closed loop: the car follows `command` ({} frames of actuation delay{}), the expert only publishes",
            p.actuation_delay_frames,
            if lockstep { ", lockstep" } else { "" }
        );
        Some(c)
    } else if lockstep {
        bail!("pace lockstep needs the `command` input wired (closed loop)");
    } else {
        None
    };
    let mut sim = Sim::new(config(p)?)?;
    let mut outputs = vec![(
        Stream::Frame,
        node.take_output("frame")
            .context("camera-source needs its `frame` output")?,
    )];
    for stream in &Stream::ALL[1..] {
        if let Ok(out) = node.take_output(stream.name()) {
            outputs.push((*stream, out));
        }
    }
    let mut sink = OutputSink {
        node,
        outputs,
        pacer: Pacer::new(realtime),
        closed,
    };
    let counts = drive(&mut sim, &mut sink, p.frames, now_ns())?;
    let stats = sim.stats();
    if let Some(c) = &sink.closed {
        tracing::info!(
            "closed loop: {} commands received, {} rejected, {} stale stops; {:.2} m along the centre line, {} laps, {} off-track events, mean |lateral| {:.3} m",
            c.received,
            c.rejected,
            c.stale_stops,
            stats.progress_m,
            stats.laps,
            stats.off_track_events,
            stats.mean_abs_lateral_m()
        );
    }
    tracing::info!(
        "sim seed {} sent {} frames and {} gaze samples ({} scene frames not rendered: no reader); drove {:.1} m, {} obstacle contacts",
        p.seed,
        counts.frames,
        counts.gaze_samples,
        counts.scenes_skipped,
        stats.distance_m,
        stats.collisions
    );
    Ok(())
}
