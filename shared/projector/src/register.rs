//! Registration of one scene view to one car frame: where the car frame appears in the eye
//! tracker's scene camera, as the homography from scene pixels to car pixels.
//!
//! With a prior map (the previous frame's, or a calibration), the car frame is warped into the
//! scene view's geometry first, so both images show the screen at the same scale and angle and
//! matching only looks a few pixels around where the prior puts each point. Without one, the car
//! frame is tried at several scales against the whole scene view.

use crate::features::{resize, warp_into_roi, Detector, Features, Rect};
use crate::homography::{ransac, Homography, RansacParams};
use crate::matching::{match_features, MatchParams};
use image::GrayImage;

/// Tuning of the registration; defaults suit an 848x480 car frame on a monitor filling about
/// half of a 960x540 scene view.
#[derive(Debug, Clone)]
pub struct RegisterParams {
    /// Keypoints per image when tracking from a prior.
    pub max_features: usize,
    /// Keypoints of the resized car frame in the first (robust) tracking pass.
    pub coarse_features: usize,
    /// Keypoints in the scene view when searching without a prior.
    pub search_features: usize,
    /// Car-frame scales tried without a prior (scene size of the screen / car size).
    pub search_scales: Vec<f64>,
    /// How far (scene pixels) a match may sit from where the prior puts it.
    pub match_radius_px: f64,
    /// How far (scene pixels) a match may sit from its place when refining a good map.
    pub refine_radius_px: f64,
    /// RANSAC inlier threshold in car pixels.
    pub ransac_threshold_px: f64,
    /// Fewer inliers than this is a failure.
    pub min_inliers: usize,
    /// An inlier RMS error above this (car pixels) is a failure.
    pub max_rms_px: f64,
    /// Descriptor matching.
    pub matching: MatchParams,
}

impl Default for RegisterParams {
    fn default() -> Self {
        Self {
            max_features: 400,
            coarse_features: 250,
            search_features: 1500,
            search_scales: vec![0.35, 0.45, 0.55, 0.68, 0.82, 1.0],
            match_radius_px: 20.0,
            refine_radius_px: 6.0,
            ransac_threshold_px: 3.0,
            min_inliers: 24,
            max_rms_px: 2.0,
            matching: MatchParams::default(),
        }
    }
}

/// How a registration was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Refined from a prior map.
    Tracked,
    /// Searched over scales, then refined.
    Searched,
    /// Taken from a calibration file.
    Fixed,
}

/// How good a registration is.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Quality {
    /// Descriptor matches RANSAC saw.
    pub matches: usize,
    /// Matches consistent with the map.
    pub inliers: usize,
    /// RMS transfer error of the inliers (car pixels).
    pub rms_px: f64,
    /// How it was found.
    pub method: Method,
}

/// A scene-to-car map and its quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Registration {
    /// Scene pixels to car pixels.
    pub scene_to_car: Homography,
    /// How much to trust it.
    pub quality: Quality,
}

/// Why a scene view could not be registered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegisterError {
    /// Too little texture to match.
    #[error("too few keypoints (scene {scene}, car {car})")]
    TooFewFeatures {
        /// Keypoints in the scene view.
        scene: usize,
        /// Keypoints in the car frame.
        car: usize,
    },
    /// Matches do not agree on one plane.
    #[error("{inliers} of {matches} matches agree, need {need}")]
    TooFewInliers {
        /// Inliers found.
        inliers: usize,
        /// Matches tried.
        matches: usize,
        /// Inliers needed.
        need: usize,
    },
    /// The map fits, but loosely.
    #[error("inlier error {rms_px:.2} px above {max:.2} px")]
    HighError {
        /// RMS error found.
        rms_px: f64,
        /// Limit.
        max: f64,
    },
    /// The map folds or flips the screen, or puts it nowhere near the view.
    #[error("implausible map: {0}")]
    Implausible(&'static str),
}

/// A prior's view of the car frame: its inverse, the screen's corners, the region around them.
type Footprint = (Homography, [(f64, f64); 4], Rect);

/// Finds scene-to-car maps; holds the detector so its pattern is built once.
#[derive(Debug, Clone, Default)]
pub struct Registrar {
    detector: Detector,
    /// Tuning.
    pub params: RegisterParams,
}

impl Registrar {
    /// A registrar with the given tuning.
    pub fn new(params: RegisterParams) -> Self {
        Self {
            detector: Detector::default(),
            params,
        }
    }

