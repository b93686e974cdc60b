//! Writes a few frames of a drive as PPM files, for looking at the simulator by eye:
//! `cargo run -p gazeflow-sim --example snapshot --release -- SEED SECONDS OUT_DIR`.

use gazeflow_sim::{Due, Sim, SimConfig};
use std::io::Write;

fn write_ppm(path: &str, w: u32, h: u32, rgb: &[u8]) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(f, "P6\n{w} {h}\n255\n")?;
    f.write_all(rgb)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let seed = args.get(1).map_or(Ok(1), |s| s.parse())?;
    let seconds: f64 = args.get(2).map_or(Ok(5.0), |s| s.parse())?;
    let out = args.get(3).cloned().unwrap_or_else(|| ".".into());
    let mut sim = Sim::new(SimConfig {
        seed,
        ..SimConfig::default()
    })?;
    let (w, h) = (sim.config().width, sim.config().height);
    let (sw, sh) = (sim.config().scene_width, sim.config().scene_height);
    let mut frame = vec![0u8; sim.frame_len()];
    let mut scene = vec![0u8; sim.scene_len()];
    let last = (seconds * sim.config().fps) as u64;
    loop {
        match sim.advance() {
            Due::Frame => {
                let truth = sim.render_frame(&mut frame);
                if truth.index.is_multiple_of(30) {
                    write_ppm(&format!("{out}/frame_{:05}.ppm", truth.index), w, h, &frame)?;
                    println!(
                        "frame {} labels {:?} cmd {:?}",
                        truth.index, truth.labels, truth.command
                    );
                }
                if truth.index >= last {
                    break;
                }
            }
            Due::Scene => {
                let truth = sim.render_scene(&mut scene);
                if truth.index.is_multiple_of(30) {
                    write_ppm(
                        &format!("{out}/scene_{:05}.ppm", truth.index),
                        sw,
                        sh,
                        &scene,
                    )?;
                }
            }
            Due::Gaze => {
                let g = sim.gaze();
                if g.index.is_multiple_of(30) {
                    println!("gaze {} scene {:?} car {:?}", g.index, g.scene_px, g.car_px);
                }
            }
        }
    }
    println!("{:?}", sim.stats());
    Ok(())
}
