//! `gazeflow import run`: a run folder in the paper's layout, made by independent tools from a
//! simulated drive (car video .mp4 and scene video .mkv by Debian's ffmpeg, the VPS 19 `.tsv`
//! written as the tracker exports it, the ROS 1 bag by the PyPI `rosbags` package), imported
//! into recordings whose frames, commands and projected gaze are checked against the drive.

mod common;

use common::*;
use gazeflow_msg::{DriveCommand, FrameInfo, GazePoint};
use gazeflow_record::Recording;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// The bag clock of the drive's first frame (2022-04-12, as the paper's runs).
const EPOCH_NS: u64 = 1_649_772_191_000_000_000;
const FRAMES: usize = 60;
const IMAGE_TOPIC: &str = "/camera/color/image_raw/compressed";
const COMMAND_TOPIC: &str = "/vesc/low_level/ackermann_cmd_mux/output";

struct Drive {
    size: (u32, u32),
    scene_size: (u32, u32),
    /// (capture ns, rgb) per car frame.
    frames: Vec<(u64, Vec<u8>)>,
    scenes: Vec<(u64, Vec<u8>)>,
    /// Tracker samples in scene pixels.
    gaze: Vec<GazePoint>,
    /// The same samples in car pixels, exact.
    truth: Vec<GazePoint>,
    /// The expert's command per car frame.
    expert: Vec<DriveCommand>,
}

fn pixels(payload: &[u8]) -> ((u32, u32), Vec<u8>) {
    let info = FrameInfo::read_from(payload).expect("frame info");
    let px = payload[payload.len() - info.pixel_bytes()..].to_vec();
    ((info.width, info.height), px)
}

fn simulate(dir: &TestDir) -> Drive {
    let file = dir.path.join("sim.mcap");
    let f = file.to_str().expect("utf8");
    let epoch = EPOCH_NS.to_string();
    let n = FRAMES.to_string();
    let args = [
        "sim",
        "record",
        f,
        "--frames",
        &n,
        "--seed",
        "3",
        "--epoch-ns",
        &epoch,
    ];
    let out = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(120));
    assert!(out.status.success(), "{}", text(&out));
    let rec = Recording::open(&file).expect("drive");
    let mut d = Drive {
        size: (0, 0),
        scene_size: (0, 0),
        frames: Vec::new(),
        scenes: Vec::new(),
        gaze: Vec::new(),
        truth: Vec::new(),
        expert: Vec::new(),
    };
    for (_, capture, payload) in samples(&rec, "camera/frame") {
        let (size, px) = pixels(&payload);
        d.size = size;
        d.frames.push((capture, px));
    }
    for (_, capture, payload) in samples(&rec, "camera/scene") {
        let (size, px) = pixels(&payload);
        d.scene_size = size;
        d.scenes.push((capture, px));
    }
    for (topic, list) in [
        ("camera/gaze", &mut d.gaze),
        ("camera/gaze_truth", &mut d.truth),
    ] {
        for (_, _, payload) in samples(&rec, topic) {
            list.extend(GazePoint::decode_list(&payload).expect("gaze"));
        }
    }
    for (_, _, payload) in samples(&rec, "camera/expert") {
        d.expert
            .push(DriveCommand::decode(&payload).expect("command"));
    }
    assert_eq!(d.frames.len(), FRAMES);
    assert_eq!(d.expert.len(), FRAMES);
    d
}

fn ffmpeg(args: &[&str]) {
    let status = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y"])
        .args(args)
        .status()
        .expect("ffmpeg must be installed (tests/run installs Debian's ffmpeg)");
    assert!(status.success(), "ffmpeg {args:?}");
}

