//! Gaze per car frame. Car frames, scene frames and gaze samples arrive as three streams; the
//! projector registers each scene frame to the car frame on screen at that instant, maps every
//! gaze sample with the map at its own time, and hands out each car frame's points once the
//! frame's display window is over (the next frame has arrived and gaze and registrations have
//! caught up with it, or a few frames later at the latest).

use crate::features::gray_from_rgb8;
use crate::register::{RegisterError, Registrar, Registration};
use crate::track::{Track, TrackParams};
use crate::Homography;
use gazeflow_msg::ImageView;
use image::GrayImage;
use std::collections::VecDeque;

/// One eye-tracker sample in scene pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneGaze {
    /// When it was taken (ns, same clock as the frames' capture times).
    pub stamp_ns: u64,
    /// Scene-camera pixel x.
    pub x: f32,
    /// Scene-camera pixel y.
    pub y: f32,
}

/// What the projector hands out per car frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameGaze {
    /// The car frame's sequence number.
    pub sequence: u64,
    /// Its capture time.
    pub capture_ns: u64,
    /// Gaze inside the frame, in car pixels, with each sample's time.
    pub points: Vec<SceneGaze>,
    /// Samples of this frame's window that fell outside the frame.
    pub outside: u32,
    /// Samples of this window with no registration near their time.
    pub unregistered: u32,
}

/// Counters for logs and benchmarks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct ProjectorStats {
    /// Car frames received.
    pub frames: u64,
    /// Scene frames received.
    pub scenes: u64,
    /// Scene frames registered.
    pub registered: u64,
    /// Scene frames whose registration failed.
    pub failed: u64,
    /// Scene frames before any car frame (nothing on screen to register against).
    pub scenes_without_frame: u64,
    /// Gaze samples received.
    pub gaze: u64,
    /// Samples mapped inside a car frame.
    pub inside: u64,
    /// Samples mapped outside the car frame (dropped).
    pub outside: u64,
    /// Samples with no map near their time (dropped).
    pub unregistered: u64,
    /// Samples for frames already handed out or never received (dropped).
    pub late: u64,
}

/// Where maps come from.
#[derive(Debug, Clone)]
pub enum Mapping {
    /// Register every scene frame.
    Register(Box<Registrar>, TrackParams),
    /// One calibrated map for all time (scene frames are not needed).
    Fixed(Homography),
}

/// How the projector pairs streams.
#[derive(Debug, Clone)]
pub struct ProjectorParams {
    /// Where maps come from.
    pub mapping: Mapping,
    /// Time from a car frame's capture to it being on the driver's screen (ns).
    pub display_latency_ns: u64,
    /// A frame is handed out at the latest when this many newer frames have arrived, however
    /// far behind gaze or registration are (a backlog, not a stall: see
    /// [`Projector::flush_stalled`]).
    pub max_wait_frames: usize,
}

impl Default for ProjectorParams {
    fn default() -> Self {
        Self {
            mapping: Mapping::Register(Box::default(), TrackParams::default()),
            display_latency_ns: 0,
            max_wait_frames: 30,
        }
    }
}

struct Slot {
    capture_ns: u64,
    size: (f64, f64),
    gray: Option<GrayImage>,
    out: FrameGaze,
}

/// Why a scene frame gave no map.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// No car frame was on screen yet.
    #[error("no car frame on screen yet")]
    NoCarFrame,
    /// The pixels are not an image of the declared size.
    #[error("scene frame is not a {0}x{1} rgb8 image")]
    BadImage(u32, u32),
    /// Registration failed.
    #[error(transparent)]
    Register(#[from] RegisterError),
}

/// Car frames kept after their points went out, for scene frames that show them later (a
/// frame goes out before the scene frame that saw it on screen once gaze is extrapolated).
const SHOWN_KEPT: usize = 6;