    /// The map from `scene` to `car`, refined from `prior` when given, searched otherwise.
    pub fn register(
        &self,
        scene: &GrayImage,
        car: &GrayImage,
        prior: Option<&Homography>,
    ) -> Result<Registration, RegisterError> {
        if let Some(prior) = prior {
            return self.track(scene, car, prior).map(|mut r| {
                r.quality.method = Method::Tracked;
                r
            });
        }
        let coarse = self.search(scene, car)?;
        // The coarse map came from a resized car frame: refine at full detail, twice (the
        // second pass starts from a map good to a pixel or so).
        let mut best = self.track(scene, car, &coarse.scene_to_car)?;
        if let Ok(r) = self.track(scene, car, &best.scene_to_car) {
            best = r;
        }
        best.quality.method = Method::Searched;
        Ok(best)
    }

    /// Refines `prior`: warp the car frame into scene geometry and match locally.
    fn track(
        &self,
        scene: &GrayImage,
        car: &GrayImage,
        prior: &Homography,
    ) -> Result<Registration, RegisterError> {
        let (_, _, roi) = self.footprint(scene, car, prior)?;
        let (cw, ch) = (car.width() as f64, car.height() as f64);
        let margin = 3.0;
        let inside = |x: f64, y: f64| {
            prior.apply(x, y).is_some_and(|(u, v)| {
                u > margin && v > margin && u < cw - margin && v < ch - margin
            })
        };
        // One set of scene keypoints serves both passes.
        let fs = self
            .detector
            .detect(scene, roi, self.params.max_features, &inside);
        let coarse = self.match_scaled(&fs, scene, car, prior)?;
        // Matching against the car frame warped by this frame's own map is the more precise
        // (both images then sample the screen alike); it never starts from an older map, so
        // an error cannot feed on itself from frame to frame.
        match self.match_warped(&fs, scene, car, &coarse.scene_to_car) {
            Ok(fine) if fine.quality.inliers * 2 >= coarse.quality.inliers => Ok(fine),
            _ => Ok(coarse),
        }
    }

    /// Refines `prior` by matching against the car frame warped into the view's geometry.
    fn match_warped(
        &self,
        fs: &Features,
        scene: &GrayImage,
        car: &GrayImage,
        prior: &Homography,
    ) -> Result<Registration, RegisterError> {
        let p = &self.params;
        let (to_scene, quad, roi) = self.footprint(scene, car, prior)?;
        let _ = to_scene;
        let (cw, ch) = (car.width() as f64, car.height() as f64);
        let warped = warp_into_roi(car, roi, prior);
        // Keep points a few pixels inside the car frame in both images, so the frame's own edge
        // (black around the warp, the bezel in the view) never makes a keypoint.
        let margin = 4.0 / scale_of(&quad, cw).max(0.05);
        let inside = |x: f64, y: f64| {
            prior.apply(x, y).is_some_and(|(u, v)| {
                u > margin && v > margin && u < cw - margin && v < ch - margin
            })
        };
        let inside_local = |x: f64, y: f64| inside(x + roi.x0 as f64, y + roi.y0 as f64);
        let local = Rect::full(roi.width(), roi.height());
        let mut fw = self
            .detector
            .detect(&warped, local, p.max_features, &inside_local);
        for pt in &mut fw.points {
            *pt = (pt.0 + roi.x0 as f64, pt.1 + roi.y0 as f64);
        }
        let radius = Some(self.params.refine_radius_px);
        let matches = match_features(fs, &fw, radius, &p.matching);
        let src: Vec<(f64, f64)> = matches.iter().map(|&(i, _)| fs.points[i]).collect();
        let dst: Vec<(f64, f64)> = matches
            .iter()
            .filter_map(|&(_, j)| prior.apply(fw.points[j].0, fw.points[j].1))
            .collect();
        self.finish(&src, &dst, fs.len(), fw.len(), cw, ch, scene)
    }

    /// The prior's view of the car frame: its inverse, the screen quad and the region of the
    /// view around it.
    fn footprint(
        &self,
        scene: &GrayImage,
        car: &GrayImage,
        prior: &Homography,
    ) -> Result<Footprint, RegisterError> {
        let to_scene = prior
            .inverse()
            .ok_or(RegisterError::Implausible("prior map is singular"))?;
        let (cw, ch) = (car.width() as f64, car.height() as f64);
        let quad = screen_quad(&to_scene, cw, ch)
            .ok_or(RegisterError::Implausible("car frame maps to infinity"))?;
        let roi = bounding_rect(&quad, scene.width(), scene.height(), 8.0).ok_or(
            RegisterError::Implausible("car frame is outside the scene view"),
        )?;
        Ok((to_scene, quad, roi))
    }

