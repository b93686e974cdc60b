//! How well an attention model's maps match the driver's recorded gaze, per recording: the
//! map predicted from each frame (brightened or darkened by a factor, the paper's
//! perturbation) against the heatmap aggregator's map of the recorded gaze (CC), at the gaze's
//! fixations (NSS), and against the map of the same frame as recorded (CC to the unperturbed
//! map: 1 means the map did not move). `gazeflow eval attention` and the brightness
//! experiment both score through here.

use anyhow::{Context, Result};
use gazeflow_heatmap::HeatmapParams;
use gazeflow_learn::attention_maps::{MapCache, MapPredictor};
use gazeflow_learn::detection::scale_brightness;
use std::path::Path;

/// Sums of one drive at one brightness.
#[derive(Debug, Default, Clone, Copy)]
pub struct Sums {
    /// CC with the recorded gaze's map, summed over frames.
    pub cc: f64,
    /// NSS at the recorded fixations, summed over frames that have fixations.
    pub nss: f64,
    /// Frames with fixations.
    pub nss_frames: usize,
    /// CC with the map of the same frame as recorded, summed.
    pub moved: f64,
    /// Frames scored.
    pub frames: usize,
}

impl Sums {
    /// Mean CC over the frames, if any.
    pub fn cc_mean(&self) -> Option<f64> {
        (self.frames > 0).then(|| self.cc / self.frames as f64)
    }

    /// Mean NSS over the frames with fixations, if any.
    pub fn nss_mean(&self) -> Option<f64> {
        (self.nss_frames > 0).then(|| self.nss / self.nss_frames as f64)
    }

    /// Mean CC with the unperturbed frame's map, if any.
    pub fn moved_mean(&self) -> Option<f64> {
        (self.frames > 0).then(|| self.moved / self.frames as f64)
    }
}

pub(crate) fn as_f32(map: &[u8]) -> Vec<f32> {
    map.iter().map(|&v| f32::from(v)).collect()
}

/// The frame's gaze samples as pixels (NSS's fixations), those off the frame's top-left left out.
pub(crate) fn fixations(f: &gazeflow_dataset::FrameSample) -> Vec<(usize, usize)> {
    f.gaze
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite() && *x >= 0.0 && *y >= 0.0)
        .map(|&(x, y)| (x as usize, y as usize))
        .collect()
}

/// Adds one frame's scores at every brightness to `sums`.
fn score_frame(
    f: &gazeflow_dataset::FrameSample,
    (clean, factors): (&[u8], &[f32]),
    predictor: &MapPredictor,
    sums: &mut [Sums],
) -> Result<()> {
    let target = as_f32(&f.attention);
    let clean = as_f32(clean);
    let fixations = fixations(f);
    for (b, s) in factors.iter().zip(sums.iter_mut()) {
        let map = if *b == 1.0 {
            clean.clone()
        } else {
            let mut rgb = f.rgb.clone();
            scale_brightness(&mut rgb, *b);
            as_f32(&predictor.predict(&rgb, f.width, f.height)?)
        };
        s.cc += gazeflow_saliency::cc(&map, &target);
        s.moved += gazeflow_saliency::cc(&map, &clean);
        if let Some(n) = gazeflow_saliency::nss(&map, f.width, &fixations) {
            s.nss += n;
            s.nss_frames += 1;
        }
        s.frames += 1;
    }
    Ok(())
}

/// One drive's sums per brightness factor in `factors` (one frame in `every` that has a
/// recorded map), the unperturbed maps cached beside the recording.
pub fn score_drive(
    path: &Path,
    every: usize,
    predictor: &MapPredictor,
    factors: &[f32],
) -> Result<Vec<Sums>> {
    let mut sums = vec![Sums::default(); factors.len()];
    let mut cache = MapCache::open(path, predictor.hash());
    let mut failure = None;
    let mut index = 0usize;
    gazeflow_dataset::read_frames(path, Some(HeatmapParams::default()), |f| {
        let keep = index.is_multiple_of(every) && failure.is_none() && !f.attention.is_empty();
        index += 1;
        if !keep {
            return;
        }
        let size = [f.width, f.height];
        let done = cache
            .get_or_predict(predictor, f.sequence, f.capture_ns, &f.rgb, size)
            .map(<[u8]>::to_vec)
            .map_err(anyhow::Error::from)
            .and_then(|clean| score_frame(&f, (&clean, factors), predictor, &mut sums));
        if let Err(e) = done {
            failure = Some(e);
        }
    })
    .with_context(|| format!("cannot read {}", path.display()))?;
    if let Some(e) = failure {
        return Err(e);
    }
    cache.save()?;
    Ok(sums)
}

/// `gazeflow eval attention`: each recording's mean CC and NSS per brightness factor, then
/// their mean over the recordings with a 95 % t interval.
pub fn main(args: &crate::cli::EvalAttentionArgs) -> Result<i32> {
    anyhow::ensure!(args.every > 0, "--every must be at least 1");
    anyhow::ensure!(
        !args.brightness.is_empty() && args.brightness.iter().all(|b| b.is_finite() && *b > 0.0),
        "--brightness needs positive factors"
    );
    let device = gazeflow_nn::backend::device(args.backend.name())?;
    let predictor = MapPredictor::load(&args.model, &device)?;
    let mut rows = Vec::new();
    for path in &args.data {
        let sums = score_drive(path, args.every, &predictor, &args.brightness)?;
        anyhow::ensure!(
            sums.first().is_some_and(|s| s.frames > 0),
            "{}: no frame with a recorded gaze map",
            path.display()
        );
        rows.push((path.display().to_string(), sums));
    }
    let summary = |i: usize, f: &dyn Fn(&Sums) -> Option<f64>| {
        let v: Vec<f64> = rows.iter().filter_map(|(_, s)| f(&s[i])).collect();
        gazeflow_stats::Summary::of(&v)
    };
    for (i, &b) in args.brightness.iter().enumerate() {
        let (cc, nss) = (summary(i, &Sums::cc_mean), summary(i, &Sums::nss_mean));
        if args.json {
            for (name, s) in &rows {
                let line = serde_json::json!({"recording": name, "brightness": b,
                    "frames": s[i].frames, "cc": s[i].cc_mean(), "nss": s[i].nss_mean(),
                    "cc_to_unperturbed": s[i].moved_mean()});
                println!("{line}");
            }
            let line =
                serde_json::json!({"recording": "all", "brightness": b, "cc": cc, "nss": nss});
            println!("{line}");
            continue;
        }
        println!("{} at brightness {b}", predictor.path().display());
        println!(
            "{:<40} {:>7} {:>7} {:>7}",
            "recording", "frames", "CC", "NSS"
        );
        for (name, s) in &rows {
            let f = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.3}"));
            let s = &s[i];
            println!(
                "{name:<40} {:>7} {:>7} {:>7}",
                s.frames,
                f(s.cc_mean()),
                f(s.nss_mean())
            );
        }
        let show = |s: Option<gazeflow_stats::Summary>| {
            s.map_or("-".into(), |s| match s.ci95 {
                Some([lo, hi]) => format!("{:.3} [{lo:.3}, {hi:.3}]", s.mean),
                None => format!("{:.3}", s.mean),
            })
        };
        println!(
            "over {} recordings, mean [95 % t]: CC {}, NSS {}",
            rows.len(),
            show(cc),
            show(nss)
        );
    }
    Ok(0)
}
