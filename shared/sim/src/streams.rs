//! A drive as gazeflow messages: the one loop that turns simulator events into the six streams
//! a car with eye-tracking glasses publishes, shared by the camera-source node (into shared
//! memory) and `gazeflow sim record` (into an MCAP file), so both give the same messages.

use crate::{Due, Sim, Steering};
use gazeflow_msg::{Detection, DriveCommand, FrameInfo, GazePoint, MessageKind, PixelEncoding};

/// One of the streams of a drive; `name()` is the camera-source output it goes to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    /// Car camera frames (rgb8).
    Frame,
    /// The glasses' scene view (rgb8).
    Scene,
    /// Eye-tracker samples in scene pixels, with the lineage (and so the timestamp) of the
    /// newest scene frame, the image they belong to.
    Gaze,
    /// The same samples in car-frame pixels, exact.
    GazeTruth,
    /// Exact obstacle boxes per frame.
    Labels,
    /// The expert's command per frame.
    Expert,
}

impl Stream {
    /// Every stream, in output order.
    pub const ALL: [Stream; 6] = [
        Stream::Frame,
        Stream::Scene,
        Stream::Gaze,
        Stream::GazeTruth,
        Stream::Labels,
        Stream::Expert,
    ];

    /// The output name.
    pub fn name(self) -> &'static str {
        match self {
            Stream::Frame => "frame",
            Stream::Scene => "scene",
            Stream::Gaze => "gaze",
            Stream::GazeTruth => "gaze_truth",
            Stream::Labels => "labels",
            Stream::Expert => "expert",
        }
    }

    /// The message kind it carries.
    pub fn kind(self) -> MessageKind {
        match self {
            Stream::Frame | Stream::Scene => MessageKind::Frame,
            Stream::Gaze | Stream::GazeTruth => MessageKind::GazePoints,
            Stream::Labels => MessageKind::Detections,
            Stream::Expert => MessageKind::DriveCommand,
        }
    }
}

/// Which car frame a message belongs to: its capture time and number.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameRef {
    /// Capture time of the car frame (ns, on the caller's epoch).
    pub capture_ns: u64,
    /// The car frame's number.
    pub sequence: u64,
}

/// Where a drive's messages go.
pub trait Sink {
    /// What the sink fails with.
    type Error;

    /// Whether anyone takes this stream (a scene view nobody reads is not rendered).
    fn wants(&self, stream: Stream) -> bool;

    /// Called before each event with its simulated time; return false to end the drive.
    fn before(&mut self, event_ns: u64) -> bool;

    /// Publishes an image; `render` fills the pixels (after the info block is set).
    fn image(
        &mut self,
        stream: Stream,
        info: FrameInfo,
        of: FrameRef,
        render: &mut dyn FnMut(&mut [u8]),
    ) -> Result<(), Self::Error>;

    /// Publishes a small message.
    fn message(&mut self, stream: Stream, payload: &[u8], of: FrameRef) -> Result<(), Self::Error>;

    /// Who drives from car frame `sequence` until the next one; asked before the frame is
    /// rendered (closed loop: a policy's command; the camera source may wait for it here).
    /// Open loop by default: the expert.
    fn steer(&mut self, _sequence: u64) -> Result<Steering, Self::Error> {
        Ok(Steering::Expert)
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    type Error = S::Error;

    fn wants(&self, stream: Stream) -> bool {
        (**self).wants(stream)
    }

    fn before(&mut self, event_ns: u64) -> bool {
        (**self).before(event_ns)
    }

    fn image(
        &mut self,
        stream: Stream,
        info: FrameInfo,
        of: FrameRef,
        render: &mut dyn FnMut(&mut [u8]),
    ) -> Result<(), Self::Error> {
        (**self).image(stream, info, of, render)
    }

    fn message(&mut self, stream: Stream, payload: &[u8], of: FrameRef) -> Result<(), Self::Error> {
        (**self).message(stream, payload, of)
    }

    fn steer(&mut self, sequence: u64) -> Result<Steering, Self::Error> {
        (**self).steer(sequence)
    }
}

/// Nobody steers but the expert, and nothing is taken: the driver of an open-loop recording.
#[derive(Debug, Clone, Copy, Default)]
pub struct OpenLoop;

impl Sink for OpenLoop {
    type Error = std::convert::Infallible;