/// Raw frames to H.264 at 30 FPS (B-frames on, as a camera tool writes them).
fn encode(dir: &Path, name: &str, size: (u32, u32), frames: &[(u64, Vec<u8>)]) -> PathBuf {
    let raw = dir.join(format!("{name}.rgb"));
    let bytes: Vec<u8> = frames
        .iter()
        .flat_map(|(_, px)| px.iter().copied())
        .collect();
    std::fs::write(&raw, bytes).expect("raw");
    let out = dir.join(name);
    let s = format!("{}x{}", size.0, size.1);
    let (raw_s, out_s) = (raw.to_str().expect("utf8"), out.to_str().expect("utf8"));
    ffmpeg(&[
        "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", &s, "-r", "30", "-i", raw_s, "-c:v",
        "libx264", "-pix_fmt", "yuv420p", "-crf", "14", "-bf", "2", out_s,
    ]);
    out
}

/// The tracker's export: its own clock starts at 1000 s, the scene video at its first frame;
/// blinks are rows with an empty GazeTimeStamp.
fn write_tsv(path: &Path, d: &Drive) {
    let scene0 = d.scenes[0].0;
    let mut tsv = String::from(
        "# Recording start: 2022-04-12T14:03:11.000\n# system: {\"glasses\": \"VPS 19\"}\nFrontTimeStamp\tMediaTimeStamp\tGazeTimeStamp\tMediaFrameIndex\tGaze2dX\tGaze2dY\n",
    );
    for (i, g) in d.gaze.iter().enumerate() {
        let Some(video) = g.stamp_ns.checked_sub(scene0).map(|t| t as f64 * 1e-9) else {
            continue;
        };
        let frame = (video * 30.0) as u64;
        tsv.push_str(&format!("{:.6}\t{video:.6}\t", 1000.0 + video));
        if i % 17 == 5 {
            tsv.push_str(&format!("\t{frame}\t\t\n"));
        } else {
            tsv.push_str(&format!(
                "{:.6}\t{frame}\t{:.3}\t{:.3}\n",
                1000.0 + video,
                g.x_px,
                g.y_px
            ));
        }
    }
    std::fs::write(path, tsv).expect("tsv");
}

