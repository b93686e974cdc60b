//! The built-in simulator: a procedural indoor race track with obstacles, an expert driver, the
//! car's camera, and a human driver's eyes behind eye-tracking glasses, all from one seed and
//! byte-identical for the same seed. The camera-source node and the data-set tools drive it.
//!
//! Time is event-driven: [`Sim::advance`] says which stream is due next (car frame, scene
//! frame or gaze sample, each at its own rate) and moves the world there in fixed physics
//! ticks; the matching `render_*`/[`Sim::gaze`] call then produces it. Renderers write into
//! caller-owned buffers, so a node can render straight into shared memory.

pub mod camera;
pub mod control;
pub mod expert;
pub mod gaze;
pub mod lighting;
pub mod render;
pub mod scene;
pub mod streams;
pub mod texture;
pub mod track;
pub mod world;

mod eyes;

use camera::{CameraPose, Intrinsics};
pub use control::{DriveStats, Steering};
use expert::{Command, Expert, ExpertStyle, Vehicle};
use gaze::GazeModel;
use glam::{Mat3, Vec2, Vec3};
use lighting::{Lighting, Lut};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use render::{Label, Renderer, View};
use scene::{HeadMotion, SceneCamera, SceneRenderer};
use texture::{FloorStyle, FloorTexture};
use track::Track;
use world::{Obstacle, ObstacleCounts, Walls};

/// Physics tick (seconds); event times never change the trajectory.
pub const TICK: f64 = 1.0 / 240.0;

/// Everything that shapes a drive.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// Seed of the layout, obstacles, lighting, head motion and eyes.
    pub seed: u64,
    /// Car camera width (pixels).
    pub width: u32,
    /// Car camera height (pixels).
    pub height: u32,
    /// Car camera rate (frames per second).
    pub fps: f64,
    /// Eye-tracker rate (samples per second).
    pub gaze_hz: f64,
    /// Scene camera width (pixels).
    pub scene_width: u32,
    /// Scene camera height (pixels).
    pub scene_height: u32,
    /// Scene camera rate (frames per second; 0 = no scene stream).
    pub scene_fps: f64,
    /// Obstacles on the track.
    pub obstacles: ObstacleCounts,
    /// Lighting of the car camera image.
    pub lighting: Lighting,
    /// The expert's tuning.
    pub expert: ExpertStyle,
    /// A safety driver: a car that goes off the track (within 10 cm of a tube) is put back on
    /// the centre line where it left, facing along the track, at walking speed. The event is
    /// still counted. Interactive imitation drives its policies this way, so a mistake costs a
    /// few frames rather than the rest of the drive.
    pub safety_reset: bool,
    /// Another driver's eyes on the same drive: with a seed here, where the eyes look, for
    /// how long, when they blink and the tracker's noise are drawn from it, while the track,
    /// obstacles, lighting, head motion and car stay those of `seed`. Several drivers on one
    /// drive tell how far one driver's gaze predicts another's: the ceiling of any
    /// attention model. `None`: the drive's own eyes.
    pub gaze_seed: Option<u64>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            width: 848,
            height: 480,
            fps: 30.0,
            gaze_hz: 60.0,
            scene_width: 960,
            scene_height: 540,
            scene_fps: 30.0,
            obstacles: ObstacleCounts::default(),
            lighting: Lighting::default(),
            expert: ExpertStyle::default(),
            safety_reset: false,
            gaze_seed: None,
        }
    }
}

/// A configuration the simulator cannot run.
#[derive(Debug, thiserror::Error)]
#[error("simulator: {0}")]
pub struct SimError(String);

/// Which stream is due.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Due {
    /// A car camera frame.
    Frame,
    /// A glasses scene-camera frame.
    Scene,
    /// An eye-tracker sample.
    Gaze,
}

/// Ground truth of one car frame.
#[derive(Debug, Clone)]
pub struct FrameTruth {
    /// Frame number.
    pub index: u64,
    /// Simulated capture time (ns since the start of the drive).
    pub time_ns: u64,
    /// Visible obstacles and their exact boxes.
    pub labels: Vec<Label>,
    /// What the expert commands at this frame.
    pub command: Command,
    /// The ego car at this frame.
    pub vehicle: Vehicle,
}

