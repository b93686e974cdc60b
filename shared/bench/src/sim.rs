//! Simulator speed on one core: the car camera render, the glasses' scene view, and a whole
//! drive with every stream, so it is plain whether the simulator can ever limit a graph.

use super::percentile;
use anyhow::Result;
use gazeflow_sim::{Due, Sim, SimConfig};
use serde::Serialize;
use std::time::Instant;

#[derive(Serialize)]
struct Case {
    case: &'static str,
    width: u32,
    height: u32,
    frames: usize,
    fps: f64,
    ms_per_frame: f64,
    p99_ms: f64,
}

fn summarize(case: &'static str, width: u32, height: u32, mut ms: Vec<f64>) -> Case {
    let frames = ms.len();
    let mean = ms.iter().sum::<f64>() / frames.max(1) as f64;
    ms.sort_by(f64::total_cmp);
    Case {
        case,
        width,
        height,
        frames,
        fps: 1e3 / mean.max(1e-9),
        ms_per_frame: mean,
        p99_ms: percentile(&ms, 0.99),
    }
}

/// Entry point of `gazeflow bench sim`.
pub fn main(json: bool, frames: usize, seed: u64) -> Result<i32> {
    let cfg = SimConfig {
        seed,
        ..SimConfig::default()
    };
    let mut sim = Sim::new(cfg.clone())?;
    let mut frame = vec![0u8; sim.frame_len()];
    let mut scene = vec![0u8; sim.scene_len()];
    let (mut car_ms, mut scene_ms, mut drive_ms) = (Vec::new(), Vec::new(), Vec::new());
    let mut frame_start = Instant::now();
    while car_ms.len() < frames {
        match sim.advance() {
            Due::Frame => {
                if sim.config().fps > 0.0 && !car_ms.is_empty() {
                    drive_ms.push(frame_start.elapsed().as_secs_f64() * 1e3);
                }
                frame_start = Instant::now();
                let t = Instant::now();
                sim.render_frame(&mut frame);
                car_ms.push(t.elapsed().as_secs_f64() * 1e3);
            }
            Due::Scene => {
                let t = Instant::now();
                sim.render_scene(&mut scene);
                scene_ms.push(t.elapsed().as_secs_f64() * 1e3);
            }
            Due::Gaze => {
                sim.gaze();
            }
        }
    }
    let cases = [
        summarize("car_camera", cfg.width, cfg.height, car_ms),
        summarize("scene_view", cfg.scene_width, cfg.scene_height, scene_ms),
        summarize("drive_all_streams", cfg.width, cfg.height, drive_ms),
    ];
    if json {
        for c in &cases {
            println!("{}", serde_json::to_string(c)?);
        }
    } else {
        println!(
            "simulator, seed {seed}, one core; drive_all_streams = car frame + scene frame + {} gaze samples + physics per car frame",
            cfg.gaze_hz / cfg.fps
        );
        println!(
            "{:<18} {:>9} {:>7} {:>9} {:>13} {:>9}",
            "case", "size", "frames", "fps", "ms_per_frame", "p99_ms"
        );
        for c in &cases {
            println!(
                "{:<18} {:>9} {:>7} {:>9.1} {:>13.3} {:>9.3}",
                c.case,
                format!("{}x{}", c.width, c.height),
                c.frames,
                c.fps,
                c.ms_per_frame,
                c.p99_ms
            );
        }
    }
    Ok(0)
}
