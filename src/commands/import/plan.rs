//! Working out a run once before its sections are imported: where the car frames come from and
//! when each was taken on the bag clock, how the glasses' video and gaze map onto that clock
//! (the run's first `sync` pair), and the driver's commands.

use super::{bag_data, sources, CarSource, Notes, Plan};
use crate::cli::ImportRunArgs;
use anyhow::{bail, Result};
use gazeflow_gaze::run_file::RunFile;
use gazeflow_gaze::sync::ClockSync;
use gazeflow_gaze::vps19::Vps19Tsv;
use gazeflow_gaze::GazeSource;
use gazeflow_record::ImageCodec;
use gazeflow_ros1::bag::Bag;
use gazeflow_ros1::msgs::Header;
use std::path::{Path, PathBuf};

fn exists(p: &Path, what: &str) -> Result<()> {
    if p.is_file() {
        Ok(())
    } else {
        bail!("{}: no such file (the run's {what})", p.display())
    }
}

/// Car frame times from the video or the bag topic.
fn car_times(car: &CarSource) -> Result<Vec<u64>> {
    match car {
        CarSource::Video(p) => Ok(gazeflow_video::frame_times(p)?),
        CarSource::Bag { path, topic } => {
            let bag = Bag::open(path)?;
            let mut times = Vec::new();
            bag.read(
                |c| &c.topic == topic,
                |_, t, bytes| {
                    let stamp = Header::decode_prefix(bytes).map_or(0, |h| h.stamp_ns);
                    times.push(sources::stamp_or(stamp, t));
                    true
                },
            );
            if times.is_empty() {
                bail!("{}: no messages on {topic}", path.display());
            }
            Ok(times)
        }
    }
}

/// Gaze samples on the car clock; rows that could not be used are noted.
fn read_gaze(tsv: &Path, to_car: i64, notes: &mut Notes) -> Vec<(i64, f32, f32)> {
    let mut src = match Vps19Tsv::open(tsv) {
        Ok(s) => s,
        Err(e) => {
            notes.add(format!("gaze not imported: {e}"));
            return Vec::new();
        }
    };
    let mut out = Vec::new();
    loop {
        match src.next_sample() {
            Ok(Some(s)) => out.push((s.video_time_ns + to_car, s.scene_px.0, s.scene_px.1)),
            Ok(None) => break,
            Err(e) => {
                notes.add(format!("gaze read stopped: {e}"));
                break;
            }
        }
    }
    if src.skipped.malformed > 0 {
        notes.add(format!(
            "{} gaze rows unreadable, skipped; the first: {}",
            src.skipped.malformed,
            src.first_problem.as_deref().unwrap_or("?")
        ));
    }
    tracing::info!(
        "{}: {} gaze samples, {} rows without gaze",
        tsv.display(),
        out.len(),
        src.skipped.no_gaze
    );
    out.sort_by_key(|g| g.0);
    out
}

fn open_bag(run: &RunFile, notes: &mut Notes) -> Option<Bag> {
    let path = run.bag.as_ref()?;
    match Bag::open(path) {
        Ok(b) => Some(b),
        Err(e) => {
            notes.add(format!("no commands: {e}"));
            None
        }
    }
}

fn car_source(args: &ImportRunArgs, run: &RunFile, bag: Option<&Bag>) -> Result<CarSource> {
    if let Some(topic) = &args.frames_from_bag {
        let Some(bag) = bag else {
            bail!("--frames-from-bag needs the run's bag, and it could not be opened");
        };
        return Ok(CarSource::Bag {
            path: bag.path().to_path_buf(),
            topic: topic.clone(),
        });
    }
    let Some(video) = &run.car_video else {
        bail!("run.yaml names no car `video` (or take the frames from the bag: --frames-from-bag TOPIC)");
    };
    exists(video, "car video")?;
    Ok(CarSource::Video(video.clone()))
}

