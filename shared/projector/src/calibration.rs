//! Calibration files for the fixed-homography mode: for setups where the screen does not move
//! in the scene camera's view (a head rest, a camera filming the screen), one map serves all
//! frames. `gazeflow gaze register --json` writes exactly this shape, so checking a calibration
//! by hand and using it are one step.

use crate::Homography;
use serde::{Deserialize, Serialize};

/// A saved scene-to-car map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Scene pixels to car pixels, row-major 3x3.
    pub scene_to_car: [f64; 9],
    /// Car frame size the map was made for (checked against the frames).
    #[serde(default)]
    pub car_size: Option<(u32, u32)>,
}

/// Why a calibration file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The file cannot be read.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        error: std::io::Error,
    },
    /// Not a calibration.
    #[error("{path}: {error} (expected JSON like {{\"scene_to_car\": [9 numbers]}})")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        error: serde_json::Error,
    },
    /// The map cannot be used.
    #[error("{path}: the map is singular or not finite")]
    Degenerate {
        /// The file.
        path: String,
    },
}

impl Calibration {
    /// Reads and checks a calibration file.
    pub fn load(path: &str) -> Result<Self, CalibrationError> {
        let text = std::fs::read_to_string(path).map_err(|error| CalibrationError::Io {
            path: path.into(),
            error,
        })?;
        let cal: Calibration =
            serde_json::from_str(&text).map_err(|error| CalibrationError::Format {
                path: path.into(),
                error,
            })?;
        let h = cal.homography();
        if !h.is_finite() || h.inverse().is_none() {
            return Err(CalibrationError::Degenerate { path: path.into() });
        }
        Ok(cal)
    }

    /// The map.
    pub fn homography(&self) -> Homography {
        Homography(self.scene_to_car)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loads_what_it_saves_and_names_bad_files() {
        let dir = std::env::temp_dir().join(format!("gazeflow-cal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let good = dir.join("good.json");
        let cal = Calibration {
            scene_to_car: [1.8, 0.0, -300.0, 0.0, 1.8, -150.0, 0.0, 0.0, 1.0],
            car_size: Some((848, 480)),
        };
        std::fs::write(&good, serde_json::to_string(&cal).expect("json")).expect("write");
        let back = Calibration::load(good.to_str().expect("utf8")).expect("loads");
        assert_eq!(back, cal);
        let bad = dir.join("bad.json");
        std::fs::write(&bad, "{\"scene_to_car\": [1, 2]}").expect("write");
        let e = Calibration::load(bad.to_str().expect("utf8")).expect_err("short");
        assert!(e.to_string().contains("bad.json"), "{e}");
        let zero = dir.join("zero.json");
        std::fs::write(&zero, "{\"scene_to_car\": [0,0,0,0,0,0,0,0,0]}").expect("write");
        assert!(matches!(
            Calibration::load(zero.to_str().expect("utf8")),
            Err(CalibrationError::Degenerate { .. })
        ));
        std::fs::remove_dir_all(&dir).ok();
    }
}
