//! The projector's pairing of streams, without images: a fixed map, gaze windows per car frame,
//! points outside the frame, late gaze, and a scene frame that cannot be registered.

use gazeflow_msg::ImageView;
use gazeflow_projector::project::{Mapping, Projector, ProjectorParams, SceneError, SceneGaze};
use gazeflow_projector::Homography;

const W: u32 = 848;
const H: u32 = 480;
const MS: u64 = 1_000_000;

/// Scene pixels to car pixels for a screen at half scale with its corner at (100, 50).
fn half_scale() -> Homography {
    Homography([2.0, 0.0, -200.0, 0.0, 2.0, -100.0, 0.0, 0.0, 1.0])
}

fn frame(p: &mut Projector, seq: u64, t: u64) {
    let px = vec![0u8; (W * H * 3) as usize];
    let view = ImageView::packed(&px, (W as usize, H as usize), 3).expect("view");
    p.car_frame(seq, t, view);
}

fn gaze(t: u64, x: f32, y: f32) -> SceneGaze {
    SceneGaze { stamp_ns: t, x, y }
}

#[test]
fn fixed_map_groups_gaze_by_display_window_and_drops_what_falls_outside() {
    let mut p = Projector::new(ProjectorParams {
        mapping: Mapping::Fixed(half_scale()),
        display_latency_ns: 0,
        max_wait_frames: 3,
    });
    assert!(!p.wants_scenes());
    frame(&mut p, 0, 1000 * MS);
    // Before the first frame: nobody's gaze.
    p.gaze(&[gaze(990 * MS, 300.0, 200.0)]);
    p.gaze(&[gaze(1005 * MS, 300.0, 200.0), gaze(1020 * MS, 20.0, 20.0)]);
    // Frame 0's window is open until frame 1 arrives and gaze has passed its start.
    assert!(p.ready().is_empty());
    frame(&mut p, 1, 1033 * MS);
    assert!(
        p.ready().is_empty(),
        "gaze has not reached the end of frame 0's window"
    );
    p.gaze(&[gaze(1040 * MS, 524.0, 290.0)]);
    let out = p.ready();
    assert_eq!(out.len(), 1);
    let f0 = &out[0];
    assert_eq!((f0.sequence, f0.capture_ns), (0, 1000 * MS));
    // (300, 200) -> (400, 300); (20, 20) -> (-160, -60) is outside.
    assert_eq!(f0.points, vec![gaze(1005 * MS, 400.0, 300.0)]);
    assert_eq!((f0.outside, f0.unregistered), (1, 0));
    // A blink: no samples, but the tracker's clock moves on.
    frame(&mut p, 2, 1066 * MS);
    p.gaze_reached(1070 * MS);
    let out = p.ready();
    assert_eq!(out.len(), 1);
    assert!(out[0].points.is_empty());
    assert_eq!(
        out[0].outside, 1,
        "(524, 290) -> (848, 480) is just outside the 848x480 frame"
    );
    // Gaze that arrives for a frame already handed out is late.
    p.gaze(&[gaze(1050 * MS, 300.0, 200.0)]);
    let rest = p.finish();
    assert_eq!(rest.len(), 1);
    assert!(rest[0].points.is_empty());
    let s = p.stats();
    assert_eq!((s.frames, s.inside, s.outside, s.late), (3, 1, 2, 2));
}

#[test]
fn a_frame_goes_out_after_max_wait_frames_even_without_gaze() {
    let mut p = Projector::new(ProjectorParams {
        mapping: Mapping::Fixed(half_scale()),
        display_latency_ns: 0,
        max_wait_frames: 2,
    });
    for k in 0..3 {
        frame(&mut p, k, k * 33 * MS);
    }
    let out = p.ready();
    assert_eq!(out.iter().map(|f| f.sequence).collect::<Vec<_>>(), vec![0]);
}

#[test]
fn an_unregistrable_scene_gives_a_reason_and_its_gaze_no_points() {
    let mut p = Projector::new(ProjectorParams::default());
    assert!(p.wants_scenes());
    let pixels = vec![128u8; 960 * 540 * 3];
    let blank = ImageView::packed(&pixels, (960, 540), 3).expect("view");
    // No car frame yet.
    assert_eq!(p.scene_frame(5 * MS, blank), Err(SceneError::NoCarFrame));
    frame(&mut p, 0, 10 * MS);
    let e = p
        .scene_frame(20 * MS, blank)
        .expect_err("a flat image has nothing to match");
    assert!(e.to_string().contains("too few keypoints"), "{e}");
    // A scene that is not rgb8 is rejected.
    let mono = ImageView::packed(&pixels, (960, 540), 1).expect("view");
    assert_eq!(
        p.scene_frame(25 * MS, mono),
        Err(SceneError::BadImage(960, 540))
    );
    p.gaze(&[gaze(22 * MS, 480.0, 270.0)]);
    frame(&mut p, 1, 43 * MS);
    let out = p.finish();
    assert_eq!(out.len(), 2);
    assert!(out[0].points.is_empty());
    assert_eq!(out[0].unregistered, 1);
    let s = p.stats();
    assert_eq!(
        (s.scenes, s.registered, s.failed, s.scenes_without_frame),
        (3, 0, 1, 1)
    );
}

#[test]
fn a_stalled_gaze_stream_lets_all_but_the_newest_frame_go() {
    let mut p = Projector::new(ProjectorParams {
        mapping: Mapping::Fixed(half_scale()),
        ..ProjectorParams::default()
    });
    for k in 0..5 {
        frame(&mut p, k, k * 33 * MS);
    }
    assert!(p.ready().is_empty(), "a backlog of 5 frames waits for gaze");
    assert_eq!(p.waiting(), 5);
    let out = p.flush_stalled();
    assert_eq!(out.len(), 4);
    assert_eq!(p.waiting(), 1);
}
