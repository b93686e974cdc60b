//! `gazeflow gaze register`: one registration of a scene image to a car frame, printed.

use anyhow::{Context, Result};
use gazeflow_projector::calibration::Calibration;
use gazeflow_projector::register::screen_quad;
use gazeflow_projector::Registrar;
use std::path::Path;

fn load(path: &Path, what: &str) -> Result<image::GrayImage> {
    let img = image::open(path)
        .with_context(|| format!("cannot read the {what} image {}", path.display()))?;
    Ok(img.to_luma8())
}

/// Registers `scene` to `car` and prints the map; exit code 1 when it fails.
pub fn register(scene: &Path, car: &Path, json: bool) -> Result<i32> {
    let s = load(scene, "scene")?;
    let c = load(car, "car")?;
    let reg = match Registrar::default().register(&s, &c, None) {
        Ok(r) => r,
        Err(e) => {
            tracing::info!(
                "no registration of {} to {}: {e}",
                scene.display(),
                car.display()
            );
            return Ok(1);
        }
    };
    let h = reg.scene_to_car.normalized();
    let corners = h
        .inverse()
        .and_then(|inv| screen_quad(&inv, c.width() as f64, c.height() as f64));
    if json {
        let cal = Calibration {
            scene_to_car: h.0,
            car_size: Some((c.width(), c.height())),
        };
        let mut v = serde_json::to_value(&cal)?;
        v["quality"] = serde_json::to_value(reg.quality)?;
        v["screen_corners_scene_px"] = serde_json::to_value(corners)?;
        println!("{v}");
        return Ok(0);
    }
    println!(
        "scene {} ({}x{}) -> car {} ({}x{})",
        scene.display(),
        s.width(),
        s.height(),
        car.display(),
        c.width(),
        c.height()
    );
    println!("homography scene -> car (row-major):");
    for r in 0..3 {
        println!(
            "  {:>14.6} {:>14.6} {:>14.6}",
            h.0[3 * r],
            h.0[3 * r + 1],
            h.0[3 * r + 2]
        );
    }
    let q = reg.quality;
    println!(
        "quality: {} inliers of {} matches, RMS error {:.2} px (car pixels)",
        q.inliers, q.matches, q.rms_px
    );
    if let Some(c) = corners {
        println!(
            "car frame corners in the scene (TL, TR, BR, BL): {}",
            c.iter()
                .map(|p| format!("({:.1}, {:.1})", p.0, p.1))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    Ok(0)
}
