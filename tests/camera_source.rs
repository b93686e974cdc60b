//! The camera source in real graphs: the simulator's streams at their own rates, and image
//! directories, bad files included.

mod common;

use common::*;

#[test]
fn the_simulator_publishes_frames_scene_and_gaze_at_their_rates() {
    let dir = TestDir::new("sim-streams");
    let frames = dir.path.join("frames.json");
    let scene = dir.path.join("scene.json");
    let graph = format!(
        "name: e2e_sim\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{frames: 60, pace: fast, width: 320, height: 180, scene_width: 320, scene_height: 180}}\n  - id: frames\n    path: frame-check\n    inputs:\n      frame: {{source: cam/frame, queue_size: 2, policy: block}}\n    params: {{check_content: false, expect_frames: 60, width: 320, height: 180, report: \"{}\"}}\n  - id: scene\n    path: frame-check\n    inputs:\n      frame: {{source: cam/scene, queue_size: 2, policy: block}}\n    params: {{check_content: false, width: 320, height: 180, report: \"{}\"}}\n  - id: heat\n    path: heatmap-aggregator\n    inputs:\n      gaze: {{source: cam/gaze_truth, queue_size: 4, policy: block}}\n    params: {{width: 320, height: 180}}\n",
        frames.display(),
        scene.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let f = read_report(&frames);
    assert_eq!(f["frames"], 60);
    assert_eq!(f["gaps"], 0);
    // The scene camera runs at the same 30 FPS, half a frame later: 60 car frames, 59 or 60 scenes.
    let s = read_report(&scene);
    let n = s["frames"].as_u64().unwrap_or(0);
    assert!((59..=60).contains(&n), "scene frames: {s}");
    let t = text(&out);
    // 60 frames at 30 FPS are 2 s of simulated time: 120 eye-tracker samples at 60 Hz.
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_sim/cam.log"))
        .unwrap_or_default();
    assert!(
        log.contains("sent 60 frames and 120 gaze samples"),
        "{log}\n{t}"
    );
    // The run's summary row of the aggregator: `heat  finished  0  exit 0 ...`.
    let heat = summary_row(&t, "heat");
    assert_eq!(heat.get(1), Some(&"finished"), "{t}");
    assert_eq!(heat.get(2), Some(&"0"), "no restarts: {t}");
}

#[test]
fn an_image_directory_is_published_and_bad_files_are_skipped() {
    let dir = TestDir::new("images");
    let images = dir.path.join("images");
    std::fs::create_dir_all(&images).expect("mkdir");
    for i in 0..5u8 {
        let img = image::RgbImage::from_fn(64, 48, |x, y| image::Rgb([i * 40, x as u8, y as u8]));
        img.save(images.join(format!("frame_{i:03}.png")))
            .expect("write png");
    }
    // A grey PNG (converted to RGB), and a file that only claims to be a JPEG.
    image::GrayImage::from_pixel(64, 48, image::Luma([7]))
        .save(images.join("frame_005.png"))
        .expect("write grey png");
    std::fs::write(images.join("frame_006.jpg"), b"not a jpeg").expect("write junk");
    std::fs::write(images.join("notes.txt"), b"ignored").expect("write txt");
    let report = dir.path.join("report.json");
    let graph = format!(
        "name: e2e_images\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{backend: images, path: \"{}\", pace: fast}}\n  - id: check\n    path: frame-check\n    inputs:\n      frame: {{source: cam/frame, queue_size: 8, policy: block}}\n    params: {{check_content: false, expect_frames: 6, width: 64, height: 48, report: \"{}\"}}\n",
        images.display(),
        report.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let r = read_report(&report);
    assert_eq!(r["frames"], 6, "{r}");
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_images/cam.log"))
        .expect("cam log");
    assert!(
        log.contains("skipping") && log.contains("frame_006.jpg"),
        "{log}"
    );
    assert!(log.contains("sent 6 of 7 images"), "{log}");
}

#[test]
fn a_missing_image_directory_is_a_clear_error() {
    let dir = TestDir::new("images-missing");
    let graph = "name: e2e_noimages\nnodes:\n  - id: cam\n    path: camera-source\n    params: {backend: images, path: /nonexistent/gazeflow-images, pace: fast}\n    restart: never\n";
    let out = run_graph(&dir, graph);
    assert!(!out.status.success());
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_noimages/cam.log"))
        .expect("cam log");
    assert!(
        log.contains("cannot read image directory /nonexistent/gazeflow-images"),
        "{log}"
    );
}

#[test]
fn a_video_file_from_an_independent_encoder_plays_through_a_graph() {
    let dir = TestDir::new("video");
    let clip = dir.path.join("clip.mkv");
    let status = std::process::Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-f", "lavfi", "-i"])
        .arg("testsrc=size=320x240:rate=30")
        .args(["-frames:v", "45", "-c:v", "libx264", "-pix_fmt", "yuv420p"])
        .arg(&clip)
        .status()
        .expect("ffmpeg must be installed (.ci/run installs Debian's ffmpeg)");
    assert!(status.success());
    let report = dir.path.join("report.json");
    let graph = format!(
        "name: e2e_video\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{backend: video, path: \"{}\", pace: fast}}\n  - id: check\n    path: frame-check\n    inputs:\n      frame: {{source: cam/frame, queue_size: 4, policy: block}}\n    params: {{check_content: false, expect_frames: 45, width: 320, height: 240, digests: true, report: \"{}\"}}\n",
        clip.display(),
        report.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let r = read_report(&report);
    assert_eq!(r["frames"], 45, "{r}");
    assert_eq!(r["gaps"], 0, "{r}");
    // Even played as fast as possible, capture times follow the clip's 30 FPS timestamps.
    let stamps: Vec<u64> = r["digests"]
        .as_array()
        .expect("digests")
        .iter()
        .filter_map(|d| d["capture_ns"].as_u64())
        .collect();
    assert_eq!(stamps.len(), 45);
    for (i, w) in stamps.windows(2).enumerate() {
        let dt = w[1] as f64 - w[0] as f64;
        assert!((dt - 1e9 / 30.0).abs() < 1e6, "frame {i}: {dt} ns apart");
    }
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_video/cam.log"))
        .unwrap_or_default();
    assert!(log.contains("sent 45 frames"), "{log}");
}

#[test]
fn rust_log_in_a_nodes_env_sets_its_level_and_lines_carry_it() {
    let dir = TestDir::new("log-levels");
    let graph = |env: &str| {
        format!("name: e2e_loglevel\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{frames: 5, pace: fast, width: 64, height: 48, scene_width: 64, scene_height: 48}}\n{env}  - id: quiet\n    path: camera-source\n    params: {{frames: 5, pace: fast, width: 64, height: 48, scene_width: 64, scene_height: 48}}\n    env: {{RUST_LOG: warn}}\n")
    };
    let out = run_graph(&dir, &graph(""));
    assert!(out.status.success(), "{}", text(&out));
    let t = text(&out);
    // The launcher puts the id in front; the node adds its level.
    assert!(t.contains("cam |  INFO sim seed"), "{t}");
    assert!(
        !t.contains("quiet |  INFO"),
        "RUST_LOG=warn keeps info out: {t}"
    );
    let out = run_graph(&dir, &graph("    env: {RUST_LOG: debug}\n"));
    assert!(out.status.success(), "{}", text(&out));
    let t = text(&out);
    assert!(
        t.contains("cam | DEBUG gazeflow_node"),
        "debug lines name their module: {t}"
    );
    assert!(!t.contains("quiet | DEBUG"), "{t}");
}