/// Ground truth of one scene frame.
#[derive(Debug, Clone, Copy)]
pub struct SceneTruth {
    /// Scene frame number.
    pub index: u64,
    /// Simulated capture time (ns).
    pub time_ns: u64,
    /// The car frame the monitor showed.
    pub shown_frame: Option<u64>,
    /// Car-frame pixels to scene pixels (column-major 3x3).
    pub car_to_scene: Mat3,
}

/// One eye-tracker sample with its ground truth.
#[derive(Debug, Clone, Copy)]
pub struct GazeTruth {
    /// Sample number.
    pub index: u64,
    /// Simulated sample time (ns).
    pub time_ns: u64,
    /// The car frame the monitor showed.
    pub shown_frame: Option<u64>,
    /// What the tracker reports, in scene pixels (`None` during blinks).
    pub scene_px: Option<Vec2>,
    /// The same gaze in the shown car frame's pixels (may lie outside the frame).
    pub car_px: Option<Vec2>,
}

pub(crate) struct Shown {
    index: u64,
    pose: CameraPose,
    labels: Vec<Label>,
    centres: Vec<Vec3>,
    s: f32,
    planned_offset: f32,
}

/// A running drive.
pub struct Sim {
    cfg: SimConfig,
    track: Track,
    floor: FloorTexture,
    walls: Walls,
    obstacles: Vec<Obstacle>,
    vehicle: Vehicle,
    expert: Expert,
    command: Command,
    steering: Steering,
    renderer: Renderer,
    lut: Lut,
    ticks: u64,
    counts: [u64; 3],
    due: Option<(Due, u64)>,
    shown: Option<Shown>,
    monitor: Vec<u8>,
    head: HeadMotion,
    scene: SceneRenderer,
    eyes: GazeModel,
    stats: DriveStats,
    touching: Vec<bool>,
}