    fn wants(&self, _: Stream) -> bool {
        false
    }

    fn before(&mut self, _: u64) -> bool {
        true
    }

    fn image(
        &mut self,
        _: Stream,
        _: FrameInfo,
        _: FrameRef,
        _: &mut dyn FnMut(&mut [u8]),
    ) -> Result<(), Self::Error> {
        Ok(())
    }

    fn message(&mut self, _: Stream, _: &[u8], _: FrameRef) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// One drive into two sinks: `out` (a recording) and `driver` (a policy) each get the streams
/// they want, every image rendered once, and `driver` steers. A drive recorded while a policy
/// drives it is how interactive imitation collects its data.
pub struct Pair<A, B> {
    /// Where the drive goes.
    pub out: A,
    /// Who drives it (it cannot fail).
    pub driver: B,
}

impl<A: Sink, B: Sink<Error = std::convert::Infallible>> Sink for Pair<A, B> {
    type Error = A::Error;

    fn wants(&self, stream: Stream) -> bool {
        self.out.wants(stream) || self.driver.wants(stream)
    }

    fn before(&mut self, event_ns: u64) -> bool {
        // Both hear of every event, and either may end the drive.
        let a = self.out.before(event_ns);
        self.driver.before(event_ns) && a
    }

    fn image(
        &mut self,
        stream: Stream,
        info: FrameInfo,
        of: FrameRef,
        render: &mut dyn FnMut(&mut [u8]),
    ) -> Result<(), Self::Error> {
        let (a, b) = (self.out.wants(stream), self.driver.wants(stream));
        if !(a && b) {
            if b {
                let Ok(()) = self.driver.image(stream, info, of, render);
                return Ok(());
            }
            return self.out.image(stream, info, of, render);
        }
        let mut pixels = Vec::new();
        let mut copy = |out: &mut [u8]| {
            if pixels.is_empty() {
                render(out);
                pixels = out.to_vec();
            } else {
                let n = out.len().min(pixels.len());
                out[..n].copy_from_slice(&pixels[..n]);
            }
        };
        let Ok(()) = self.driver.image(stream, info, of, &mut copy);
        self.out.image(stream, info, of, &mut copy)
    }

    fn message(&mut self, stream: Stream, payload: &[u8], of: FrameRef) -> Result<(), Self::Error> {
        if self.driver.wants(stream) {
            let Ok(()) = self.driver.message(stream, payload, of);
        }
        if self.out.wants(stream) {
            self.out.message(stream, payload, of)?;
        }
        Ok(())
    }

    fn steer(&mut self, sequence: u64) -> Result<Steering, Self::Error> {
        let Ok(s) = self.driver.steer(sequence);
        Ok(s)
    }
}

/// Exact labels as detector messages (score 1), the form the detector is trained to give.
pub fn detections(labels: &[crate::render::Label]) -> Vec<Detection> {
    labels
        .iter()
        .map(|l| Detection {
            class_id: l.class_id,
            score: 1.0,
            x_px: l.x0 as f32,
            y_px: l.y0 as f32,
            width_px: (l.x1 - l.x0) as f32,
            height_px: (l.y1 - l.y0) as f32,
        })
        .collect()
}

/// What a drive published.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DriveCounts {
    /// Car frames.
    pub frames: u64,
    /// Scene frames rendered.
    pub scenes: u64,
    /// Scene frames skipped because nobody wanted them.
    pub scenes_skipped: u64,
    /// Eye-tracker samples.
    pub gaze_samples: u64,
}

/// What a drive keeps between events.
struct DriveState {
    frame_info: FrameInfo,
    scene_info: FrameInfo,
    epoch_ns: u64,
    counts: DriveCounts,
    /// The newest car frame.
    shown: FrameRef,
    /// The newest scene frame: gaze in scene pixels belongs to it (its lineage and timestamp
    /// are that image's, so a viewer pairs them), gaze in car pixels to the car frame.
    scene: Option<FrameRef>,
}

impl DriveState {
    fn frame<S: Sink>(&mut self, sim: &mut Sim, sink: &mut S) -> Result<(), S::Error> {
        let steering = sink.steer(self.counts.frames)?;
        sim.steer(steering);
        let of = FrameRef {
            capture_ns: self.epoch_ns + sim.event_time_ns(),
            sequence: self.counts.frames,
        };
        let mut truth = None;
        sink.image(Stream::Frame, self.frame_info, of, &mut |px| {
            truth = Some(sim.render_frame(px));
        })?;
        self.counts.frames += 1;
        self.shown = of;
        let Some(truth) = truth else {
            return Ok(());
        };
        if sink.wants(Stream::Labels) {
            let dets = detections(&truth.labels);
            sink.message(Stream::Labels, &Detection::encode_list(&dets), of)?;
        }
        if sink.wants(Stream::Expert) {
            let cmd = DriveCommand {
                steering_rad: truth.command.steering_rad,
                speed_mps: truth.command.speed_mps,
            };
            sink.message(Stream::Expert, &cmd.encode(), of)?;
        }
        Ok(())
    }

