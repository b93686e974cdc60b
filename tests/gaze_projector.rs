//! The gaze path as a graph: simulated camera and glasses -> gaze projector -> heatmap
//! aggregator, recorded by the logger. Projected gaze must sit on the simulator's exact gaze,
//! there must be one point message per car frame, and every attention map must peak at its
//! frame's projected gaze.

mod common;

use common::*;
use gazeflow_msg::{FrameInfo, GazePoint, FRAME_INFO_LEN};
use gazeflow_record::Recording;
use std::collections::HashMap;
use std::path::Path;

const FRAMES: u64 = 90;

fn topic(path: &Path, name: &str) -> Vec<gazeflow_record::Recorded> {
    Recording::open(path)
        .expect("open")
        .samples(|t| t == name)
        .expect("readable")
        .collect::<Result<Vec<_>, _>>()
        .expect("decodes")
}

#[test]
fn projected_gaze_lands_on_the_true_gaze_and_maps_peak_there() {
    let dir = TestDir::new("projector");
    let rec = dir.path.join("drive.mcap");
    let graph = format!(
        "name: e2e_projector
nodes:
  - id: camera
    path: camera-source
    params: {{backend: sim, seed: 3, frames: {FRAMES}}}
  - id: projector
    path: gaze-projector
    inputs:
      frame: {{source: camera/frame, queue_size: 4, policy: block}}
      scene: {{source: camera/scene, queue_size: 4, policy: block}}
      gaze: {{source: camera/gaze, queue_size: 16, policy: block}}
  - id: heatmap
    path: heatmap-aggregator
    inputs:
      gaze: {{source: projector/points, queue_size: 16, policy: block}}
  - id: log
    path: logger
    params: {{path: \"{}\"}}
    inputs:
      truth: {{source: camera/gaze_truth, queue_size: 64, policy: block}}
      points: {{source: projector/points, queue_size: 64, policy: block}}
      attention: {{source: heatmap/attention, queue_size: 64, policy: block}}
",
        rec.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));

    let mut truth: HashMap<u64, (f32, f32)> = HashMap::new();
    for r in topic(&rec, "camera/gaze_truth") {
        for g in GazePoint::decode_list(&r.sample.payload).expect("gaze") {
            truth.insert(g.stamp_ns, (g.x_px, g.y_px));
        }
    }
    let points = topic(&rec, "projector/points");
    assert_eq!(
        points.len() as u64,
        FRAMES,
        "one point message per car frame"
    );
    let mut errs = Vec::new();
    let mut per_frame = Vec::new();
    for (i, r) in points.iter().enumerate() {
        assert_eq!(
            r.sample.header.source_sequence, i as u64,
            "lineage is the car frame"
        );
        let pts = GazePoint::decode_list(&r.sample.payload).expect("points");
        for p in &pts {
            assert!(p.x_px >= 0.0 && p.x_px < 848.0 && p.y_px >= 0.0 && p.y_px < 480.0);
            let &(x, y) = truth
                .get(&p.stamp_ns)
                .expect("every point is a tracker sample");
            errs.push(((p.x_px - x) as f64).hypot((p.y_px - y) as f64));
        }
        per_frame.push(pts);
    }
    errs.sort_by(f64::total_cmp);
    assert!(errs.len() > 60, "only {} points projected", errs.len());
    let median = errs[errs.len() / 2];
    let p95 = errs[errs.len() * 95 / 100];
    assert!(
        median <= 2.0 && p95 <= 6.0,
        "median {median:.2} px, p95 {p95:.2} px"
    );

    let maps = topic(&rec, "heatmap/attention");
    assert_eq!(maps.len(), points.len(), "one map per point message");
    let mut checked = 0;
    for (m, pts) in maps.iter().zip(&per_frame) {
        if pts.is_empty() {
            continue;
        }
        let info = FrameInfo::parse(&m.sample.payload).expect("map");
        let px = &m.sample.payload[FRAME_INFO_LEN..];
        let at = |x: f32, y: f32| px[y as usize * info.stride as usize + x as usize];
        // Fresh points are full-height peaks; older ones have decayed below them.
        for p in pts {
            assert!(
                at(p.x_px, p.y_px) >= 250,
                "no peak at ({}, {})",
                p.x_px,
                p.y_px
            );
        }
        let (mut best, mut bx, mut by) = (0u8, 0usize, 0usize);
        for y in 0..info.height as usize {
            for x in 0..info.width as usize {
                let v = px[y * info.stride as usize + x];
                if v > best {
                    (best, bx, by) = (v, x, y);
                }
            }
        }
        let near = pts
            .iter()
            .map(|p| (p.x_px - bx as f32 - 0.5).hypot(p.y_px - by as f32 - 0.5))
            .fold(f32::INFINITY, f32::min);
        assert!(
            near < 3.0,
            "map peak ({bx}, {by}) is {near:.1} px from the frame's gaze"
        );
        checked += 1;
    }
    assert!(checked > 20, "only {checked} maps with gaze");
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_projector/projector.log"))
        .unwrap_or_default();
    assert!(log.contains("registered"), "{log}");
}

/// Renders one car frame and the scene view showing it; returns the true scene-to-car map.
fn render_pair(dir: &TestDir) -> (std::path::PathBuf, std::path::PathBuf, glam::Mat3) {
    use gazeflow_sim::{Due, Sim, SimConfig};
    let mut sim = Sim::new(SimConfig {
        seed: 5,
        ..SimConfig::default()
    })
    .expect("sim");
    let cfg = sim.config().clone();
    let mut car = vec![0u8; sim.frame_len()];
    let mut scene = vec![0u8; sim.scene_len()];
    let mut rendered = false;
    let truth = loop {
        match sim.advance() {
            Due::Frame => {
                sim.render_frame(&mut car);
                rendered = true;
            }
            Due::Scene if rendered && sim.frames_so_far() > 20 => {
                break sim.render_scene(&mut scene).car_to_scene
            }
            Due::Scene => {
                sim.render_scene(&mut scene);
            }
            Due::Gaze => {
                sim.gaze();
            }
        }
    };
    let car_png = dir.path.join("car.png");
    let scene_png = dir.path.join("scene.png");
    image::RgbImage::from_raw(cfg.width, cfg.height, car)
        .expect("car image")
        .save(&car_png)
        .expect("save car");
    image::RgbImage::from_raw(cfg.scene_width, cfg.scene_height, scene)
        .expect("scene image")
        .save(&scene_png)
        .expect("save scene");
    (scene_png, car_png, truth.inverse())
}

#[test]
fn gaze_register_prints_the_true_homography_and_fails_clearly_on_unrelated_images() {
    let dir = TestDir::new("register");
    let (scene, car, scene_to_car) = render_pair(&dir);
    let (s, c) = (scene.to_str().expect("utf8"), car.to_str().expect("utf8"));
    let out = run_with_timeout(
        gazeflow(&dir.path, &["gaze", "register", s, c, "--json"]),
        std::time::Duration::from_secs(60),
    );
    assert!(out.status.success(), "{}", text(&out));
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("one JSON object on stdout");
    let h: Vec<f64> = v["scene_to_car"]
        .as_array()
        .expect("scene_to_car")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    assert_eq!(h.len(), 9);
    assert!(v["quality"]["inliers"].as_u64().expect("inliers") >= 24);
    // Compare on a grid of scene points that show the car frame.
    let car_to_scene = scene_to_car.inverse();
    let mut worst: f64 = 0.0;
    for gx in 1..8 {
        for gy in 1..4 {
            let p = glam::Vec3::new(gx as f32 * 106.0, gy as f32 * 120.0, 1.0);
            let sp = car_to_scene * p;
            let (x, y) = ((sp.x / sp.z) as f64, (sp.y / sp.z) as f64);
            let w = h[6] * x + h[7] * y + h[8];
            let (u, v) = (
                (h[0] * x + h[1] * y + h[2]) / w,
                (h[3] * x + h[4] * y + h[5]) / w,
            );
            worst = worst.max((u - p.x as f64).hypot(v - p.y as f64));
        }
    }
    assert!(
        worst < 2.0,
        "registered map is {worst:.2} px off inside the frame"
    );
    // The table form says the same in words.
    let table = run_with_timeout(
        gazeflow(&dir.path, &["gaze", "register", s, c]),
        std::time::Duration::from_secs(60),
    );
    assert!(text(&table).contains("inliers of"), "{}", text(&table));
    // A flat gray image holds no screen: exit 1 and a reason.
    let flat = dir.path.join("flat.png");
    image::GrayImage::from_pixel(960, 540, image::Luma([90]))
        .save(&flat)
        .expect("save");
    let bad = run_with_timeout(
        gazeflow(
            &dir.path,
            &["gaze", "register", flat.to_str().expect("utf8"), c],
        ),
        std::time::Duration::from_secs(60),
    );
    assert_eq!(bad.status.code(), Some(1), "{}", text(&bad));
    assert!(text(&bad).contains("too few keypoints"), "{}", text(&bad));
    let missing = run_with_timeout(
        gazeflow(&dir.path, &["gaze", "register", "nope.png", c]),
        std::time::Duration::from_secs(60),
    );
    assert!(!missing.status.success());
    assert!(text(&missing).contains("nope.png"), "{}", text(&missing));
}

/// Writes the simulator's eye tracker as a VPS 19 export: header lines, the documented
/// columns, blinks as rows with an empty GazeTimeStamp, on a tracker clock that starts at
/// 1000 s while the scene video starts at 0.
fn write_vps19(path: &Path, seed: u64, frames: u64) {
    use gazeflow_sim::{Due, Sim, SimConfig};
    let mut sim = Sim::new(SimConfig {
        seed,
        ..SimConfig::default()
    })
    .expect("sim");
    let mut car = vec![0u8; sim.frame_len()];
    let mut tsv = String::from(
        "# Recording start: 2022-04-12T14:03:11.250\n# system: {\"glasses\": \"VPS 19\"}\nFrontTimeStamp\tMediaTimeStamp\tGazeTimeStamp\tMediaFrameIndex\tGaze2dX\tGaze2dY\tPupilDiaLeft\n",
    );
    // Scene frame 0 is taken half a car frame after car frame 0.
    let scene_start_s = 0.5 / 30.0;
    let tracker = 1000.0;
    loop {
        match sim.advance() {
            Due::Frame => {
                if sim.frames_so_far() > frames {
                    break;
                }
                sim.render_frame(&mut car);
            }
            Due::Scene => {}
            Due::Gaze => {
                let g = sim.gaze();
                let video = g.time_ns as f64 * 1e-9 - scene_start_s;
                if video < 0.0 {
                    continue;
                }
                let frame = (video * 30.0) as u64;
                match g.scene_px {
                    Some(p) => tsv.push_str(&format!(
                        "{:.6}\t{video:.6}\t{:.6}\t{frame}\t{:.3}\t{:.3}\t3.1\n",
                        tracker + video,
                        tracker + video,
                        p.x,
                        p.y
                    )),
                    None => tsv.push_str(&format!(
                        "{:.6}\t{video:.6}\t\t{frame}\t\t\t\n",
                        tracker + video
                    )),
                }
            }
        }
    }
    std::fs::write(path, tsv).expect("write tsv");
}

#[test]
fn a_vps19_export_replays_through_the_projector_with_a_run_yaml_sync_pair() {
    let dir = TestDir::new("projector-tsv");
    let frames = 60;
    write_vps19(&dir.path.join("drive.tsv"), 4, frames);
    // The paper's run.yaml layout; the sync pair says car frame 0 = scene frame 0, and the
    // half-frame the scene camera lags by is the fine offset.
    dir.write(
        "run.yaml",
        "sync:\n- video: 0\n  vps_video: 0\nvideo: car.mp4\nvps:\n  data: drive.tsv\n  video: scene.mp4\n",
    );
    let rec = dir.path.join("drive.mcap");
    let graph = format!(
        "name: e2e_projector_tsv
nodes:
  - id: camera
    path: camera-source
    params: {{backend: sim, seed: 4, frames: {frames}}}
  - id: projector
    path: gaze-projector
    params: {{run_file: \"{}\", sync_offset_ms: 16.6666667}}
    inputs:
      frame: {{source: camera/frame, queue_size: 4, policy: block}}
      scene: {{source: camera/scene, queue_size: 4, policy: block}}
  - id: log
    path: logger
    params: {{path: \"{}\"}}
    inputs:
      truth: {{source: camera/gaze_truth, queue_size: 64, policy: block}}
      points: {{source: projector/points, queue_size: 64, policy: block}}
",
        dir.path.join("run.yaml").display(),
        rec.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let mut truth: Vec<(u64, (f32, f32))> = Vec::new();
    for r in topic(&rec, "camera/gaze_truth") {
        for g in GazePoint::decode_list(&r.sample.payload).expect("gaze") {
            truth.push((g.stamp_ns, (g.x_px, g.y_px)));
        }
    }
    let points = topic(&rec, "projector/points");
    assert_eq!(points.len() as u64, frames);
    let mut errs = Vec::new();
    for r in &points {
        for p in GazePoint::decode_list(&r.sample.payload).expect("points") {
            // The file's times went through text with microseconds: match within 0.1 ms.
            let (_, (x, y)) = truth
                .iter()
                .find(|(t, _)| t.abs_diff(p.stamp_ns) < 100_000)
                .unwrap_or_else(|| panic!("no tracker sample at {}", p.stamp_ns));
            errs.push(((p.x_px - x) as f64).hypot((p.y_px - y) as f64));
        }
    }
    errs.sort_by(f64::total_cmp);
    assert!(errs.len() > 40, "only {} points", errs.len());
    let median = errs[errs.len() / 2];
    assert!(median <= 2.0, "median {median:.2} px");
    let log = std::fs::read_to_string(
        dir.path
            .join(".gazeflow/logs/e2e_projector_tsv/projector.log"),
    )
    .unwrap_or_default();
    assert!(log.contains("gaze from"), "{log}");
    assert!(log.contains("rows without gaze"), "{log}");
}