/// The bag, by `rosbags`: the expert's commands 1 ms before each frame, the car frames as
/// JPEG CompressedImage, and a topic nobody imports.
fn write_bag(dir: &Path, d: &Drive, car: &Path, compression: &str) -> PathBuf {
    let jpegs = dir.join("jpeg");
    std::fs::create_dir_all(&jpegs).expect("mkdir");
    let pattern = jpegs.join("f%03d.jpg");
    let car_s = car.to_str().expect("utf8");
    ffmpeg(&[
        "-i",
        car_s,
        "-q:v",
        "2",
        "-start_number",
        "0",
        pattern.to_str().expect("utf8"),
    ]);
    let bag = dir.join(format!("run-{compression}.bag"));
    let commands: Vec<serde_json::Value> = d
        .frames
        .iter()
        .zip(&d.expert)
        .map(|((t, _), c)| serde_json::json!([t - 1_000_000, c.steering_rad, c.speed_mps]))
        .collect();
    let images: Vec<serde_json::Value> = d
        .frames
        .iter()
        .enumerate()
        .map(|(i, (t, _))| serde_json::json!([t, jpegs.join(format!("f{i:03}.jpg"))]))
        .collect();
    let spec = serde_json::json!({
        "path": bag, "compression": compression, "chunk_bytes": 65536,
        "command_topic": COMMAND_TOPIC, "commands": commands,
        "image_topic": IMAGE_TOPIC, "images": images, "other_topic": "/chatter",
    });
    let spec_path = dir.join(format!("bag-{compression}.json"));
    std::fs::write(&spec_path, spec.to_string()).expect("spec");
    let script = workspace().join("tests/ros/write_bag.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(&spec_path)
        .output()
        .expect("python3 (tests/run puts the venv with `rosbags` first on PATH)");
    assert!(out.status.success(), "{}", text(&out));
    bag
}

/// A run folder: videos, tsv, bag and run.yaml with `sections`.
fn run_folder(dir: &TestDir, d: &Drive, compression: &str, sections: &str) -> PathBuf {
    let run = dir.path.join(format!("run-{compression}"));
    std::fs::create_dir_all(&run).expect("mkdir");
    let car = encode(&run, "car.mp4", d.size, &d.frames);
    encode(&run, "scene.mkv", d.scene_size, &d.scenes);
    write_tsv(&run.join("drive.tsv"), d);
    let bag = write_bag(&run, d, &car, compression);
    let yaml = format!(
        "bag: {}\nsections:\n{sections}sync:\n- video: 0\n  vps_video: 0\nvideo: car.mp4\nvps:\n  calibration: drive.cal\n  data: drive.tsv\n  video: scene.mkv\n",
        bag.file_name().and_then(|s| s.to_str()).expect("name")
    );
    std::fs::write(run.join("run.yaml"), yaml).expect("run.yaml");
    run
}

fn import(dir: &TestDir, args: &[&str]) -> (bool, String) {
    let mut all = vec!["import", "run"];
    all.extend_from_slice(args);
    let out = run_with_timeout(gazeflow(&dir.path, &all), Duration::from_secs(300));
    (out.status.success(), text(&out))
}

fn errors_px(points: &[GazePoint], truth: &[GazePoint]) -> Vec<f64> {
    let mut errs: Vec<f64> = points
        .iter()
        .filter_map(|p| {
            let t = truth
                .iter()
                .find(|t| t.stamp_ns.abs_diff(p.stamp_ns) < 100_000)?;
            Some(((p.x_px - t.x_px) as f64).hypot((p.y_px - t.y_px) as f64))
        })
        .collect();
    errs.sort_by(f64::total_cmp);
    errs
}

#[test]
#[ignore = "needs python3 with rosbags==0.11.9; run with --include-ignored (CI does)"]
fn a_run_folder_imports_with_the_bags_commands_and_the_projected_gaze() {
    let dir = TestDir::new("import-run");
    let d = simulate(&dir);
    let run = run_folder(&dir, &d, "lz4", "- start: 5\n  stop: 50\n");
    let out = dir.path.join("out/drive.mcap");
    // The scene camera looks later than the sync pair's frame numbers say (half a car frame).
    let lag_ms = format!("{:.6}", (d.scenes[0].0 - d.frames[0].0) as f64 / 1e6);
    let args = [
        run.to_str().expect("utf8"),
        out.to_str().expect("utf8"),
        "--sync-offset-ms",
        &lag_ms,
    ];
    let (ok, log) = import(&dir, &args);
    assert!(ok, "{log}");
    assert!(log.contains("45 frames"), "{log}");
    assert!(log.contains("/chatter (std_msgs/String)"), "{log}");
    let rec = Recording::open(&out).expect("recording");
    let frames = samples(&rec, "camera/frame");
    assert_eq!(frames.len(), 45);
    for (k, (_, capture, _)) in frames.iter().enumerate() {
        let want = d.frames[5 + k].0;
        assert!(
            capture.abs_diff(want) < 1_000_000,
            "frame {k}: {capture} vs {want}"
        );
    }
    let commands = samples(&rec, "car/expert");
    assert_eq!(commands.len(), 45, "every frame has the command in force");
    for (k, (seq, _, payload)) in commands.iter().enumerate() {
        assert_eq!(*seq, k as u64, "lineage of the frame");
        let c = DriveCommand::decode(payload).expect("command");
        assert_eq!(c, d.expert[5 + k], "frame {k}");
    }
    let points: Vec<GazePoint> = samples(&rec, "projector/points")
        .iter()
        .flat_map(|(_, _, p)| GazePoint::decode_list(p).expect("points"))
        .collect();
    assert_eq!(samples(&rec, "projector/points").len(), 45);
    assert_eq!(samples(&rec, "heatmap/attention").len(), 45);
    assert!(samples(&rec, "camera/scene").len() >= 45);
    let errs = errors_px(&points, &d.truth);
    assert!(
        errs.len() > 40,
        "only {} points matched of {}: {log}",
        errs.len(),
        points.len()
    );
    let median = errs[errs.len() / 2];
    // Raw frames give < 2 px (tests/gaze_projector.rs); H.264 at crf 14 costs a little.
    assert!(median <= 3.0, "median {median:.2} px: {log}");
    eprintln!("{log}\nmedian {median:.2} px over {} points", errs.len());

    // `export paper` gives back the coordinates of the imported recording.
    let paper = dir.path.join("paper");
    let args = [
        "export",
        "paper",
        out.to_str().expect("utf8"),
        paper.to_str().expect("utf8"),
        "--every",
        "0",
    ];
    let o = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(120));
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(paper.join("transformed_coords.csv")).expect("csv");
    let rows: Vec<(f32, f32)> = csv
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some((f.get(5)?.parse().ok()?, f.get(6)?.parse().ok()?))
        })
        .collect();
    assert_eq!(rows.len(), points.len());
    for (r, p) in rows.iter().zip(&points) {
        assert_eq!(*r, (p.x_px, p.y_px));
    }
}

