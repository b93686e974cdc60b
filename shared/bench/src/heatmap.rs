//! Attention-map aggregation speed: the support-only, separable implementation of
//! `gazeflow-heatmap` against the naive full-frame version, per 848x480 frame with 16 points.

use super::percentile;
use anyhow::Result;
use gazeflow_heatmap::{naive_update, Aggregator, HeatmapParams};
use serde::Serialize;
use std::time::Instant;

const WIDTH: usize = 848;
const HEIGHT: usize = 480;
const POINTS: usize = 16;

#[derive(Serialize)]
struct Case {
    implementation: &'static str,
    width: usize,
    height: usize,
    points: usize,
    frames: usize,
    ms_per_frame: f64,
    p99_ms: f64,
}

fn points(frame: usize) -> Vec<(f32, f32)> {
    (0..POINTS)
        .map(|i| {
            let k = (frame * POINTS + i) as f32;
            ((k * 97.31) % WIDTH as f32, (k * 53.17) % HEIGHT as f32)
        })
        .collect()
}

fn summarize(implementation: &'static str, mut ms: Vec<f64>) -> Case {
    let frames = ms.len();
    let mean = ms.iter().sum::<f64>() / frames.max(1) as f64;
    ms.sort_by(f64::total_cmp);
    Case {
        implementation,
        width: WIDTH,
        height: HEIGHT,
        points: POINTS,
        frames,
        ms_per_frame: mean,
        p99_ms: percentile(&ms, 0.99),
    }
}

/// Entry point of `gazeflow bench heatmap`.
pub fn main(json: bool, frames: usize) -> Result<i32> {
    let params = HeatmapParams::default();
    let mut agg = Aggregator::new(WIDTH, HEIGHT, params);
    let mut mono8 = vec![0u8; WIDTH * HEIGHT];
    let mut fast = Vec::with_capacity(frames);
    for f in 0..frames {
        let pts = points(f);
        let t = Instant::now();
        agg.update(&pts);
        agg.write_mono8(&mut mono8);
        fast.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let mut map = vec![0.0f32; WIDTH * HEIGHT];
    let naive_frames = (frames / 10).max(3);
    let mut slow = Vec::with_capacity(naive_frames);
    for f in 0..naive_frames {
        let pts = points(f);
        let t = Instant::now();
        naive_update(&mut map, WIDTH, params, &pts);
        for (o, v) in mono8.iter_mut().zip(&map) {
            *o = gazeflow_heatmap::to_mono8(*v);
        }
        slow.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let cases = [
        summarize("gazeflow-heatmap", fast),
        summarize("naive", slow),
    ];
    if json {
        for c in &cases {
            println!("{}", serde_json::to_string(c)?);
        }
    } else {
        println!("attention map {WIDTH}x{HEIGHT}, {POINTS} focus points per frame, sigma {} px, r {} (update + mono8)", params.sigma_px, params.decay);
        println!(
            "{:<18} {:>7} {:>13} {:>9}",
            "implementation", "frames", "ms_per_frame", "p99_ms"
        );
        for c in &cases {
            println!(
                "{:<18} {:>7} {:>13.3} {:>9.3}",
                c.implementation, c.frames, c.ms_per_frame, c.p99_ms
            );
        }
    }
    Ok(0)
}