    /// The glasses are a camera of their own: a scene frame carries its own capture time and
    /// number; which car frame it shows is the projector's job to work out (the one on screen
    /// at that time).
    fn scene<S: Sink>(&mut self, sim: &mut Sim, sink: &mut S) -> Result<(), S::Error> {
        let own = FrameRef {
            capture_ns: self.epoch_ns + sim.event_time_ns(),
            sequence: self.counts.scenes + self.counts.scenes_skipped,
        };
        self.scene = Some(own);
        if sink.wants(Stream::Scene) {
            sink.image(Stream::Scene, self.scene_info, own, &mut |px| {
                sim.render_scene(px);
            })?;
            self.counts.scenes += 1;
        } else {
            self.counts.scenes_skipped += 1;
        }
        Ok(())
    }

    fn gaze<S: Sink>(&mut self, sim: &mut Sim, sink: &mut S) -> Result<(), S::Error> {
        let g = sim.gaze();
        self.counts.gaze_samples += 1;
        let stamp_ns = self.epoch_ns + g.time_ns;
        let scene_of = self.scene.unwrap_or(self.shown);
        for (stream, point, of) in [
            (Stream::Gaze, g.scene_px, scene_of),
            (Stream::GazeTruth, g.car_px, self.shown),
        ] {
            if sink.wants(stream) {
                let points: Vec<GazePoint> = point
                    .map(|v| GazePoint {
                        x_px: v.x,
                        y_px: v.y,
                        stamp_ns,
                    })
                    .into_iter()
                    .collect();
                sink.message(stream, &GazePoint::encode_list(&points), of)?;
            }
        }
        Ok(())
    }
}

/// Runs the drive until `frames` car frames went out (0 = until the sink says stop), with
/// capture times `epoch_ns` + simulated time.
pub fn drive<S: Sink>(
    sim: &mut Sim,
    sink: &mut S,
    frames: u64,
    epoch_ns: u64,
) -> Result<DriveCounts, S::Error> {
    let cfg = sim.config().clone();
    let mut st = DriveState {
        frame_info: FrameInfo::packed(cfg.width, cfg.height, PixelEncoding::Rgb8),
        scene_info: FrameInfo::packed(cfg.scene_width, cfg.scene_height, PixelEncoding::Rgb8),
        epoch_ns,
        counts: DriveCounts::default(),
        shown: FrameRef::default(),
        scene: None,
    };
    loop {
        let due = sim.advance();
        if !sink.before(sim.event_time_ns()) {
            break;
        }
        match due {
            Due::Frame if frames > 0 && st.counts.frames >= frames => break,
            Due::Frame => st.frame(sim, sink)?,
            Due::Scene => st.scene(sim, sink)?,
            Due::Gaze => st.gaze(sim, sink)?,
        }
    }
    Ok(st.counts)
}