    /// Matches the car frame, resized to the screen's scale, near where `prior` puts it.
    fn match_scaled(
        &self,
        fs: &Features,
        scene: &GrayImage,
        car: &GrayImage,
        prior: &Homography,
    ) -> Result<Registration, RegisterError> {
        let p = &self.params;
        let (to_scene, quad, _) = self.footprint(scene, car, prior)?;
        let (cw, ch) = (car.width() as f64, car.height() as f64);
        // The car frame at the screen's scale in the view (antialiased), its keypoints placed
        // in the view by the prior: matches are only looked for near where the prior says.
        let s = scale_of(&quad, cw).clamp(0.1, 1.0);
        let (w, h) = ((cw * s).round() as u32, (ch * s).round() as u32);
        let small = resize(car, w, h);
        let (sx, sy) = (cw / w as f64, ch / h as f64);
        let margin = 4.0;
        let inside_car = |x: f64, y: f64| {
            let (u, v) = (x * sx, y * sy);
            u > margin && v > margin && u < cw - margin && v < ch - margin
        };
        let fc = self
            .detector
            .detect(&small, Rect::full(w, h), p.coarse_features, &inside_car);
        let car_pts: Vec<(f64, f64)> = fc.points.iter().map(|&(x, y)| (x * sx, y * sy)).collect();
        let placed = Features {
            points: car_pts
                .iter()
                .map(|&(u, v)| to_scene.apply(u, v).unwrap_or((f64::MAX, f64::MAX)))
                .collect(),
            descriptors: fc.descriptors,
        };
        let matches = match_features(fs, &placed, Some(p.match_radius_px), &p.matching);
        let src: Vec<(f64, f64)> = matches.iter().map(|&(i, _)| fs.points[i]).collect();
        let dst: Vec<(f64, f64)> = matches.iter().map(|&(_, j)| car_pts[j]).collect();
        let fw = placed;
        self.finish(&src, &dst, fs.len(), fw.len(), cw, ch, scene)
    }

    /// Coarse map without a prior: the car frame at several scales against the whole view.
    fn search(&self, scene: &GrayImage, car: &GrayImage) -> Result<Registration, RegisterError> {
        let p = &self.params;
        let full = Rect::full(scene.width(), scene.height());
        let fs = self
            .detector
            .detect(scene, full, p.search_features, &|_, _| true);
        let mut best: Option<Registration> = None;
        let mut last_err = RegisterError::TooFewFeatures {
            scene: fs.len(),
            car: 0,
        };
        for &s in &p.search_scales {
            let (w, h) = (
                (car.width() as f64 * s).round() as u32,
                (car.height() as f64 * s).round() as u32,
            );
            if w < 64 || h < 48 {
                continue;
            }
            let small = resize(car, w, h);
            let fc =
                self.detector
                    .detect(&small, Rect::full(w, h), p.search_features / 2, &|_, _| {
                        true
                    });
            let matches = match_features(&fs, &fc, None, &p.matching);
            let src: Vec<(f64, f64)> = matches.iter().map(|&(i, _)| fs.points[i]).collect();
            let sx = car.width() as f64 / w as f64;
            let sy = car.height() as f64 / h as f64;
            let dst: Vec<(f64, f64)> = matches
                .iter()
                .map(|&(_, j)| (fc.points[j].0 * sx, fc.points[j].1 * sy))
                .collect();
            let (cw, ch) = (car.width() as f64, car.height() as f64);
            match self.finish_with(&src, &dst, fs.len(), fc.len(), cw, ch, scene, 2.5 * sx) {
                Ok(r) if best.is_none_or(|b| r.quality.inliers > b.quality.inliers) => {
                    best = Some(r)
                }
                Ok(_) => {}
                Err(e) => last_err = e,
            }
        }
        best.ok_or(last_err)
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        &self,
        src: &[(f64, f64)],
        dst: &[(f64, f64)],
        n_scene: usize,
        n_car: usize,
        cw: f64,
        ch: f64,
        scene: &GrayImage,
    ) -> Result<Registration, RegisterError> {
        let t = self.params.ransac_threshold_px;
        let r = self.finish_with(src, dst, n_scene, n_car, cw, ch, scene, t)?;
        if r.quality.rms_px > self.params.max_rms_px {
            return Err(RegisterError::HighError {
                rms_px: r.quality.rms_px,
                max: self.params.max_rms_px,
            });
        }
        Ok(r)
    }

