//! The fast aggregator against the brute-force reference on random inputs, edge cases included.

use gazeflow_heatmap::{naive_update, to_mono8, Aggregator, HeatmapParams};

/// A small deterministic generator (no dependency needed for test inputs).
struct Lcg(u64);

impl Lcg {
    fn next_f32(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn check(width: usize, height: usize, params: HeatmapParams, frames: &[Vec<(f32, f32)>]) {
    let mut fast = Aggregator::new(width, height, params);
    let mut slow = vec![0.0f32; width * height];
    let mut bytes = vec![0u8; width * height];
    for (t, points) in frames.iter().enumerate() {
        fast.update(points);
        naive_update(&mut slow, width, params, points);
        fast.write_mono8(&mut bytes);
        for (i, (a, b)) in fast.map().iter().zip(&slow).enumerate() {
            // The fast map cuts each Gaussian at 3.6 sigma, where it is below 1/510.
            assert!(
                (a - b).abs() <= 1.0 / 510.0 + 1e-5,
                "frame {t} pixel {i}: {a} vs {b} ({params:?})"
            );
            assert!(
                bytes[i].abs_diff(to_mono8(*b)) <= 1,
                "frame {t} pixel {i}: mono8 {} vs {}",
                bytes[i],
                to_mono8(*b)
            );
        }
    }
}

fn random_frames(rng: &mut Lcg, n: usize, width: usize, height: usize) -> Vec<Vec<(f32, f32)>> {
    (0..n)
        .map(|_| {
            let k = (rng.next_f32() * 17.0) as usize; // 0..=16 points, empty frames included
            (0..k)
                .map(|_| {
                    (
                        rng.next_f32() * (width as f32 + 40.0) - 20.0,
                        rng.next_f32() * (height as f32 + 40.0) - 20.0,
                    )
                })
                .collect()
        })
        .collect()
}

#[test]
fn matches_brute_force_on_random_frames() {
    let mut rng = Lcg(7);
    for (sigma_px, decay) in [(3.0, 0.17), (7.5, 0.5), (12.0, 0.05)] {
        let frames = random_frames(&mut rng, 12, 96, 64);
        check(96, 64, HeatmapParams { sigma_px, decay }, &frames);
    }
}

#[test]
fn r0_never_forgets_and_r1_keeps_only_the_current_frame() {
    let frames = vec![vec![(10.0, 10.0)], vec![], vec![(40.0, 30.0)], vec![]];
    check(
        64,
        48,
        HeatmapParams {
            sigma_px: 4.0,
            decay: 0.0,
        },
        &frames,
    );
    check(
        64,
        48,
        HeatmapParams {
            sigma_px: 4.0,
            decay: 1.0,
        },
        &frames,
    );
    let mut keep = Aggregator::new(
        64,
        48,
        HeatmapParams {
            sigma_px: 4.0,
            decay: 0.0,
        },
    );
    keep.update(&[(10.0, 10.0)]);
    keep.update(&[]);
    assert_eq!(keep.map()[10 * 64 + 10], 1.0, "r = 0: the peak stays");
    let mut only = Aggregator::new(
        64,
        48,
        HeatmapParams {
            sigma_px: 4.0,
            decay: 1.0,
        },
    );
    only.update(&[(10.0, 10.0)]);
    only.update(&[]);
    assert!(
        only.map().iter().all(|v| *v == 0.0),
        "r = 1: an empty frame clears the map"
    );
}

#[test]
fn empty_frames_decay_by_1_minus_r() {
    let mut a = Aggregator::new(
        32,
        32,
        HeatmapParams {
            sigma_px: 3.0,
            decay: 0.17,
        },
    );
    a.update(&[(16.0, 16.0)]);
    a.update(&[]);
    a.update(&[]);
    let peak = a.map()[16 * 32 + 16];
    assert!((peak - 0.83 * 0.83).abs() < 1e-6, "{peak}");
}

#[test]
fn points_on_and_beyond_the_border_are_clipped_not_lost() {
    let frames = vec![
        vec![(0.0, 0.0), (63.0, 47.0), (-3.0, 20.0), (70.0, 70.0)],
        vec![(63.5, -0.5)],
    ];
    check(
        64,
        48,
        HeatmapParams {
            sigma_px: 5.0,
            decay: 0.17,
        },
        &frames,
    );
    let mut a = Aggregator::new(
        64,
        48,
        HeatmapParams {
            sigma_px: 5.0,
            decay: 0.17,
        },
    );
    a.update(&[(0.0, 0.0), (1e9, 1e9), (f32::NAN, 3.0)]);
    assert_eq!(a.map()[0], 1.0);
}

#[test]
fn mono8_rounds_and_never_misreads_bad_values() {
    assert_eq!(to_mono8(0.0), 0);
    assert_eq!(to_mono8(1.0), 255);
    assert_eq!(to_mono8(0.5), 128);
    assert_eq!(to_mono8(1.0 / 510.0 - 1e-6), 0);
    assert_eq!(to_mono8(f32::NAN), 0);
    assert_eq!(to_mono8(7.0), 255);
    assert_eq!(to_mono8(-3.0), 0);
}
