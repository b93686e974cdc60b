//! Recordings: `gazeflow sim record` writes what the simulator renders, byte for byte and the
//! same for a seed, and the camera source replays it exactly.

mod common;

use common::*;
use gazeflow_record::Recording;
use gazeflow_sim::{Due, Sim, SimConfig};
use std::path::Path;

const EPOCH: &str = "1700000000000000000";

fn record(dir: &TestDir, name: &str, args: &[&str]) -> std::path::PathBuf {
    let out = dir.path.join(name);
    let mut all = vec!["sim", "record", out.to_str().expect("utf-8 path")];
    all.extend_from_slice(args);
    let res = run_with_timeout(
        gazeflow(&dir.path, &all),
        std::time::Duration::from_secs(120),
    );
    assert!(res.status.success(), "{}", text(&res));
    assert!(text(&res).contains("recorded"), "{}", text(&res));
    out
}

fn frames_of(path: &Path, topic: &str) -> Vec<gazeflow_record::Recorded> {
    let rec = Recording::open(path).expect("open");
    rec.samples(|t| t == topic)
        .expect("readable")
        .collect::<Result<Vec<_>, _>>()
        .expect("decodes")
}

#[test]
fn sim_record_is_deterministic_and_holds_exactly_what_the_simulator_renders() {
    let dir = TestDir::new("sim-record");
    let args = ["--frames", "12", "--seed", "3", "--epoch-ns", EPOCH];
    let a = record(&dir, "a.mcap", &args);
    let b = record(&dir, "b.mcap", &args);
    let bytes_a = std::fs::read(&a).expect("read a");
    assert!(
        bytes_a == std::fs::read(&b).expect("read b"),
        "same seed, different files"
    );
    let c = record(
        &dir,
        "c.mcap",
        &["--frames", "12", "--seed", "4", "--epoch-ns", EPOCH],
    );
    assert!(bytes_a != std::fs::read(&c).expect("read c"));

    let rec = Recording::open(&a).expect("open");
    let topics = rec.topics().expect("topics");
    let count = |name: &str| {
        topics
            .iter()
            .find(|t| t.name == name)
            .and_then(|t| t.messages)
            .unwrap_or(0)
    };
    assert_eq!(count("camera/frame"), 12);
    assert_eq!(count("camera/labels"), 12);
    assert_eq!(count("camera/expert"), 12);
    assert_eq!(count("camera/gaze"), 24, "{topics:?}");
    assert_eq!(count("camera/gaze_truth"), 24);
    assert!((11..=12).contains(&count("camera/scene")), "{topics:?}");

    // The same drive rendered here, frame by frame.
    let mut sim = Sim::new(SimConfig {
        seed: 3,
        ..SimConfig::default()
    })
    .expect("sim");
    let mut expected = Vec::new();
    while expected.len() < 12 {
        if sim.advance() == Due::Frame {
            let mut px = vec![0u8; sim.frame_len()];
            sim.render_frame(&mut px);
            expected.push(px);
        }
    }
    let recorded = frames_of(&a, "camera/frame");
    assert_eq!(recorded.len(), 12);
    for (i, (r, px)) in recorded.iter().zip(&expected).enumerate() {
        assert_eq!(r.sample.header.sequence, i as u64);
        assert_eq!(r.sample.header.source_sequence, i as u64);
        assert!(r.sample.header.capture_ns >= 1_700_000_000_000_000_000);
        assert!(
            &r.sample.payload[16..] == px.as_slice(),
            "frame {i} differs"
        );
    }
}

