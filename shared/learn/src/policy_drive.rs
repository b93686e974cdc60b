//! A policy driving the simulated car in closed loop, in one process and in lockstep: the
//! command of frame N (from frame N and its attention points) takes effect at frame N + delay,
//! as the camera source applies it in a graph. Marks come from the simulator's exact gaze
//! (`recorded`: what `gazeflow sim record` drives are trained with), the attention model's peaks
//! (`predicted`) or nowhere. The same drive with the built-in expert is the reference.

use crate::attention_maps::MapPredictor;
use crate::LearnError;
use gazeflow_msg::ImageView;
use gazeflow_msg::{DriveCommand, FrameInfo, GazePoint};
use gazeflow_nn::augment::{seeded, unit, Rng};
use gazeflow_policy::config::MarkSource;
use gazeflow_policy::input::predicted_points;
use gazeflow_policy::Policy;
use gazeflow_sim::expert::Command;
use gazeflow_sim::streams::{drive, DriveCounts, FrameRef, Sink, Stream};
use gazeflow_sim::{Sim, SimConfig, Steering};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The car's steering limit (the policy node's default).
pub const MAX_STEERING_RAD: f32 = 0.46;
/// The speed limit (the policy node's default).
pub const MAX_SPEED_MPS: f32 = 3.0;

/// How one closed-loop drive went.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DriveResult {
    /// Simulator seed (track, obstacles, lighting).
    pub seed: u64,
    /// Who drove: `expert` or `policy`.
    pub driver: String,
    /// Car frames.
    pub frames: u64,
    /// Metres along the centre line.
    pub progress_m: f64,
    /// Metres along the centre line before the first off-track event.
    pub progress_before_off_track_m: f64,
    /// Laps completed.
    pub laps: u32,
    /// Times the car left the track.
    pub off_track_events: u32,
    /// Obstacle contacts.
    pub contacts: u32,
    /// Mean |distance from the centre line|, metres.
    pub mean_abs_lateral_m: f64,
    /// Stops for a stale command (in one process the policy answers every frame: 0 unless a
    /// frame could not be read).
    pub stale_stops: u64,
    /// MSE of the policy's steering against the expert's on the same frames, rad².
    pub steering_mse: f64,
    /// MSE of its speed, (m/s)².
    pub speed_mse: f64,
    /// Frames the expert took over (interactive imitation's mixing; 0, and left out of the
    /// JSON, in an evaluation).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub expert_frames: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// A frame waiting for its answer: pixels, the exact gaze inside it, the expert's command.
struct Waiting {
    rgb: Vec<u8>,
    gaze: Vec<(f32, f32)>,
    expert: Option<Command>,
}

/// The driver of a drive: car frames and the simulator's exact gaze per frame, the policy (or
/// nobody: the expert) answering each frame, its command taking effect `delay` frames later.
/// With mixing, the expert takes each frame over with probability β (interactive imitation's
/// mixture of the expert and the policy being trained).
pub struct PolicyDriver<'a> {
    policy: Option<(&'a Policy, Option<&'a MapPredictor>)>,
    delay: u64,
    frames: BTreeMap<u64, Waiting>,
    commands: BTreeMap<u64, Command>,
    size: (usize, usize),
    errors: (f64, f64, u64),
    stale_stops: u64,
    failure: Option<LearnError>,
    mixing: Option<(f32, Rng)>,
    expert_frames: u64,
}

impl<'a> PolicyDriver<'a> {
    /// `policy` (with `predictor` for predicted marks) driving with `delay` frames of
    /// actuation delay, or the expert when `policy` is `None`.
    pub fn new(
        policy: Option<&'a Policy>,
        predictor: Option<&'a MapPredictor>,
        delay: u64,
    ) -> Self {
        Self {
            policy: policy.map(|p| (p, predictor)),
            delay: delay.max(1),
            frames: BTreeMap::new(),
            commands: BTreeMap::new(),
            size: (0, 0),
            errors: (0.0, 0.0, 0),
            stale_stops: 0,
            failure: None,
            mixing: None,
            expert_frames: 0,
        }
    }

    /// The expert takes each frame over with probability `beta`, drawn from `seed`.
    pub fn mixed(mut self, beta: f32, seed: u64) -> Self {
        self.mixing = Some((beta, seeded(seed)));
        self
    }

    /// How the drive went, from the simulator's record of it.
    pub fn result(self, sim: &Sim, counts: DriveCounts) -> Result<DriveResult, LearnError> {
        if let Some(e) = self.failure {
            return Err(e);
        }
        let s = sim.stats();
        let n = self.errors.2.max(1) as f64;
        Ok(DriveResult {
            seed: sim.config().seed,
            driver: if self.policy.is_some() {
                "policy"
            } else {
                "expert"
            }
            .into(),
            frames: counts.frames,
            progress_m: s.progress_m,
            progress_before_off_track_m: s.progress_before_off_track_m,
            laps: s.laps,
            off_track_events: s.off_track_events,
            contacts: s.collisions,
            mean_abs_lateral_m: s.mean_abs_lateral_m(),
            stale_stops: self.stale_stops,
            steering_mse: self.errors.0 / n,
            speed_mse: self.errors.1 / n,
            expert_frames: self.expert_frames,
        })
    }

