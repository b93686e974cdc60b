//! `gazeflow export paper`: the paper pipeline's outputs from a recording; the coordinates
//! read back from the CSV are the recording's, bit for bit, and the marks sit on them.

mod common;

use common::*;
use gazeflow_msg::GazePoint;
use gazeflow_record::Recording;
use std::collections::HashMap;
use std::time::Duration;

#[test]
fn export_paper_round_trips_the_gaze_and_marks_the_frames() {
    let dir = TestDir::new("export-paper");
    let drive = sim_drive(&dir, "drive.mcap", "5", "40");
    let out_dir = dir.path.join("paper");
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "export",
                "paper",
                &drive,
                out_dir.to_str().expect("utf8"),
                "--every",
                "10",
            ],
        ),
        Duration::from_secs(120),
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("40 frames of camera/frame"),
        "{}",
        text(&out)
    );

    let rec = Recording::open(std::path::Path::new(&drive)).expect("drive");
    let mut truth: HashMap<u64, Vec<GazePoint>> = HashMap::new();
    for s in rec.samples(|t| t == "camera/gaze_truth").expect("read") {
        let s = s.expect("decode");
        truth
            .entry(s.sample.header.source_sequence)
            .or_default()
            .extend(GazePoint::decode_list(&s.sample.payload).expect("points"));
    }
    let csv = std::fs::read_to_string(out_dir.join("transformed_coords.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("frame,source_sequence,capture_ns,point,stamp_ns,x_px,y_px")
    );
    let mut back: HashMap<u64, Vec<GazePoint>> = HashMap::new();
    let mut frames = std::collections::BTreeSet::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 7, "{line}");
        frames.insert(f[0].parse::<u64>().expect("frame"));
        let seq: u64 = f[1].parse().expect("sequence");
        if f[3].is_empty() {
            continue;
        }
        back.entry(seq).or_default().push(GazePoint {
            stamp_ns: f[4].parse().expect("stamp"),
            x_px: f[5].parse().expect("x"),
            y_px: f[6].parse().expect("y"),
        });
    }
    assert_eq!(frames.len(), 40, "a row for every frame");
    assert!(back.values().map(Vec::len).sum::<usize>() > 40, "{back:?}");
    assert_eq!(
        back,
        truth.into_iter().filter(|(_, v)| !v.is_empty()).collect()
    );

    let pngs: Vec<_> = std::fs::read_dir(out_dir.join("marked_frames"))
        .expect("marked_frames")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(pngs.len(), 4, "frames 0, 10, 20, 30: {pngs:?}");
    // Marks sit on the points: in some exported frame with a point inside it.
    let seqs: Vec<u64> = rec
        .samples(|t| t == "camera/frame")
        .expect("read")
        .map(|s| s.expect("decode").sample.header.source_sequence)
        .collect();
    let mut checked = 0;
    for n in [0usize, 10, 20, 30] {
        let img = image::open(out_dir.join(format!("marked_frames/{n:06}.png")))
            .expect("png")
            .to_rgb8();
        let inside = back.get(&seqs[n]).into_iter().flatten().find(|p| {
            let (x, y) = (p.x_px.round(), p.y_px.round());
            x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height()
        });
        if let Some(p) = inside {
            let px = img.get_pixel(p.x_px.round() as u32, p.y_px.round() as u32);
            assert_eq!(px.0, [255, 0, 255], "frame {n}");
            checked += 1;
        }
    }
    assert!(checked > 0, "no exported frame had a point inside it");

    let bad = run_with_timeout(
        gazeflow(
            &dir.path,
            &["export", "paper", &drive, "x", "--points", "camera/frame"],
        ),
        Duration::from_secs(60),
    );
    assert!(!bad.status.success());
    assert!(
        text(&bad).contains("is not a gaze_points topic"),
        "{}",
        text(&bad)
    );
}
