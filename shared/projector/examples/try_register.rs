//! Scratch: registration error on a simulated drive.
use gazeflow_projector::features::gray_from_rgb8;
use gazeflow_projector::{Homography, Registrar};
use gazeflow_sim::{Due, Sim, SimConfig};

fn main() {
    let frames: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(90);
    let mut sim = Sim::new(SimConfig::default()).expect("sim");
    let cfg = sim.config().clone();
    let mut car = vec![0u8; sim.frame_len()];
    let mut scene = vec![0u8; sim.scene_len()];
    let reg = Registrar::default();
    let mut prior: Option<Homography> = None;
    let mut car_gray = None;
    let mut errs = Vec::new();
    let mut fails = 0;
    let mut n = 0;
    let mut t_total = 0.0;
    while sim.frames_so_far() < frames {
        match sim.advance() {
            Due::Frame => {
                sim.render_frame(&mut car);
                car_gray = gray_from_rgb8(cfg.width, cfg.height, cfg.width as usize * 3, &car);
            }
            Due::Scene => {
                let truth = sim.render_scene(&mut scene);
                let Some(cg) = &car_gray else { continue };
                let t0 = std::time::Instant::now();
                let sg = gray_from_rgb8(
                    cfg.scene_width,
                    cfg.scene_height,
                    cfg.scene_width as usize * 3,
                    &scene,
                )
                .expect("g");
                let r = reg.register(&sg, cg, prior.as_ref());
                t_total += t0.elapsed().as_secs_f64();
                n += 1;
                let m = truth.car_to_scene;
                let h_true_c2s = Homography([
                    m.x_axis.x as f64,
                    m.y_axis.x as f64,
                    m.z_axis.x as f64,
                    m.x_axis.y as f64,
                    m.y_axis.y as f64,
                    m.z_axis.y as f64,
                    m.x_axis.z as f64,
                    m.y_axis.z as f64,
                    m.z_axis.z as f64,
                ]);
                match r {
                    Ok(r) => {
                        if n % 15 == 1 {
                            // Diagnose: inliers under the truth.
                            let true_s2c = h_true_c2s.inverse().expect("inv");
                            let mut good = 0;
                            let mut tot = 0;
                            let mut ys = Vec::new();
                            let prior_h = prior.unwrap_or(r.scene_to_car);
                            let fs = gazeflow_projector::features::Detector::default();
                            let _ = (&fs, &prior_h);
                            for gx in 0..9 {
                                for gy in 0..5 {
                                    let p = (gx as f64 * 106.0, gy as f64 * 120.0);
                                    let s = h_true_c2s.apply(p.0, p.1).expect("s");
                                    let q = r.scene_to_car.apply(s.0, s.1).expect("q");
                                    let e = (q.0 - p.0).hypot(q.1 - p.1);
                                    if e > 3.0 {
                                        ys.push((gx, gy, e as i32));
                                    } else {
                                        good += 1;
                                    }
                                    tot += 1;
                                }
                            }
                            println!("  good grid {good}/{tot} bad {:?}", ys);
                            let _ = true_s2c;
                        }
                        let mut e_max: f64 = 0.0;
                        for gx in 0..9 {
                            for gy in 0..5 {
                                let p = (gx as f64 * 106.0, gy as f64 * 120.0);
                                let s = h_true_c2s.apply(p.0, p.1).expect("s");
                                let q = r.scene_to_car.apply(s.0, s.1).expect("q");
                                let e = (q.0 - p.0).hypot(q.1 - p.1);
                                errs.push(e);
                                e_max = e_max.max(e);
                            }
                        }
                        if n % 15 == 1 {
                            println!("scene {n}: {:?} max err {e_max:.2}", r.quality);
                        }
                        prior = Some(r.scene_to_car);
                    }
                    Err(e) => {
                        fails += 1;
                        println!("scene {n}: FAIL {e}");
                        prior = None;
                    }
                }
            }
            Due::Gaze => {
                sim.gaze();
            }
        }
    }
    errs.sort_by(f64::total_cmp);
    let q = |f: f64| errs[((errs.len() as f64 * f) as usize).min(errs.len() - 1)];
    println!(
        "n {n} fails {fails} median {:.3} p95 {:.3} max {:.3} ms/reg {:.2}",
        q(0.5),
        q(0.95),
        q(1.0),
        t_total / n as f64 * 1e3
    );
}
