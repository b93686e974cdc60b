//! The data-set reader on a simulated recording: every frame comes back in order with its own
//! gaze (grouped by lineage), labels and command, and its attention target peaks at its gaze.

mod common;

use common::*;
use gazeflow_heatmap::HeatmapParams;
use gazeflow_msg::GazePoint;
use gazeflow_record::Recording;
use std::collections::HashMap;

#[test]
fn frames_come_with_their_gaze_labels_commands_and_targets() {
    let dir = TestDir::new("dataset");
    let file = dir.path.join("drive.mcap");
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "sim",
                "record",
                file.to_str().expect("utf8"),
                "--frames",
                "45",
                "--no-scene",
                "--seed",
                "6",
            ],
        ),
        std::time::Duration::from_secs(120),
    );
    assert!(out.status.success(), "{}", text(&out));
    // Truth straight from the file: gaze per frame by lineage.
    let rec = Recording::open(&file).expect("open");
    let mut truth: HashMap<u64, Vec<(f32, f32)>> = HashMap::new();
    for r in rec.samples(|t| t == "camera/gaze_truth").expect("read") {
        let r = r.expect("sample");
        let pts = GazePoint::decode_list(&r.sample.payload).expect("gaze");
        truth
            .entry(r.sample.header.source_sequence)
            .or_default()
            .extend(
                pts.iter()
                    .map(|p| (p.x_px, p.y_px))
                    .filter(|&(x, y)| x >= 0.0 && y >= 0.0 && x < 848.0 && y < 480.0),
            );
    }
    let t = gazeflow_dataset::topics(&rec).expect("topics");
    assert_eq!(t.frame, "camera/frame");
    assert_eq!(t.gaze, Some(("camera/gaze_truth".to_string(), false)));
    let mut seen = Vec::new();
    let mut peaks = 0;
    let n = gazeflow_dataset::for_each_frame(&file, HeatmapParams::default(), |s| {
        assert_eq!((s.width, s.height), (848, 480));
        assert_eq!(s.rgb.len(), 848 * 480 * 3);
        assert_eq!(&s.gaze, truth.get(&s.sequence).unwrap_or(&Vec::new()));
        assert!(s.command.is_some(), "frame {} has no command", s.sequence);
        for &(x, y) in &s.gaze {
            assert!(s.attention[y as usize * 848 + x as usize] >= 250);
            peaks += 1;
        }
        seen.push(s.sequence);
    })
    .expect("reads");
    assert_eq!(n, 45);
    assert_eq!(seen, (0..45).collect::<Vec<u64>>(), "in frame order");
    assert!(peaks > 20, "only {peaks} gaze points inside frames");
}