/// The scene video and the shift that puts its times (and the gaze's) on the car clock.
fn scene_sync(
    run: &RunFile,
    car_times: &[u64],
    extra_ns: i64,
    notes: &mut Notes,
) -> Option<(PathBuf, i64, i64)> {
    let Some(scene) = run.scene_video.clone() else {
        notes.add("run.yaml names no scene video (`vps: video`): gaze not projected");
        return None;
    };
    let times = match exists(&scene, "scene video")
        .and_then(|_| Ok(gazeflow_video::frame_times(&scene)?))
    {
        Ok(t) if !t.is_empty() => t,
        Ok(_) => {
            notes.add(format!(
                "{}: no frames: gaze not projected",
                scene.display()
            ));
            return None;
        }
        Err(e) => {
            notes.add(format!("{e:#}: gaze not projected"));
            return None;
        }
    };
    let rel = |t: &[u64]| -> Vec<i64> { t.iter().map(|&v| v as i64 - t[0] as i64).collect() };
    let pair = run.sync[0];
    let Some(sync) = ClockSync::from_pair(pair, &rel(car_times), &rel(&times)) else {
        notes.add(format!(
            "run.yaml: the sync pair (video {}, vps_video {}) is past the end of the car frames ({}) or the scene video ({} frames): gaze not projected",
            pair.car_frame,
            pair.scene_frame,
            car_times.len(),
            times.len()
        ));
        return None;
    };
    let gaze_shift = sync.offset_ns + extra_ns;
    Some((scene, gaze_shift - times[0] as i64, gaze_shift))
}

/// What the bag gave, and what it did not, for the summary.
fn note_bag(b: &Bag, facts: &bag_data::BagFacts, notes: &mut Notes) {
    for d in &facts.damage {
        let (path, at, what) = (b.path().display(), d.offset, &d.what);
        notes.add(format!(
            "{path}: chunk at byte {at}: {what} (its messages skipped)"
        ));
    }
    match &facts.command_topic {
        None => notes.add(format!(
            "{}: no Ackermann command topic: no labels",
            b.path().display()
        )),
        Some(t) if facts.commands.is_empty() => notes.add(format!("{t}: no readable commands")),
        Some(t) => tracing::info!("{} commands from {t}", facts.commands.len()),
    }
    if facts.bad_commands > 0 {
        notes.add(format!(
            "{} command messages did not decode",
            facts.bad_commands
        ));
    }
    let unused: Vec<String> = facts
        .unused
        .iter()
        .map(|(t, k)| format!("{t} ({k})"))
        .collect();
    if !unused.is_empty() {
        println!("bag topics not imported: {}", unused.join(", "));
    }
}

/// The car video's first frame on the bag clock: the camera topic's first message, else the
/// bag's first message, else 1 s (no bag: the run's own clock).
fn video_start(facts: &bag_data::BagFacts, bag: Option<&Bag>) -> u64 {
    if let Some((topic, t)) = &facts.camera_start {
        println!("car video starts with the first {topic} message");
        return *t;
    }
    match bag.and_then(Bag::time_range_ns) {
        Some((start, _)) => {
            println!(
                "car video starts with the bag (no camera topic; --video-start-ns to say otherwise)"
            );
            start
        }
        None => 1_000_000_000,
    }
}

/// Reads what every section shares.
pub fn make(args: &ImportRunArgs, run: &RunFile, notes: &mut Notes) -> Result<Plan> {
    let codec: ImageCodec = args.codec;
    let bag = open_bag(run, notes);
    let facts = match &bag {
        Some(b) => bag_data::read(b, args.command_topic.as_deref())?,
        None => bag_data::BagFacts::default(),
    };
    if let Some(b) = &bag {
        note_bag(b, &facts, notes);
    }
    let car = car_source(args, run, bag.as_ref())?;
    let car_times = car_times(&car)?;
    let Some(&car_t0_ns) = car_times.first() else {
        bail!("the car frames' source has no frames ({car:?})");
    };
    let epoch_ns = match (&car, args.video_start_ns) {
        (_, Some(ns)) => ns,
        (CarSource::Bag { .. }, None) => car_t0_ns,
        (CarSource::Video(_), None) => video_start(&facts, bag.as_ref()),
    };
    let extra_ns = (args.sync_offset_ms * 1e6).round() as i64;
    let (scene, scene_to_car_ns, gaze) = match scene_sync(run, &car_times, extra_ns, notes) {
        Some((scene, to_car, gaze_shift)) => (
            Some(scene),
            to_car,
            read_gaze(&run.gaze_tsv, gaze_shift, notes),
        ),
        None => (None, 0, Vec::new()),
    };
    Ok(Plan {
        car,
        car_times,
        car_t0_ns,
        epoch_ns,
        scene,
        scene_to_car_ns,
        gaze,
        commands: facts.commands,
        max_age_ns: args.command_max_age_ms.saturating_mul(1_000_000),
        codec,
        no_scene: args.no_scene,
        sigma_px: args.sigma_px,
    })
}