    /// The policy's command for the oldest waiting frame that is complete.
    fn answer(&mut self, seq: u64) {
        let Some((policy, predictor)) = self.policy else {
            return;
        };
        let Some(Waiting { rgb, gaze, expert }) = self.frames.remove(&seq) else {
            return;
        };
        let points = match (policy.config().marks, predictor) {
            (MarkSource::None, _) => Vec::new(),
            (MarkSource::Recorded, _) => gaze,
            (MarkSource::Predicted, Some(p)) => match p.predict(&rgb, self.size.0, self.size.1) {
                Ok(map) => predicted_points(&map, self.size),
                Err(e) => {
                    self.failure.get_or_insert(e);
                    Vec::new()
                }
            },
            (MarkSource::Predicted, None) => Vec::new(),
        };
        let command = ImageView::packed(&rgb, self.size, 3)
            .ok()
            .and_then(|frame| policy.command(frame, &points).ok());
        match command {
            Some((steering, speed)) => {
                let c = Command {
                    steering_rad: steering.clamp(-MAX_STEERING_RAD, MAX_STEERING_RAD),
                    speed_mps: speed.clamp(0.0, MAX_SPEED_MPS),
                };
                if let Some(e) = expert {
                    self.errors.0 += ((steering - e.steering_rad) as f64).powi(2);
                    self.errors.1 += ((speed - e.speed_mps) as f64).powi(2);
                    self.errors.2 += 1;
                }
                self.commands.insert(seq, c);
            }
            None => self.stale_stops += 1,
        }
    }
}

impl Sink for PolicyDriver<'_> {
    type Error = std::convert::Infallible;

    fn wants(&self, stream: Stream) -> bool {
        match stream {
            Stream::Frame => true,
            Stream::GazeTruth | Stream::Expert => self.policy.is_some(),
            _ => false,
        }
    }

    fn before(&mut self, _event_ns: u64) -> bool {
        self.failure.is_none()
    }

    fn image(
        &mut self,
        _: Stream,
        info: FrameInfo,
        of: FrameRef,
        render: &mut dyn FnMut(&mut [u8]),
    ) -> Result<(), Self::Error> {
        let mut px = vec![0u8; info.stride as usize * info.height as usize];
        render(&mut px);
        self.size = (info.width as usize, info.height as usize);
        if self.policy.is_some() {
            let w = Waiting {
                rgb: px,
                gaze: Vec::new(),
                expert: None,
            };
            self.frames.insert(of.sequence, w);
        }
        Ok(())
    }

    fn message(&mut self, stream: Stream, payload: &[u8], of: FrameRef) -> Result<(), Self::Error> {
        let Some(f) = self.frames.get_mut(&of.sequence) else {
            return Ok(());
        };
        match stream {
            Stream::GazeTruth => {
                let (w, h) = (self.size.0 as f32, self.size.1 as f32);
                let inside = GazePoint::decode_list(payload)
                    .unwrap_or_default()
                    .into_iter()
                    .filter(|p| p.x_px >= 0.0 && p.y_px >= 0.0 && p.x_px < w && p.y_px < h);
                f.gaze.extend(inside.map(|p| (p.x_px, p.y_px)));
            }
            Stream::Expert => {
                f.expert = DriveCommand::decode(payload).ok().map(|c| Command {
                    steering_rad: c.steering_rad,
                    speed_mps: c.speed_mps,
                });
            }
            _ => {}
        }
        Ok(())
    }

    fn steer(&mut self, sequence: u64) -> Result<Steering, Self::Error> {
        if self.policy.is_none() {
            return Ok(Steering::Expert);
        }
        // Frame `sequence - 1` and its gaze are complete now: answer it, and every older one.
        let done: Vec<u64> = self.frames.range(..sequence).map(|(&s, _)| s).collect();
        for s in done {
            self.answer(s);
        }
        let Some(need) = sequence.checked_sub(self.delay) else {
            return Ok(Steering::Brake);
        };
        let Some((&seq, &c)) = self.commands.range(..=need).next_back() else {
            return Ok(Steering::Brake);
        };
        self.commands = self.commands.split_off(&seq);
        if let Some((beta, rng)) = &mut self.mixing {
            if unit(rng) < *beta {
                self.expert_frames += 1;
                return Ok(Steering::Expert);
            }
        }
        Ok(Steering::External(c))
    }
}

/// The simulator of a closed-loop drive on `seed` (no scene view: nobody reads it), with the
/// safety driver or without.
pub fn sim_config(seed: u64, safety_reset: bool) -> SimConfig {
    SimConfig {
        seed,
        scene_fps: 0.0,
        safety_reset,
        ..SimConfig::default()
    }
}

/// The simulator of `cfg`, or why not.
pub fn simulator(cfg: SimConfig) -> Result<Sim, LearnError> {
    let seed = cfg.seed;
    Sim::new(cfg).map_err(|e| LearnError::Unusable {
        path: format!("simulator seed {seed}"),
        what: e.to_string(),
    })
}

/// One drive of `frames` frames on `seed`: by `policy` (with `predictor` for predicted marks)
/// with `delay` frames of actuation delay, or by the expert when `policy` is `None`.
pub fn drive_closed_loop(
    seed: u64,
    frames: u64,
    delay: u64,
    policy: Option<&Policy>,
    predictor: Option<&MapPredictor>,
) -> Result<DriveResult, LearnError> {
    let mut sim = simulator(sim_config(seed, false))?;
    let mut driver = PolicyDriver::new(policy, predictor, delay);
    let counts = match drive(&mut sim, &mut driver, frames, 0) {
        Ok(c) => c,
        Err(never) => match never {},
    };
    driver.result(&sim, counts)
}
