//! mAP on hand-computed cases.

use gazeflow_detect::boxes::BBox;
use gazeflow_detect::decode::Detection;
use gazeflow_detect::map::{mean_ap, ImageResult, Truth};

fn b(x0: f32, y0: f32, w: f32, h: f32) -> BBox {
    BBox {
        x0,
        y0,
        x1: x0 + w,
        y1: y0 + h,
    }
}

fn truth(bbox: BBox, class: usize) -> Truth {
    Truth { bbox, class }
}

fn det(bbox: BBox, class: usize, score: f32) -> Detection {
    Detection { bbox, class, score }
}

#[test]
fn a_perfect_detector_scores_one() {
    let boxes = [b(0.0, 0.0, 10.0, 10.0), b(50.0, 50.0, 20.0, 30.0)];
    let images = vec![ImageResult {
        truth: vec![truth(boxes[0], 0), truth(boxes[1], 1)],
        detections: vec![det(boxes[0], 0, 0.9), det(boxes[1], 1, 0.8)],
    }];
    let m = mean_ap(&images, 2);
    assert_eq!((m.map50, m.map50_95), (1.0, 1.0));
    assert_eq!(m.classes.len(), 2);
}

#[test]
fn a_shifted_box_counts_at_the_thresholds_its_iou_passes() {
    // A 10x10 box shifted by 1 pixel: IoU 90/110 = 0.818, a hit at 0.50..0.80 (7 of the 10
    // thresholds) and a miss above, so AP@.5 = 1 and AP@.5:.95 = 0.7.
    let images = vec![ImageResult {
        truth: vec![truth(b(0.0, 0.0, 10.0, 10.0), 0)],
        detections: vec![det(b(1.0, 0.0, 10.0, 10.0), 0, 0.9)],
    }];
    let m = mean_ap(&images, 1);
    assert_eq!(m.map50, 1.0);
    assert!((m.map50_95 - 0.7).abs() < 1e-9, "{}", m.map50_95);
}

#[test]
fn a_missed_class_scores_zero_and_a_class_without_truth_is_left_out() {
    let images = vec![ImageResult {
        truth: vec![
            truth(b(0.0, 0.0, 10.0, 10.0), 0),
            truth(b(30.0, 0.0, 10.0, 10.0), 1),
        ],
        detections: vec![
            det(b(0.0, 0.0, 10.0, 10.0), 0, 0.9),
            det(b(80.0, 80.0, 5.0, 5.0), 2, 0.9),
        ],
    }];
    let m = mean_ap(&images, 3);
    let per: Vec<(usize, f64)> = m.classes.iter().map(|c| (c.class, c.ap50)).collect();
    assert_eq!(per, vec![(0, 1.0), (1, 0.0)], "class 2 has no ground truth");
    assert_eq!(m.map50, 0.5);
}

#[test]
fn a_false_positive_ranked_first_lowers_precision_by_the_101_point_rule() {
    // Two objects in two images; detections by score: FP, TP, TP. Precision after each:
    // 0, 1/2, 2/3; recall 0, 1/2, 1. Monotone precision: 2/3 at every recall point, so
    // AP = 2/3 (101 points, all reached).
    let gt = b(0.0, 0.0, 10.0, 10.0);
    let images = vec![
        ImageResult {
            truth: vec![truth(gt, 0)],
            detections: vec![det(gt, 0, 0.8), det(b(50.0, 50.0, 10.0, 10.0), 0, 0.95)],
        },
        ImageResult {
            truth: vec![truth(gt, 0)],
            detections: vec![det(gt, 0, 0.7)],
        },
    ];
    let m = mean_ap(&images, 1);
    assert!((m.map50 - 2.0 / 3.0).abs() < 1e-9, "{}", m.map50);
}

#[test]
fn half_the_objects_found_gives_half_the_recall_points() {
    // One of two objects found, no false positive: precision 1 up to recall 0.5, then 0:
    // 51 of the 101 recall points (0.00..0.50) read precision 1.
    let gt = b(0.0, 0.0, 10.0, 10.0);
    let images = vec![ImageResult {
        truth: vec![truth(gt, 0), truth(b(40.0, 0.0, 10.0, 10.0), 0)],
        detections: vec![det(gt, 0, 0.9)],
    }];
    let m = mean_ap(&images, 1);
    assert!((m.map50 - 51.0 / 101.0).abs() < 1e-9, "{}", m.map50);
}

#[test]
fn a_duplicate_detection_is_a_false_positive() {
    // Two detections of one object: the lower-scored one finds it taken and is a false
    // positive. Ranked after the true positive it cannot lower AP (precision 1 at recall 1);
    // with a second object it would count: see the next case.
    let gt = b(0.0, 0.0, 10.0, 10.0);
    let images = vec![ImageResult {
        truth: vec![truth(gt, 0)],
        detections: vec![det(gt, 0, 0.9), det(b(0.5, 0.0, 10.0, 10.0), 0, 0.8)],
    }];
    assert_eq!(mean_ap(&images, 1).map50, 1.0);
}

#[test]
fn a_duplicate_ranked_before_the_second_object_costs_precision() {
    // Objects A and B; detections by score: A (TP), A again (FP), B (TP). Precision 1, 1/2,
    // 2/3; recall 1/2, 1/2, 1. Monotone: 1 up to recall 0.5 (51 points), 2/3 above (50).
    let (a, bb) = (b(0.0, 0.0, 10.0, 10.0), b(40.0, 0.0, 10.0, 10.0));
    let images = vec![ImageResult {
        truth: vec![truth(a, 0), truth(bb, 0)],
        detections: vec![det(a, 0, 0.9), det(a, 0, 0.8), det(bb, 0, 0.7)],
    }];
    let expected = (51.0 + 50.0 * 2.0 / 3.0) / 101.0;
    let got = mean_ap(&images, 1).map50;
    assert!((got - expected).abs() < 1e-9, "{got} vs {expected}");
}
