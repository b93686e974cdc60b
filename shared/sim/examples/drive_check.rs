//! Drives seeds without rendering and prints how the expert did:
//! `cargo run -p gazeflow-sim --example drive_check --release -- SEEDS SECONDS`.

use gazeflow_sim::{Due, Sim, SimConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args.get(1).map_or(Ok(10), |s| s.parse())?;
    let seconds: f64 = args.get(2).map_or(Ok(60.0), |s| s.parse())?;
    for seed in 0..seeds {
        let mut cfg = SimConfig {
            seed,
            ..SimConfig::default()
        };
        if let Some(n) = args.get(3) {
            cfg.obstacles.boxes = n.parse()?;
            cfg.obstacles.cars = n.parse()?;
        }
        let mut sim = Sim::new(cfg)?;
        let mut last = 0;
        while sim.advance() != Due::Frame
            || (sim.stats().distance_m < 1e9 && {
                let c = sim.stats().collisions;
                if c != last {
                    last = c;
                    let v = sim.track();
                    let _ = v;
                    let car = sim.vehicle();
                    let near: Vec<String> = sim
                        .obstacles()
                        .iter()
                        .filter(|o| o.centre.distance(car.pos) < 0.8)
                        .map(|o| {
                            format!(
                                "{:?} s={:.2} lat={:.2} half={:.2},{:.2}",
                                o.class, o.s, o.lateral, o.half.x, o.half.y
                            )
                        })
                        .collect();
                    println!(
                        "seed {seed}: collision car s={:.2} lat={:.2} v={:.2}: {near:?}",
                        car.s, car.lateral, car.speed
                    );
                }
                true
            })
        {
            if sim.stats().off_track_ticks > 0 && sim.stats().off_track_ticks % 50 == 1 {
                let car = sim.vehicle();
                for o in sim
                    .obstacles()
                    .iter()
                    .filter(|o| (o.s - sim.vehicle().s).abs() < 2.5)
                {
                    println!(
                        "   {:?} s={:.2} lat={:.2} half={:.2},{:.2}",
                        o.class, o.s, o.lateral, o.half.x, o.half.y
                    );
                }
                println!(
                    "seed {seed}: off track at s={:.2} lat={:.2} yaw={:.2} v={:.2} kappa={:.2}",
                    car.s,
                    car.lateral,
                    car.yaw,
                    car.speed,
                    sim.track().curvature(car.s)
                );
            }
            if sim.stats().distance_m > seconds * 2.5 {
                break;
            }
        }
        println!(
            "seed {seed}: lap {:.1} m hw {:.2} {:?}",
            sim.track().length(),
            sim.track().half_width,
            sim.stats()
        );
    }
    Ok(())
}
