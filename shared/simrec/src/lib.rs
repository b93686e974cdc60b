//! Simulated drives straight into an MCAP file, at full speed, each stream on the topic and
//! with the headers the camera-source node would send: `gazeflow sim record`, the drives of a
//! DAgger round (a policy steering, the expert labelling) and the recordings the benchmarks
//! replay all write through here, so a drive's file is the same whoever asks for it.

use gazeflow_msg::{time::now_ns, FrameInfo, Header, FRAME_INFO_LEN};
use gazeflow_record::{Compression, RecordError, RecordOptions, Recorder, TopicId};
use gazeflow_sim::lighting::Lighting;
use gazeflow_sim::streams::{drive, DriveCounts, FrameRef, OpenLoop, Pair, Sink, Stream};
use gazeflow_sim::world::ObstacleCounts;
use gazeflow_sim::{Sim, SimConfig, SimError};
use std::collections::BTreeMap;
use std::convert::Infallible;
use std::path::PathBuf;
use std::time::Instant;

/// Why a drive was not written.
#[derive(Debug, thiserror::Error)]
pub enum DriveError {
    /// Nothing to record.
    #[error("--frames must be at least 1")]
    NoFrames,
    /// 0 is "no capture time" on the wire.
    #[error("--epoch-ns must be positive (0 means `no capture time` on the wire)")]
    ZeroEpoch,
    /// The simulator refused its settings.
    #[error("cannot set up the simulator: {0}")]
    Sim(#[from] SimError),
    /// The recording could not be written.
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// A drive to record: where, how long, which world.
#[derive(Debug, Clone)]
pub struct DriveOptions {
    /// The MCAP file to write.
    pub out: PathBuf,
    /// Car frames (30 per simulated second).
    pub frames: u64,
    /// Track, obstacles, lighting, head motion, eyes.
    pub seed: u64,
    /// Chunk compression.
    pub compression: Compression,
    /// Leave out the glasses' scene view (the largest stream).
    pub no_scene: bool,
    /// Cardboard boxes on the track.
    pub boxes: usize,
    /// Other cars on the track.
    pub cars: usize,
    /// Time of the first frame, ns since the Unix epoch (`None`: now).
    pub epoch_ns: Option<u64>,
    /// Topic prefix (the node id the recording stands in for).
    pub node: String,
    /// The simulator's per-drive exposure and tint variation off.
    pub fixed_lighting: bool,
    /// Another driver's eyes on the same drive (`SimConfig::gaze_seed`).
    pub gaze_seed: Option<u64>,
}

impl DriveOptions {
    /// `gazeflow sim record`'s defaults for `seed` into `out`.
    pub fn new(out: impl Into<PathBuf>, seed: u64) -> Self {
        Self {
            out: out.into(),
            frames: 1800,
            seed,
            compression: Compression::Zstd,
            no_scene: false,
            boxes: 5,
            cars: 2,
            epoch_ns: None,
            node: "camera".into(),
            fixed_lighting: false,
            gaze_seed: None,
        }
    }
}

/// Writes each stream to its topic with the headers the camera-source node would send.
struct RecordSink {
    recorder: Recorder,
    topics: Vec<(Stream, TopicId, u64)>,
    producer: String,
    epoch_ns: u64,
    now_sim_ns: u64,
    scratch: Vec<u8>,
}

impl RecordSink {
    fn write(&mut self, stream: Stream, payload: &[u8], of: FrameRef) -> Result<(), RecordError> {
        let Some(slot) = self.topics.iter_mut().find(|(s, _, _)| *s == stream) else {
            return Ok(());
        };
        let mut h = Header::new(stream.kind(), &self.producer);
        h.sequence = slot.2;
        h.capture_ns = of.capture_ns;
        h.source_sequence = of.sequence;
        // Sent the moment it is due: the simulated event time on the recording's clock.
        h.publish_ns = self.epoch_ns + self.now_sim_ns;
        h.payload_len = payload.len() as u32;
        slot.2 += 1;
        let topic = slot.1;
        self.recorder.write(topic, h.publish_ns, &h, payload)
    }
}

impl Sink for RecordSink {
    type Error = RecordError;

    fn wants(&self, stream: Stream) -> bool {
        self.topics.iter().any(|(s, _, _)| *s == stream)
    }

    fn before(&mut self, event_ns: u64) -> bool {
        self.now_sim_ns = event_ns;
        true
    }

    fn image(
        &mut self,
        stream: Stream,
        info: FrameInfo,
        of: FrameRef,
        render: &mut dyn FnMut(&mut [u8]),
    ) -> Result<(), RecordError> {
        let mut buf = std::mem::take(&mut self.scratch);
        buf.resize(info.payload_len(), 0);
        info.write_to(&mut buf);
        render(&mut buf[FRAME_INFO_LEN..]);
        let r = self.write(stream, &buf, of);
        self.scratch = buf;
        r
    }

    fn message(&mut self, stream: Stream, payload: &[u8], of: FrameRef) -> Result<(), RecordError> {
        self.write(stream, payload, of)
    }
}

/// Writes the drive; returns the one-line summary.
pub fn write_drive(args: &DriveOptions) -> Result<String, DriveError> {
    let mut sim = Sim::new(sim_config(args))?;
    let (line, _) = write_driven(args, &mut sim, OpenLoop)?;
    Ok(line)
}

/// The simulator `args` describe.
pub fn sim_config(args: &DriveOptions) -> SimConfig {
    SimConfig {
        seed: args.seed,
        obstacles: ObstacleCounts {
            boxes: args.boxes,
            cars: args.cars,
        },
        lighting: Lighting {
            jitter: if args.fixed_lighting {
                0.0
            } else {
                Lighting::default().jitter
            },
            ..Lighting::default()
        },
        gaze_seed: args.gaze_seed,
        ..SimConfig::default()
    }
}

/// Writes the drive `args` describe on `sim` while `driver` steers it (a policy, or
/// [`OpenLoop`]: the expert); the one-line summary and the drive's counts.
pub fn write_driven<D: Sink<Error = Infallible>>(
    args: &DriveOptions,
    sim: &mut Sim,
    driver: D,
) -> Result<(String, DriveCounts), DriveError> {
    if args.frames == 0 {
        return Err(DriveError::NoFrames);
    }
    let epoch_ns = args.epoch_ns.unwrap_or_else(now_ns);
    if epoch_ns == 0 {
        return Err(DriveError::ZeroEpoch);
    }
    let options = RecordOptions {
        compression: args.compression,
        ..RecordOptions::default()
    };
    let mut recorder = Recorder::create(&args.out, &options)?;
    let mut topics = Vec::new();
    for stream in Stream::ALL {
        if stream == Stream::Scene && args.no_scene {
            continue;
        }
        let id = recorder.add_topic(&format!("{}/{}", args.node, stream.name()), stream.kind())?;
        topics.push((stream, id, 0));
    }
    let mut pair = Pair {
        out: RecordSink {
            recorder,
            topics,
            producer: args.node.clone(),
            epoch_ns,
            now_sim_ns: 0,
            scratch: Vec::new(),
        },
        driver,
    };
    let start = Instant::now();
    let counts = drive(sim, &mut pair, args.frames, epoch_ns)?;
    let mut sink = pair.out;
    let stats = sim.stats();
    let mut facts = BTreeMap::new();
    for (k, v) in [
        ("seed", args.seed.to_string()),
        ("frames", counts.frames.to_string()),
        ("gaze_samples", counts.gaze_samples.to_string()),
        ("scene_frames", counts.scenes.to_string()),
        ("distance_m", format!("{:.2}", stats.distance_m)),
        ("obstacle_contacts", stats.collisions.to_string()),
        ("off_track_ticks", stats.off_track_ticks.to_string()),
        ("boxes", args.boxes.to_string()),
        ("cars", args.cars.to_string()),
    ] {
        facts.insert(k.to_string(), v);
    }
    sink.recorder.metadata("gazeflow.sim", facts)?;
    let bytes_in = sink.recorder.bytes_in();
    sink.recorder.finish()?;
    let secs = start.elapsed().as_secs_f64();
    let size = std::fs::metadata(&args.out).map(|m| m.len()).unwrap_or(0);
    let line = format!(
        "recorded {} frames, {} scene frames, {} gaze samples of seed {} to {} in {:.1} s ({:.1} frames/s, {:.0} MB/s in, {:.1} MB on disk)",
        counts.frames,
        counts.scenes,
        counts.gaze_samples,
        args.seed,
        args.out.display(),
        secs,
        counts.frames as f64 / secs,
        bytes_in as f64 / secs / 1e6,
        size as f64 / 1e6
    );
    Ok((line, counts))
}