/// Pairs car frames, scene frames and gaze; see the module docs.
pub struct Projector {
    params: ProjectorParams,
    slots: VecDeque<Slot>,
    /// Car frames already handed out, newest last: (capture time, grey image).
    shown: VecDeque<(u64, GrayImage)>,
    track: Option<Track>,
    pending: VecDeque<SceneGaze>,
    gaze_seen_ns: u64,
    stats: ProjectorStats,
}

impl Projector {
    /// A projector with nothing received yet.
    pub fn new(params: ProjectorParams) -> Self {
        let track = match &params.mapping {
            Mapping::Fixed(h) => Some(Track::fixed(*h)),
            Mapping::Register(..) => None,
        };
        Self {
            params,
            slots: VecDeque::new(),
            shown: VecDeque::new(),
            track,
            pending: VecDeque::new(),
            gaze_seen_ns: 0,
            stats: ProjectorStats::default(),
        }
    }

    /// Counters so far.
    pub fn stats(&self) -> ProjectorStats {
        self.stats
    }

    /// Whether scene frames are used (not in fixed mode).
    pub fn wants_scenes(&self) -> bool {
        matches!(self.params.mapping, Mapping::Register(..))
    }

    /// A car frame (rgb8) arrived.
    pub fn car_frame(&mut self, sequence: u64, capture_ns: u64, frame: ImageView<'_>) {
        self.stats.frames += 1;
        let (w, h) = (frame.width() as u32, frame.height() as u32);
        let gray = match self.params.mapping {
            Mapping::Register(..) => gray_from_rgb8(&frame),
            Mapping::Fixed(_) => None,
        };
        if let Mapping::Register(_, tp) = &self.params.mapping {
            if self.track.is_none() {
                self.track = Some(Track::new(*tp, w, h));
            }
        }
        self.slots.push_back(Slot {
            capture_ns,
            size: (w as f64, h as f64),
            gray,
            out: FrameGaze {
                sequence,
                capture_ns,
                points: Vec::new(),
                outside: 0,
                unregistered: 0,
            },
        });
    }

    /// A scene frame taken at `capture_ns` arrived; registers it against the car frame on
    /// screen then.
    pub fn scene_frame(
        &mut self,
        capture_ns: u64,
        frame: ImageView<'_>,
    ) -> Result<Registration, SceneError> {
        self.stats.scenes += 1;
        let Mapping::Register(registrar, _) = &self.params.mapping else {
            return Err(SceneError::NoCarFrame);
        };
        let shown_at = capture_ns.saturating_sub(self.params.display_latency_ns);
        let held = self
            .slots
            .iter()
            .rev()
            .map(|s| (s.capture_ns, s.gray.as_ref()));
        let gone = self.shown.iter().rev().map(|(t, g)| (*t, Some(g)));
        let Some((_, on_screen)) = held.chain(gone).find(|(t, _)| *t <= shown_at) else {
            self.stats.scenes_without_frame += 1;
            return Err(SceneError::NoCarFrame);
        };
        let Some(car) = on_screen else {
            return Err(SceneError::NoCarFrame);
        };
        let (w, h) = (frame.width() as u32, frame.height() as u32);
        let scene = gray_from_rgb8(&frame).ok_or(SceneError::BadImage(w, h))?;
        let track = self.track.as_mut().ok_or(SceneError::NoCarFrame)?;
        let prior = track
            .latest()
            .filter(|(t, _)| capture_ns.saturating_sub(*t) <= 200_000_000)
            .map(|(_, h)| h);
        match registrar.register(&scene, car, prior.as_ref()) {
            Ok(r) => {
                self.stats.registered += 1;
                track.update(capture_ns, &r.scene_to_car);
                Ok(r)
            }
            Err(e) => {
                self.stats.failed += 1;
                Err(e.into())
            }
        }
    }

