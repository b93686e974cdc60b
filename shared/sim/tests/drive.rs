//! The simulator as its users rely on it: same seed, same bytes; labels that match the pixels;
//! an expert that stays on the track; eyes that behave like an eye tracker's; a scene view that
//! really shows the car frame where the homography says.

use gazeflow_sim::{scene, Due, Sim, SimConfig};
use glam::Vec2;

fn fnv(hash: &mut u64, bytes: &[u8]) {
    for &b in bytes {
        *hash = (*hash ^ b as u64).wrapping_mul(0x100_0000_01b3);
    }
}

/// Digests of a drive's car frames (with labels and commands) and of everything else it
/// sends (scene views, gaze), over its first `frames` frames.
fn digests(cfg: SimConfig, frames: u64) -> (u64, u64) {
    let mut sim = Sim::new(cfg).expect("valid config");
    let mut frame = vec![0u8; sim.frame_len()];
    let mut view = vec![0u8; sim.scene_len()];
    let (mut car, mut eyes) = (0xcbf2_9ce4_8422_2325, 0xcbf2_9ce4_8422_2325);
    loop {
        match sim.advance() {
            Due::Frame => {
                let t = sim.render_frame(&mut frame);
                fnv(&mut car, &frame);
                fnv(
                    &mut car,
                    format!("{:?}{:?}", t.labels, t.command).as_bytes(),
                );
                if t.index + 1 >= frames {
                    return (car, eyes);
                }
            }
            Due::Scene => {
                sim.render_scene(&mut view);
                fnv(&mut eyes, &view);
            }
            Due::Gaze => fnv(&mut eyes, format!("{:?}", sim.gaze()).as_bytes()),
        }
    }
}

fn digest(seed: u64, frames: u64) -> (u64, u64) {
    digests(
        SimConfig {
            seed,
            ..SimConfig::default()
        },
        frames,
    )
}

#[test]
fn the_same_seed_gives_identical_bytes_and_another_seed_does_not() {
    let a = digest(11, 12);
    assert_eq!(a, digest(11, 12), "two drives with seed 11 differ");
    assert_ne!(a.0, digest(12, 12).0, "seeds 11 and 12 gave the same drive");
}

/// Another driver on the same drive: the same car frames, other eyes; the same gaze seed
/// twice gives the same eyes.
#[test]
fn a_gaze_seed_changes_the_eyes_and_nothing_the_car_sees() {
    let with = |gaze_seed| {
        digests(
            SimConfig {
                seed: 11,
                scene_fps: 0.0,
                gaze_seed,
                ..SimConfig::default()
            },
            40,
        )
    };
    let (own, other) = (with(None), with(Some(1)));
    assert_eq!(own.0, other.0, "the car frames changed with the driver");
    assert_ne!(own.1, other.1, "another gaze seed gave the same gaze");
    assert_eq!(other, with(Some(1)), "the same gaze seed gave other eyes");
    assert_ne!(
        other.1,
        with(Some(2)).1,
        "gaze seeds 1 and 2 gave the same gaze"
    );
}

#[test]
fn every_label_is_the_exact_extent_of_its_obstacles_pixels() {
    let mut sim = Sim::new(SimConfig {
        seed: 3,
        ..SimConfig::default()
    })
    .expect("valid config");
    let (w, h) = (sim.config().width as usize, sim.config().height as usize);
    let mut frame = vec![0u8; sim.frame_len()];
    let mut without = vec![0u8; sim.frame_len()];
    let mut checked = 0;
    while checked < 12 {
        if sim.advance() != Due::Frame {
            continue;
        }
        let truth = sim.render_frame(&mut frame);
        if !truth.index.is_multiple_of(9) {
            continue;
        }
        for label in &truth.labels {
            sim.render_without(&mut without, label.obstacle);
            // Pixels that change when the obstacle is removed are exactly its visible pixels.
            let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
            for y in 0..h {
                for x in 0..w {
                    let i = (y * w + x) * 3;
                    if frame[i..i + 3] != without[i..i + 3] {
                        assert!(
                            x >= label.x0 as usize && x < label.x1 as usize && y >= label.y0 as usize && y < label.y1 as usize,
                            "frame {}: obstacle {} changes pixel ({x},{y}) outside its label {label:?}",
                            truth.index,
                            label.obstacle
                        );
                        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
                    }
                }
            }
            // And the label is tight: each of its edges touches a changed pixel (within one pixel
            // where the obstacle's colour happens to equal what is behind it).
            let tight = |a: usize, b: u32| (a as i64 - b as i64).abs() <= 1;
            assert!(
                tight(x0, label.x0)
                    && tight(y0, label.y0)
                    && tight(x1, label.x1)
                    && tight(y1, label.y1),
                "frame {}: label {label:?} is not tight; pixels span ({x0},{y0})-({x1},{y1})",
                truth.index
            );
            checked += 1;
        }
        assert!(truth.index < 3000, "too few labelled obstacles in view");
    }
}

#[test]
fn the_expert_stays_on_the_track_and_rarely_touches_an_obstacle() {
    for seed in 0..5 {
        let mut sim = Sim::new(SimConfig {
            seed,
            ..SimConfig::default()
        })
        .expect("valid config");
        // A minute of driving, physics only (no rendering).
        while sim.frames_so_far() < 30 * 60 {
            sim.advance();
        }
        let stats = sim.stats();
        assert_eq!(
            stats.off_track_ticks, 0,
            "seed {seed}: left the track: {stats:?}"
        );
        assert!(stats.distance_m > 50.0, "seed {seed}: too slow: {stats:?}");
        assert!(stats.collisions <= 4, "seed {seed}: {stats:?}");
    }
}