#[test]
#[ignore = "needs python3 with rosbags==0.11.9; run with --include-ignored (CI does)"]
fn bag_frames_a_damaged_chunk_and_bad_files_are_named_and_the_rest_imports() {
    let dir = TestDir::new("import-bad");
    let d = simulate(&dir);
    let sections = "- start: 0\n  stop: 40\n- start: 100\n  stop: 120\n";
    let run = run_folder(&dir, &d, "bz2", sections);
    let bag = run.join("run-bz2.bag");
    let run_s = run.to_str().expect("utf8").to_string();

    // Frames from the bag's image topic; the second section lies past its 60 frames.
    let out = dir.path.join("bag.mcap");
    let args = [
        &run_s,
        out.to_str().expect("utf8"),
        "--frames-from-bag",
        IMAGE_TOPIC,
    ];
    let (ok, log) = import(&dir, &args);
    assert!(ok, "{log}");
    assert!(
        log.contains("section 2 (frames 100..120) is outside"),
        "{log}"
    );
    let rec = Recording::open(&out).expect("recording");
    let frames = samples(&rec, "camera/frame");
    assert_eq!(frames.len(), 40);
    for (k, (_, capture, _)) in frames.iter().enumerate() {
        assert_eq!(
            *capture, d.frames[k].0,
            "bag frames keep their header stamps"
        );
    }
    assert_eq!(samples(&rec, "car/expert").len(), 40);

    // A damaged chunk in the middle: named with its offset, the other chunks still read.
    let mut bytes = std::fs::read(&bag).expect("bag");
    let mid = bytes.len() / 2;
    for b in &mut bytes[mid..mid + 64] {
        *b ^= 0x5a;
    }
    std::fs::write(&bag, &bytes).expect("damage");
    let out2 = dir.path.join("damaged.mcap");
    let (ok, log) = import(&dir, &[&run_s, out2.to_str().expect("utf8")]);
    assert!(ok, "{log}");
    assert!(log.contains("run-bz2.bag: chunk at byte"), "{log}");
    let n = samples(&Recording::open(&out2).expect("rec"), "camera/frame").len();
    assert_eq!(n, 40, "the car video's frames do not depend on the bag");

    // A .tsv with other columns: gaze is named as not imported; frames and commands are.
    std::fs::write(run.join("drive.tsv"), "Time\tX\tY\n1.0\t2\t3\n").expect("tsv");
    let (ok, log) = import(&dir, &[&run_s, out2.to_str().expect("utf8")]);
    assert!(ok, "{log}");
    assert!(
        log.contains("drive.tsv:1: no `FrontTimeStamp` column"),
        "{log}"
    );

    // A sync pair past the end of the scene video.
    let yaml = std::fs::read_to_string(run.join("run.yaml")).expect("yaml");
    std::fs::write(
        run.join("run.yaml"),
        yaml.replace("vps_video: 0", "vps_video: 999"),
    )
    .expect("yaml");
    let (ok, log) = import(&dir, &[&run_s, out2.to_str().expect("utf8")]);
    assert!(ok, "{log}");
    assert!(
        log.contains("sync pair (video 0, vps_video 999) is past the end"),
        "{log}"
    );

    // A missing car video is an error that names it.
    std::fs::remove_file(run.join("car.mp4")).expect("rm");
    let (ok, log) = import(&dir, &[&run_s, out2.to_str().expect("utf8")]);
    assert!(!ok);
    assert!(log.contains("car.mp4: no such file"), "{log}");
}