    #[allow(clippy::too_many_arguments)]
    fn finish_with(
        &self,
        src: &[(f64, f64)],
        dst: &[(f64, f64)],
        n_scene: usize,
        n_car: usize,
        cw: f64,
        ch: f64,
        scene: &GrayImage,
        threshold_px: f64,
    ) -> Result<Registration, RegisterError> {
        let need = self.params.min_inliers;
        if n_scene < need || n_car < need {
            return Err(RegisterError::TooFewFeatures {
                scene: n_scene,
                car: n_car,
            });
        }
        let rp = RansacParams {
            threshold_px,
            ..RansacParams::default()
        };
        let fit = ransac(src, dst, &rp);
        let inliers = fit.as_ref().map_or(0, |f| f.inlier_count);
        let Some(fit) = fit.filter(|_| inliers >= need) else {
            return Err(RegisterError::TooFewInliers {
                inliers,
                matches: src.len(),
                need,
            });
        };
        plausible(&fit.h, cw, ch, scene.width() as f64, scene.height() as f64)?;
        Ok(Registration {
            scene_to_car: fit.h,
            quality: Quality {
                matches: src.len(),
                inliers,
                rms_px: fit.rms_px,
                method: Method::Tracked,
            },
        })
    }
}

/// The car frame's corners in scene pixels (clockwise from top left).
pub fn screen_quad(to_scene: &Homography, cw: f64, ch: f64) -> Option<[(f64, f64); 4]> {
    let c = [(0.0, 0.0), (cw, 0.0), (cw, ch), (0.0, ch)];
    let mut q = [(0.0, 0.0); 4];
    for (o, p) in q.iter_mut().zip(c) {
        *o = to_scene.apply(p.0, p.1)?;
    }
    Some(q)
}

/// Scene width of the screen over car width.
fn scale_of(quad: &[(f64, f64); 4], cw: f64) -> f64 {
    let top = (quad[1].0 - quad[0].0).hypot(quad[1].1 - quad[0].1);
    let bottom = (quad[2].0 - quad[3].0).hypot(quad[2].1 - quad[3].1);
    (top + bottom) / 2.0 / cw
}

fn bounding_rect(q: &[(f64, f64); 4], w: u32, h: u32, pad: f64) -> Option<Rect> {
    let min_x = q.iter().map(|p| p.0).fold(f64::INFINITY, f64::min) - pad;
    let max_x = q.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max) + pad;
    let min_y = q.iter().map(|p| p.1).fold(f64::INFINITY, f64::min) - pad;
    let max_y = q.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max) + pad;
    let clamp = |v: f64, hi: u32| v.clamp(0.0, hi as f64) as u32;
    let r = Rect {
        x0: clamp(min_x, w),
        y0: clamp(min_y, h),
        x1: clamp(max_x.ceil(), w),
        y1: clamp(max_y.ceil(), h),
    };
    (r.width() >= 48 && r.height() >= 32).then_some(r)
}

/// Rejects maps no head pose produces: a folded or mirrored screen, one smaller than 5% or
/// larger than 4x of the view, or a screen mostly outside the view.
fn plausible(h: &Homography, cw: f64, ch: f64, sw: f64, sh: f64) -> Result<(), RegisterError> {
    let inv = h
        .inverse()
        .ok_or(RegisterError::Implausible("singular map"))?;
    let q = screen_quad(&inv, cw, ch).ok_or(RegisterError::Implausible("screen at infinity"))?;
    // Convex and clockwise (in image coordinates, y down): all cross products positive.
    for i in 0..4 {
        let (a, b, c) = (q[i], q[(i + 1) % 4], q[(i + 2) % 4]);
        let cross = (b.0 - a.0) * (c.1 - b.1) - (b.1 - a.1) * (c.0 - b.0);
        if cross <= 0.0 {
            return Err(RegisterError::Implausible("screen folded or mirrored"));
        }
    }
    let area = 0.5
        * (0..4)
            .map(|i| q[i].0 * q[(i + 1) % 4].1 - q[(i + 1) % 4].0 * q[i].1)
            .sum::<f64>()
            .abs();
    let view = sw * sh;
    if area < 0.05 * view || area > 4.0 * view {
        return Err(RegisterError::Implausible("screen size out of range"));
    }
    let cx = q.iter().map(|p| p.0).sum::<f64>() / 4.0;
    let cy = q.iter().map(|p| p.1).sum::<f64>() / 4.0;
    if !(0.0..sw).contains(&cx) || !(0.0..sh).contains(&cy) {
        return Err(RegisterError::Implausible("screen centre outside the view"));
    }
    Ok(())
}