    /// Gaze samples arrived (in time order within the call).
    pub fn gaze(&mut self, samples: &[SceneGaze]) {
        for &g in samples {
            self.stats.gaze += 1;
            self.gaze_seen_ns = self.gaze_seen_ns.max(g.stamp_ns);
            let at = self.pending.partition_point(|p| p.stamp_ns <= g.stamp_ns);
            self.pending.insert(at, g);
        }
    }

    /// Tells the projector the gaze stream has reached `t_ns` even without samples (a blink,
    /// an empty message).
    pub fn gaze_reached(&mut self, t_ns: u64) {
        self.gaze_seen_ns = self.gaze_seen_ns.max(t_ns);
    }

    /// Car frames whose gaze is complete, oldest first.
    pub fn ready(&mut self) -> Vec<FrameGaze> {
        self.collect(false)
    }

    /// Every frame still held (at the end of the streams).
    pub fn finish(&mut self) -> Vec<FrameGaze> {
        self.collect(true)
    }

    /// Every frame but the newest, complete or not: for when the gaze or scene stream has gone
    /// quiet (tracker unplugged, glasses off) and car frames must not wait for it.
    pub fn flush_stalled(&mut self) -> Vec<FrameGaze> {
        let keep = self.params.max_wait_frames;
        self.params.max_wait_frames = 1;
        let out = self.collect(false);
        self.params.max_wait_frames = keep;
        out
    }

    /// Car frames held, waiting for their gaze.
    pub fn waiting(&self) -> usize {
        self.slots.len()
    }

    fn collect(&mut self, all: bool) -> Vec<FrameGaze> {
        let lat = self.params.display_latency_ns;
        let reach = self.track.as_ref().map_or(0, Track::reach_ns);
        let mut out = Vec::new();
        while let Some(first) = self.slots.front() {
            let end = self.slots.get(1).map(|s| s.capture_ns + lat);
            let forced = all || self.slots.len() > self.params.max_wait_frames;
            let complete = end.is_some_and(|end| {
                let registered = self
                    .track
                    .as_ref()
                    .and_then(|t| t.newest_ns())
                    .map(|r| r.saturating_add(reach));
                let last_gaze = self
                    .pending
                    .iter()
                    .take_while(|g| g.stamp_ns < end)
                    .last()
                    .map_or(0, |g| g.stamp_ns);
                self.gaze_seen_ns >= end && registered.is_some_and(|r| r >= last_gaze)
            });
            if !(complete || forced) {
                break;
            }
            let start = first.capture_ns + lat;
            let end = end.unwrap_or(u64::MAX);
            // Gaze before this window belongs to frames already gone (or none).
            while self.pending.front().is_some_and(|g| g.stamp_ns < start) {
                self.pending.pop_front();
                self.stats.late += 1;
            }
            let Some(mut slot) = self.slots.pop_front() else {
                break;
            };
            if let Some(gray) = slot.gray.take() {
                self.shown.push_back((slot.capture_ns, gray));
                if self.shown.len() > SHOWN_KEPT {
                    self.shown.pop_front();
                }
            }
            let (cw, ch) = slot.size;
            while self.pending.front().is_some_and(|g| g.stamp_ns < end) {
                let Some(g) = self.pending.pop_front() else {
                    break;
                };
                let map = self.track.as_ref().and_then(|t| t.at(g.stamp_ns));
                match map.and_then(|h| h.apply(g.x as f64, g.y as f64)) {
                    None => {
                        slot.out.unregistered += 1;
                        self.stats.unregistered += 1;
                    }
                    Some((x, y)) if x >= 0.0 && y >= 0.0 && x < cw && y < ch => {
                        slot.out.points.push(SceneGaze {
                            stamp_ns: g.stamp_ns,
                            x: x as f32,
                            y: y as f32,
                        });
                        self.stats.inside += 1;
                    }
                    Some(_) => {
                        slot.out.outside += 1;
                        self.stats.outside += 1;
                    }
                }
            }
            out.push(slot.out);
        }
        out
    }
}