impl Sim {
    /// Builds the world for a configuration.
    pub fn new(cfg: SimConfig) -> Result<Self, SimError> {
        if cfg.width < 16 || cfg.height < 16 || cfg.scene_width < 16 || cfg.scene_height < 16 {
            return Err(SimError("image sizes must be at least 16x16".into()));
        }
        for (name, rate) in [("fps", cfg.fps), ("gaze_hz", cfg.gaze_hz)] {
            if !(rate > 0.0 && rate <= 10_000.0) {
                return Err(SimError(format!("{name} must be in 0..10000, got {rate}")));
            }
        }
        if !(0.0..=10_000.0).contains(&cfg.scene_fps) {
            return Err(SimError(format!(
                "scene_fps must be in 0..10000, got {}",
                cfg.scene_fps
            )));
        }
        if cfg.obstacles.boxes + cfg.obstacles.cars > 64 {
            return Err(SimError("at most 64 obstacles".into()));
        }
        let mut rng = Pcg64Mcg::seed_from_u64(cfg.seed);
        let track = Track::generate(&mut rng);
        let style = FloorStyle {
            wood: [
                rng.random_range(150.0..190.0),
                rng.random_range(100.0..130.0),
                rng.random_range(60.0..85.0),
            ],
            tube: [
                [35.0, 35.0, 38.0],
                [235.0, 120.0, 30.0],
                [220.0, 220.0, 220.0],
                [40.0, 90.0, 200.0],
            ][rng.random_range(0..4)],
            seed: rng.random(),
        };
        let floor = FloorTexture::paint(&track, style);
        let walls = Walls::generate(&track, &mut rng);
        let obstacles = world::place_obstacles(&track, cfg.obstacles, &mut rng);
        let lut = Lut::new(cfg.lighting.draw(&mut rng));
        let head = HeadMotion::generate(&mut rng);
        let scene_cam = SceneCamera::new(cfg.scene_width, cfg.scene_height);
        let scene = SceneRenderer::new(scene_cam, rng.random());
        let own_eyes: u64 = rng.random();
        let eyes_seed = cfg.gaze_seed.map_or(own_eyes, |g| {
            own_eyes ^ g.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        });
        let eyes = GazeModel::new(eyes_seed, scene_cam.f);
        let vehicle = Vehicle::at_start(&track);
        let k = Intrinsics::c930e(cfg.width, cfg.height);
        Ok(Self {
            touching: vec![false; obstacles.len()],
            monitor: vec![0; (cfg.width * cfg.height * 3) as usize],
            renderer: Renderer::new(k),
            expert: Expert::new(cfg.expert),
            command: Command::default(),
            steering: Steering::Expert,
            cfg,
            track,
            floor,
            walls,
            obstacles,
            vehicle,
            lut,
            ticks: 0,
            counts: [0; 3],
            due: None,
            shown: None,
            head,
            scene,
            eyes,
            stats: DriveStats::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The track of this drive.
    pub fn track(&self) -> &Track {
        &self.track
    }

    /// The obstacles as they are now.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The car camera's geometry.
    pub fn intrinsics(&self) -> &Intrinsics {
        self.renderer.intrinsics()
    }

    /// Simulated time of the event [`Sim::advance`] last returned (ns since the drive began).
    pub fn event_time_ns(&self) -> u64 {
        self.due.map_or(0, |(_, t)| t)
    }

    /// Car frames that have come due so far.
    pub fn frames_so_far(&self) -> u64 {
        self.counts[Due::Frame as usize]
    }

    /// The ego car now.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// How the drive has gone so far.
    pub fn stats(&self) -> DriveStats {
        self.stats
    }

    /// Bytes of one car frame (packed RGB8).
    pub fn frame_len(&self) -> usize {
        (self.cfg.width * self.cfg.height * 3) as usize
    }

    /// Bytes of one scene frame (packed RGB8).
    pub fn scene_len(&self) -> usize {
        (self.cfg.scene_width * self.cfg.scene_height * 3) as usize
    }

    fn event_time(&self, due: Due) -> f64 {
        let n = |d: Due| self.counts[d as usize] as f64;
        match due {
            Due::Frame => n(Due::Frame) / self.cfg.fps,
            Due::Scene if self.cfg.scene_fps > 0.0 => (n(Due::Scene) + 0.5) / self.cfg.scene_fps,
            Due::Scene => f64::INFINITY,
            Due::Gaze => (n(Due::Gaze) + 0.25) / self.cfg.gaze_hz,
        }
    }

    /// Who drives from now on (the expert by default). The expert's command is computed
    /// either way, so [`FrameTruth::command`] stays the reference.
    pub fn steer(&mut self, steering: Steering) {
        self.steering = steering;
    }

    /// Moves the world to the next event and says which stream it is. Call the matching
    /// `render_frame`, `render_scene` or `gaze` next.
    pub fn advance(&mut self) -> Due {
        let (due, t) = [Due::Frame, Due::Scene, Due::Gaze]
            .into_iter()
            .map(|d| (d, self.event_time(d)))
            .fold((Due::Frame, f64::INFINITY), |best, c| {
                if c.1 < best.1 {
                    c
                } else {
                    best
                }
            });
        while (self.ticks + 1) as f64 * TICK <= t {
            self.tick();
        }
        self.due = Some((due, (t * 1e9).round() as u64));
        self.counts[due as usize] += 1;
        due
    }

    fn tick(&mut self) {
        let dt = TICK as f32;
        self.command = self
            .expert
            .command(&self.track, &self.vehicle, &self.obstacles);
        let before = (self.vehicle.pos, self.vehicle.s);
        let applied = self.steering.applied(self.command, &self.vehicle);
        self.vehicle.step(&self.track, applied, dt);
        world::move_cars(&self.track, &mut self.obstacles, dt);
        self.ticks += 1;
        self.stats.tick(&self.track, before, &self.vehicle);
        if self.cfg.safety_reset && self.stats.is_off_track() {
            self.vehicle = Vehicle::back_on_track(&self.track, self.vehicle.s);
        }
        let centre = self.vehicle.pos + self.vehicle.forward() * 0.16;
        for (o, touching) in self.obstacles.iter().zip(self.touching.iter_mut()) {
            let now = centre.distance(o.centre) < 0.2 + o.half.x.min(o.half.y);
            if now && !*touching {
                self.stats.collisions += 1;
            }
            *touching = now;
        }
    }

    fn due_time(&self, want: Due) -> u64 {
        match self.due {
            Some((d, t)) if d == want => t,
            _ => (self.ticks as f64 * TICK * 1e9) as u64,
        }
    }

    fn camera_pose(&self) -> CameraPose {
        CameraPose::on_car(self.vehicle.pos, self.vehicle.yaw)
    }

    /// Renders the car camera frame (packed RGB8, [`Sim::frame_len`] bytes) into `out`.
    pub fn render_frame(&mut self, out: &mut [u8]) -> FrameTruth {
        let pose = self.camera_pose();
        let labels = self.render_view(&pose, out, None);
        let index = self.counts[Due::Frame as usize].saturating_sub(1);
        if self.cfg.scene_fps > 0.0 {
            let n = self.monitor.len();
            self.monitor.copy_from_slice(&out[..n]);
        }
        self.shown = Some(Shown {
            index,
            pose,
            labels: labels.clone(),
            centres: self
                .obstacles
                .iter()
                .map(|o| o.centre.extend(o.half.z))
                .collect(),
            s: self.vehicle.s,
            planned_offset: self.expert.planned_offset,
        });
        FrameTruth {
            index,
            time_ns: self.due_time(Due::Frame),
            labels,
            command: self.command,
            vehicle: self.vehicle,
        }
    }

    /// Renders the current camera view with one obstacle left out (for checking labels).
    pub fn render_without(&mut self, out: &mut [u8], hide: usize) -> Vec<Label> {
        let pose = self.camera_pose();
        self.render_view(&pose, out, Some(hide))
    }

    fn render_view(
        &mut self,
        pose: &CameraPose,
        out: &mut [u8],
        hide: Option<usize>,
    ) -> Vec<Label> {
        let view = View {
            floor: &self.floor,
            walls: &self.walls,
            room: (self.track.room.min, self.track.room.max),
            obstacles: &self.obstacles,
            lut: &self.lut,
        };
        self.renderer.render(&view, pose, out, hide)
    }

    /// Object id per pixel of the last render (obstacle index + 1; 0 = none).
    pub fn object_ids(&self) -> &[u8] {
        self.renderer.object_ids()
    }

    fn car_to_scene(&self, t_ns: u64) -> Mat3 {
        let (rot, pos) = self.head.pose(t_ns as f32 * 1e-9);
        self.scene
            .camera()
            .car_to_scene(rot, pos, self.cfg.width, self.cfg.height)
    }

    /// Renders the glasses' scene view ([`Sim::scene_len`] bytes) into `out`.
    pub fn render_scene(&mut self, out: &mut [u8]) -> SceneTruth {
        let time_ns = self.due_time(Due::Scene);
        let (rot, pos) = self.head.pose(time_ns as f32 * 1e-9);
        self.scene.render(
            rot,
            pos,
            &self.monitor,
            self.cfg.width,
            self.cfg.height,
            out,
        );
        SceneTruth {
            index: self.counts[Due::Scene as usize].saturating_sub(1),
            time_ns,
            shown_frame: self.shown.as_ref().map(|s| s.index),
            car_to_scene: self.car_to_scene(time_ns),
        }
    }

    /// The eye tracker's sample now.
    pub fn gaze(&mut self) -> GazeTruth {
        let time_ns = self.due_time(Due::Gaze);
        let index = self.counts[Due::Gaze as usize].saturating_sub(1);
        let h = self.car_to_scene(time_ns);
        let scene_px = match &self.shown {
            Some(shown) => {
                let eyes = eyes::Eyes {
                    track: &self.track,
                    shown,
                    k: self.renderer.intrinsics(),
                };
                self.eyes.sample(time_ns as f64 * 1e-9, &eyes, &h)
            }
            None => None,
        };
        let car_px = scene_px.map(|p| scene::apply(&h.inverse(), p));
        GazeTruth {
            index,
            time_ns,
            shown_frame: self.shown.as_ref().map(|s| s.index),
            scene_px,
            car_px,
        }
    }
}