#[test]
fn the_camera_source_replays_a_recording_byte_for_byte() {
    let dir = TestDir::new("replay");
    let file = record(
        &dir,
        "drive.mcap",
        &["--frames", "20", "--seed", "2", "--no-scene"],
    );
    let report = dir.path.join("report.json");
    let graph = format!(
        "name: e2e_replay\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{backend: mcap, path: \"{}\", pace: fast}}\n  - id: check\n    path: frame-check\n    inputs:\n      frame: {{source: cam/frame, queue_size: 4, policy: block}}\n    params: {{check_content: false, expect_frames: 20, digests: true, report: \"{}\"}}\n  - id: heat\n    path: heatmap-aggregator\n    inputs:\n      gaze: {{source: cam/gaze_truth, queue_size: 4, policy: block}}\n",
        file.display(),
        report.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let r = read_report(&report);
    let digests = r["digests"].as_array().expect("digests");
    let recorded = frames_of(&file, "camera/frame");
    assert_eq!(digests.len(), recorded.len());
    for (d, rec) in digests.iter().zip(&recorded) {
        let want = format!("{:016x}", xxhash_rust::xxh3::xxh3_64(&rec.sample.payload));
        assert_eq!(d["xxh3"], want.as_str());
        assert_eq!(d["source_sequence"], rec.sample.header.source_sequence);
        assert_eq!(d["capture_ns"], rec.sample.header.capture_ns);
    }
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_replay/cam.log"))
        .unwrap_or_default();
    // frame, gaze, gaze_truth, labels, expert: five topics (the graph reads two of them).
    assert!(log.contains("replayed 20 frames"), "{log}");
    assert!(log.contains("on 5 topics of camera"), "{log}");
}

#[test]
fn replaying_a_file_that_is_not_a_recording_is_a_clear_error() {
    let dir = TestDir::new("replay-bad");
    let junk = dir.write("junk.mcap", "this is not an MCAP file");
    let graph = format!(
        "name: e2e_replay_bad\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{backend: mcap, path: \"{}\", pace: fast}}\n    restart: never\n",
        junk.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(!out.status.success());
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_replay_bad/cam.log"))
        .expect("cam log");
    assert!(log.contains("junk.mcap"), "{log}");
    // The cause travels as the error's source and is printed with it.
    assert!(log.contains("not an MCAP file"), "{log}");
}

fn python_has_mcap() -> bool {
    std::process::Command::new("python3")
        .args(["-c", "import mcap, mcap_protobuf"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

#[test]
#[ignore = "needs python3 with mcap and mcap-protobuf-support; run with --include-ignored (CI does)"]
fn the_official_python_mcap_reader_decodes_every_stream() {
    require(
        python_has_mcap(),
        "python3 that can import mcap (pip install mcap mcap-protobuf-support)",
    );
    let dir = TestDir::new("python-mcap");
    let file = record(&dir, "drive.mcap", &["--frames", "8", "--seed", "6"]);
    let export = dir.path.join("frames");
    let out = std::process::Command::new("python3")
        .arg(workspace().join("examples/python/read_recording.py"))
        .arg(&file)
        .args(["--export", "camera/frame"])
        .arg(&export)
        .output()
        .expect("python3 runs");
    assert!(out.status.success(), "{}", text(&out));
    let summary: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("script prints JSON");
    let topics = Recording::open(&file)
        .expect("open")
        .topics()
        .expect("topics");
    assert_eq!(topics.len(), 6);
    for t in &topics {
        let py = &summary["topics"][&t.name];
        assert_eq!(py["messages"], t.messages.unwrap_or(0), "{}: {py}", t.name);
        assert_eq!(py["schema"], t.schema.as_str(), "{}", t.name);
    }
    assert_eq!(summary["topics"]["camera/frame"]["size"][0], 848);
    assert_eq!(summary["topics"]["camera/gaze"]["circles"], 16);
    assert_eq!(summary["exported"], 8);
    for r in frames_of(&file, "camera/frame") {
        let ppm = std::fs::read(export.join(format!("{:06}.ppm", r.sample.header.sequence)))
            .expect("exported frame");
        let pixels = &ppm[ppm.len() - (r.sample.payload.len() - 16)..];
        assert!(
            pixels == &r.sample.payload[16..],
            "frame {} differs",
            r.sample.header.sequence
        );
    }
}

/// Foxglove's Image panel draws an annotation on the image with the same timestamp (the
/// message's `timestamp`, which the recorder takes from the header's capture time): gaze in
/// scene pixels must carry scene frames' times, gaze in car pixels car frames' times.
#[test]
fn every_annotation_carries_the_timestamp_of_the_image_it_belongs_to() {
    let dir = TestDir::new("sim-stamps");
    let a = record(
        &dir,
        "a.mcap",
        &["--frames", "30", "--seed", "5", "--epoch-ns", EPOCH],
    );
    let stamps = |topic: &str| -> std::collections::BTreeSet<u64> {
        frames_of(&a, topic)
            .iter()
            .map(|m| m.sample.header.capture_ns)
            .collect()
    };
    let (car, scene) = (stamps("camera/frame"), stamps("camera/scene"));
    assert!(
        car.len() >= 30 && scene.len() >= 29,
        "{} car, {} scene",
        car.len(),
        scene.len()
    );
    assert!(
        car.is_disjoint(&scene),
        "scene frames are taken between car frames"
    );
    let gaze = frames_of(&a, "camera/gaze");
    assert!(gaze.len() >= 55, "{} gaze messages", gaze.len());
    let paired = gaze
        .iter()
        .filter(|m| scene.contains(&m.sample.header.capture_ns))
        .count();
    // Only samples taken before the first scene frame may lack one.
    assert!(
        paired + 2 >= gaze.len(),
        "{paired} of {} scene gaze paired",
        gaze.len()
    );
    for m in frames_of(&a, "camera/gaze_truth") {
        assert!(
            car.contains(&m.sample.header.capture_ns),
            "car gaze on a car frame"
        );
    }
    for m in frames_of(&a, "camera/labels") {
        assert!(
            car.contains(&m.sample.header.capture_ns),
            "boxes on a car frame"
        );
    }
}
