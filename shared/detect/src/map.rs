//! COCO-style mean average precision, as pycocotools computes it for the "all" area range with
//! at most 100 detections per image and class: for each IoU threshold 0.50, 0.55, .. 0.95,
//! detections are matched greedily by score to the unmatched ground-truth box they overlap
//! most (IoU at least the threshold) in their image; precision is made monotone and read at
//! 101 recall points (0 beyond the highest recall reached). A class's AP averages the
//! thresholds; mAP averages the classes that have ground truth.

use crate::boxes::{iou, BBox};
use crate::decode::Detection;
use serde::{Deserialize, Serialize};

/// The IoU thresholds of mAP@.5:.95.
pub const IOU_THRESHOLDS: [f32; 10] = [0.50, 0.55, 0.60, 0.65, 0.70, 0.75, 0.80, 0.85, 0.90, 0.95];

/// Detections per image and class that count (COCO's `maxDets`).
pub const MAX_DETECTIONS: usize = 100;

/// A ground-truth object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Where.
    pub bbox: BBox,
    /// Class index.
    pub class: usize,
}

/// One evaluated image: its ground truth and the detector's output.
#[derive(Debug, Clone, Default)]
pub struct ImageResult {
    /// Ground truth.
    pub truth: Vec<Truth>,
    /// Detections.
    pub detections: Vec<Detection>,
}

/// Average precision of one class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassAp {
    /// Class index.
    pub class: usize,
    /// Ground-truth objects of the class.
    pub objects: usize,
    /// AP at IoU 0.5.
    pub ap50: f64,
    /// AP averaged over IoU 0.50..0.95.
    pub ap50_95: f64,
}

/// mAP over a data set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeanAp {
    /// mAP@.5 over the classes with ground truth (0 when none has).
    pub map50: f64,
    /// mAP@.5:.95 over the classes with ground truth.
    pub map50_95: f64,
    /// Per class (classes without ground truth are left out).
    pub classes: Vec<ClassAp>,
}

/// Score and whether it matched, per detection of one class, at one threshold.
fn match_image(truth: &[BBox], dets: &[(f32, BBox)], threshold: f32) -> Vec<(f32, bool)> {
    let mut taken = vec![false; truth.len()];
    dets.iter()
        .map(|(score, d)| {
            let mut best = threshold.min(1.0 - 1e-10);
            let mut m = None;
            for (g, t) in truth.iter().enumerate() {
                if taken[g] {
                    continue;
                }
                let o = iou(d, t);
                if o < best {
                    continue;
                }
                best = o;
                m = Some(g);
            }
            if let Some(g) = m {
                taken[g] = true;
            }
            (*score, m.is_some())
        })
        .collect()
}

/// AP from scored matches over all images and the number of ground-truth objects.
fn average_precision(mut matches: Vec<(f32, bool)>, objects: usize) -> f64 {
    if objects == 0 {
        return 0.0;
    }
    // Stable, best score first (pycocotools' mergesort).
    matches.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut tp, mut fp) = (0usize, 0usize);
    let mut recall = Vec::with_capacity(matches.len());
    let mut precision = Vec::with_capacity(matches.len());
    for (_, hit) in &matches {
        if *hit {
            tp += 1;
        } else {
            fp += 1;
        }
        recall.push(tp as f64 / objects as f64);
        precision.push(tp as f64 / (tp + fp) as f64);
    }
    for i in (1..precision.len()).rev() {
        precision[i - 1] = precision[i - 1].max(precision[i]);
    }
    let points = 101;
    let mut sum = 0.0;
    for k in 0..points {
        let r = k as f64 / (points - 1) as f64;
        // The first index whose recall reaches r (searchsorted, side left).
        let i = recall.partition_point(|&x| x < r);
        sum += precision.get(i).copied().unwrap_or(0.0);
    }
    sum / points as f64
}

/// AP of class `class` at IoU `threshold` over `images`, and its ground-truth count.
fn class_ap(images: &[ImageResult], class: usize, threshold: f32) -> (f64, usize) {
    let mut matches = Vec::new();
    let mut objects = 0;
    for img in images {
        let truth: Vec<BBox> = img
            .truth
            .iter()
            .filter(|t| t.class == class)
            .map(|t| t.bbox)
            .collect();
        objects += truth.len();
        let mut dets: Vec<(f32, BBox)> = img
            .detections
            .iter()
            .filter(|d| d.class == class && d.score.is_finite())
            .map(|d| (d.score, d.bbox))
            .collect();
        dets.sort_by(|a, b| b.0.total_cmp(&a.0));
        dets.truncate(MAX_DETECTIONS);
        matches.extend(match_image(&truth, &dets, threshold));
    }
    (average_precision(matches, objects), objects)
}

/// mAP@.5 and mAP@.5:.95 of `images` over classes `0..classes`.
pub fn mean_ap(images: &[ImageResult], classes: usize) -> MeanAp {
    let mut per_class = Vec::new();
    for class in 0..classes {
        let aps: Vec<(f64, usize)> = IOU_THRESHOLDS
            .iter()
            .map(|&t| class_ap(images, class, t))
            .collect();
        let objects = aps[0].1;
        if objects == 0 {
            continue;
        }
        per_class.push(ClassAp {
            class,
            objects,
            ap50: aps[0].0,
            ap50_95: aps.iter().map(|a| a.0).sum::<f64>() / aps.len() as f64,
        });
    }
    let n = per_class.len().max(1) as f64;
    MeanAp {
        map50: per_class.iter().map(|c| c.ap50).sum::<f64>() / n,
        map50_95: per_class.iter().map(|c| c.ap50_95).sum::<f64>() / n,
        classes: per_class,
    }
}