#[test]
fn gaze_comes_at_the_tracker_rate_with_blinks_and_glances_away() {
    let mut sim = Sim::new(SimConfig {
        seed: 5,
        ..SimConfig::default()
    })
    .expect("valid config");
    let (w, h) = (sim.config().width as f32, sim.config().height as f32);
    let (mut samples, mut valid, mut inside) = (0, 0, 0);
    let mut last_time = 0;
    let mut frame = vec![0u8; sim.frame_len()];
    while samples < 20 * 60 {
        match sim.advance() {
            Due::Frame => {
                sim.render_frame(&mut frame);
                continue;
            }
            Due::Scene => continue,
            Due::Gaze => {}
        }
        let g = sim.gaze();
        assert!(g.time_ns >= last_time, "gaze time went backwards");
        last_time = g.time_ns;
        samples += 1;
        if let (Some(_), Some(c)) = (g.scene_px, g.car_px) {
            valid += 1;
            if c.x >= 0.0 && c.y >= 0.0 && c.x < w && c.y < h {
                inside += 1;
            }
        }
    }
    // 20 s at 60 Hz took 20 s of simulated time.
    assert!(
        (last_time as f64 * 1e-9 - 20.0).abs() < 0.05,
        "{last_time} ns"
    );
    let valid_share = valid as f64 / samples as f64;
    assert!(
        (0.85..0.995).contains(&valid_share),
        "blinks: {valid_share}"
    );
    let inside_share = inside as f64 / valid as f64;
    assert!(
        (0.8..1.0).contains(&inside_share),
        "on-screen share {inside_share}"
    );
}

#[test]
fn the_scene_view_shows_the_car_frame_where_the_homography_maps_it() {
    let mut sim = Sim::new(SimConfig {
        seed: 2,
        ..SimConfig::default()
    })
    .expect("valid config");
    let (w, h) = (sim.config().width as usize, sim.config().height as usize);
    let sw = sim.config().scene_width as usize;
    let mut frame = vec![0u8; sim.frame_len()];
    let mut view = vec![0u8; sim.scene_len()];
    let mut scenes = 0;
    while scenes < 5 {
        match sim.advance() {
            Due::Frame => {
                sim.render_frame(&mut frame);
            }
            Due::Scene => {
                let truth = sim.render_scene(&mut view);
                assert!(truth.shown_frame.is_some());
                let (mut diff, mut n) = (0u64, 0u64);
                for y in (20..h - 20).step_by(7) {
                    for x in (20..w - 20).step_by(7) {
                        let p = scene::apply(
                            &truth.car_to_scene,
                            Vec2::new(x as f32 + 0.5, y as f32 + 0.5),
                        );
                        let (sx, sy) = (p.x as usize, p.y as usize);
                        if sx >= sw || sy >= sim.config().scene_height as usize {
                            continue;
                        }
                        let c = &frame[(y * w + x) * 3..(y * w + x) * 3 + 3];
                        let s = &view[(sy * sw + sx) * 3..(sy * sw + sx) * 3 + 3];
                        diff += c
                            .iter()
                            .zip(s)
                            .map(|(a, b)| (*a as i64 - *b as i64).unsigned_abs())
                            .sum::<u64>();
                        n += 3;
                    }
                }
                assert!(n > 3000, "monitor mostly out of view");
                let mean = diff as f64 / n as f64;
                assert!(mean < 12.0, "scene {}: mean difference {mean}", truth.index);
                scenes += 1;
            }
            Due::Gaze => {
                sim.gaze();
            }
        }
    }
}

/// A car that steers hard left for 20 s: with the safety driver it is put back every time it
/// leaves the track and keeps making progress; without one it leaves once and stays off.
#[test]
fn the_safety_driver_puts_a_car_that_left_the_track_back_on_it() {
    let drive = |safety_reset: bool| {
        let mut sim = Sim::new(SimConfig {
            seed: 5,
            scene_fps: 0.0,
            safety_reset,
            ..SimConfig::default()
        })
        .expect("valid config");
        sim.steer(gazeflow_sim::Steering::External(
            gazeflow_sim::expert::Command {
                steering_rad: 0.4,
                speed_mps: 2.0,
            },
        ));
        while sim.frames_so_far() < 600 {
            if sim.advance() == Due::Frame {
                let mut frame = vec![0u8; sim.frame_len()];
                sim.render_frame(&mut frame);
            }
        }
        (
            sim.stats(),
            sim.vehicle().lateral.abs(),
            sim.track().half_width,
        )
    };
    let (with, lateral, half) = drive(true);
    let (without, _, _) = drive(false);
    assert!(with.off_track_events >= 2, "{with:?}");
    assert!(
        lateral <= half,
        "the car ended {lateral} m off the centre line"
    );
    assert!(with.max_lateral_m < half + 0.05, "{with:?}");
    assert!(without.off_track_events >= 1, "{without:?}");
    assert!(
        without.max_lateral_m > with.max_lateral_m,
        "{without:?} {with:?}"
    );
}
