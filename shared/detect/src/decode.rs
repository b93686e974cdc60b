//! From the heads' raw outputs to detections: the reference's decode (`xy = (2 sigmoid - 0.5 +
//! cell) * stride`, `wh = (2 sigmoid)^2 * anchor`), a score per box (objectness times its best
//! class), class-wise greedy non-maximum suppression, and the letterbox undone so boxes are in
//! frame pixels.

use crate::boxes::{iou, BBox};
use crate::config::{DetectorConfig, Letterbox, ANCHORS_PER_LEVEL, STRIDES};
use burn::tensor::Tensor;

/// One detected object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Where, in input pixels after [`decode`] and frame pixels after [`to_frame`].
    pub bbox: BBox,
    /// Class index.
    pub class: usize,
    /// Objectness times the class probability, 0..1.
    pub score: f32,
}

/// Thresholds of the decode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecodeOptions {
    /// Boxes scoring below this are dropped before NMS.
    pub score_threshold: f32,
    /// NMS drops a box overlapping a better one of its class by more than this IoU.
    pub iou_threshold: f32,
    /// At most this many detections per image, best first.
    pub max_detections: usize,
}

impl DecodeOptions {
    /// For mAP: keep almost everything (the reference's test settings: score 0.001, IoU 0.65).
    pub const EVALUATION: Self = Self {
        score_threshold: 0.001,
        iou_threshold: 0.65,
        max_detections: 100,
    };
    /// For the car: confident boxes only (the reference's detect settings: 0.25, 0.45).
    pub const INFERENCE: Self = Self {
        score_threshold: 0.25,
        iou_threshold: 0.45,
        max_detections: 100,
    };
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// One level's raw output on the host: `[n, 3, h, w, 5 + classes]` values, row-major.
#[derive(Debug, Clone)]
pub struct LevelData {
    /// The values.
    pub values: Vec<f32>,
    /// Their shape.
    pub dims: [usize; 5],
}

impl LevelData {
    /// Copies a level's tensor to the host.
    pub fn from_tensor(t: Tensor<5>) -> Self {
        let dims = t.dims();
        let values = t.into_data().try_to_vec::<f32>().unwrap_or_default();
        Self { values, dims }
    }
}

/// Every box of image `image` scoring at least `threshold`, in input pixels.
fn candidates(
    levels: &[LevelData],
    cfg: &DetectorConfig,
    image: usize,
    threshold: f32,
) -> Vec<Detection> {
    let no = cfg.outputs_per_anchor();
    let mut out = Vec::new();
    for (l, level) in levels.iter().enumerate() {
        let [_, na, h, w, n_out] = level.dims;
        if na != ANCHORS_PER_LEVEL || n_out != no || l >= STRIDES.len() {
            continue;
        }
        let stride = STRIDES[l] as f32;
        for a in 0..na {
            let [aw, ah] = cfg.anchors[l][a];
            for y in 0..h {
                for x in 0..w {
                    let at = (((image * na + a) * h + y) * w + x) * no;
                    let Some(v) = level.values.get(at..at + no) else {
                        continue;
                    };
                    let obj = sigmoid(v[4]);
                    if obj < threshold {
                        continue;
                    }
                    let (class, p) = v[5..].iter().map(|&c| sigmoid(c)).enumerate().fold(
                        (0, 0.0f32),
                        |best, (k, p)| if p > best.1 { (k, p) } else { best },
                    );
                    let score = obj * p;
                    if score < threshold {
                        continue;
                    }
                    let cx = (sigmoid(v[0]) * 2.0 - 0.5 + x as f32) * stride;
                    let cy = (sigmoid(v[1]) * 2.0 - 0.5 + y as f32) * stride;
                    let bw = (sigmoid(v[2]) * 2.0).powi(2) * aw;
                    let bh = (sigmoid(v[3]) * 2.0).powi(2) * ah;
                    out.push(Detection {
                        bbox: BBox::from_centre(cx, cy, bw, bh),
                        class,
                        score,
                    });
                }
            }
        }
    }
    out
}

/// Greedy non-maximum suppression within each class: best score first, a box is dropped when
/// it overlaps a kept box of its class by more than `iou_threshold`. At most `max` survive.
pub fn nms(mut dets: Vec<Detection>, iou_threshold: f32, max: usize) -> Vec<Detection> {
    dets.retain(|d| d.score.is_finite());
    dets.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut kept: Vec<Detection> = Vec::new();
    for d in dets {
        if kept.len() >= max {
            break;
        }
        let overlaps = kept
            .iter()
            .any(|k| k.class == d.class && iou(&k.bbox, &d.bbox) > iou_threshold);
        if !overlaps {
            kept.push(d);
        }
    }
    kept
}

/// Detections per image of a batch, in input pixels.
pub fn decode(
    levels: &[LevelData],
    cfg: &DetectorConfig,
    opts: DecodeOptions,
) -> Vec<Vec<Detection>> {
    let images = levels.first().map_or(0, |l| l.dims[0]);
    (0..images)
        .map(|i| {
            let c = candidates(levels, cfg, i, opts.score_threshold);
            nms(c, opts.iou_threshold, opts.max_detections)
        })
        .collect()
}

/// Detections in input pixels → frame pixels (`frame` = `[width, height]`), clipped to the
/// frame; boxes that lie wholly in the padding vanish.
pub fn to_frame(dets: Vec<Detection>, letterbox: Letterbox, frame: [usize; 2]) -> Vec<Detection> {
    let inv = 1.0 / letterbox.scale;
    dets.into_iter()
        .map(|d| Detection {
            bbox: d.bbox.scaled(inv).clipped(frame[0] as f32, frame[1] as f32),
            ..d
        })
        .filter(|d| d.bbox.area() > 0.0)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det(x0: f32, class: usize, score: f32) -> Detection {
        Detection {
            bbox: BBox {
                x0,
                y0: 0.0,
                x1: x0 + 10.0,
                y1: 10.0,
            },
            class,
            score,
        }
    }

    #[test]
    fn nms_keeps_the_best_of_each_overlapping_group_per_class() {
        let dets = vec![
            det(0.0, 0, 0.5),
            det(1.0, 0, 0.9), // overlaps the first by 9/11: wins
            det(1.0, 1, 0.4), // another class: kept
            det(50.0, 0, 0.3),
            det(2.0, 0, f32::NAN),
        ];
        let kept = nms(dets, 0.5, 10);
        let got: Vec<(f32, usize)> = kept.iter().map(|d| (d.bbox.x0, d.class)).collect();
        assert_eq!(got, vec![(1.0, 0), (1.0, 1), (50.0, 0)]);
        assert_eq!(
            nms(vec![det(0.0, 0, 0.5), det(50.0, 0, 0.4)], 0.5, 1).len(),
            1
        );
    }

    #[test]
    fn a_hand_made_cell_decodes_to_its_box() {
        let cfg = DetectorConfig::small(3, 2);
        // One image, level 0 (stride 8), 2x2 cells; anchor 1 of cell (x 1, y 0) fires.
        let no = cfg.outputs_per_anchor();
        let dims = [1, 3, 2, 2, no];
        let mut values = vec![-20.0f32; dims.iter().product()];
        let (anchor, y, x) = (1, 0, 1);
        let at = ((anchor * 2 + y) * 2 + x) * no;
        // sigmoid(0) = 0.5: xy offset 0.5 -> centre of the cell; wh factor 1 -> the anchor.
        values[at..at + 4].copy_from_slice(&[0.0, 0.0, 0.0, 0.0]);
        values[at + 4] = 10.0; // objectness ~1
        values[at + 6] = 10.0; // class 1
        let levels = vec![LevelData { values, dims }];
        let out = decode(&levels, &cfg, DecodeOptions::INFERENCE);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].len(), 1, "{:?}", out[0]);
        let d = out[0][0];
        assert_eq!(d.class, 1);
        let [aw, ah] = cfg.anchors[0][1];
        let (cx, cy) = d.bbox.centre();
        assert!(
            (cx - 12.0).abs() < 1e-4 && (cy - 4.0).abs() < 1e-4,
            "{cx} {cy}"
        );
        assert!((d.bbox.width() - aw).abs() < 1e-3 && (d.bbox.height() - ah).abs() < 1e-3);
        // Back to an 848x480 frame through the small preset's letterbox.
        let lb = Letterbox::fit([848, 480], cfg.input);
        let f = to_frame(out[0].clone(), lb, [848, 480]);
        assert!((f[0].bbox.centre().0 - 12.0 / lb.scale).abs() < 1e-3);
    }
}
