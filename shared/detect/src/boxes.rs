//! Axis-aligned boxes in pixels, and the overlaps the detector is trained and judged by: IoU
//! (matching, NMS, mAP) and CIoU (Zheng et al. 2020, the box loss).

use serde::{Deserialize, Serialize};

/// A box by its corners, `x0 <= x1`, `y0 <= y1`, in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BBox {
    /// Left.
    pub x0: f32,
    /// Top.
    pub y0: f32,
    /// Right.
    pub x1: f32,
    /// Bottom.
    pub y1: f32,
}

impl BBox {
    /// A box from its centre and size.
    pub fn from_centre(cx: f32, cy: f32, w: f32, h: f32) -> Self {
        Self {
            x0: cx - w / 2.0,
            y0: cy - h / 2.0,
            x1: cx + w / 2.0,
            y1: cy + h / 2.0,
        }
    }

    /// Width (0 for an inverted box).
    pub fn width(&self) -> f32 {
        (self.x1 - self.x0).max(0.0)
    }

    /// Height (0 for an inverted box).
    pub fn height(&self) -> f32 {
        (self.y1 - self.y0).max(0.0)
    }

    /// Area.
    pub fn area(&self) -> f32 {
        self.width() * self.height()
    }

    /// Centre `(x, y)`.
    pub fn centre(&self) -> (f32, f32) {
        ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0)
    }

    /// The box scaled by `s` about the origin (input pixels ↔ frame pixels).
    pub fn scaled(&self, s: f32) -> Self {
        Self {
            x0: self.x0 * s,
            y0: self.y0 * s,
            x1: self.x1 * s,
            y1: self.y1 * s,
        }
    }

    /// The box cut to `0..width` x `0..height`.
    pub fn clipped(&self, width: f32, height: f32) -> Self {
        Self {
            x0: self.x0.clamp(0.0, width),
            y0: self.y0.clamp(0.0, height),
            x1: self.x1.clamp(0.0, width),
            y1: self.y1.clamp(0.0, height),
        }
    }

    fn intersection(&self, o: &BBox) -> f32 {
        let w = (self.x1.min(o.x1) - self.x0.max(o.x0)).max(0.0);
        let h = (self.y1.min(o.y1) - self.y0.max(o.y0)).max(0.0);
        w * h
    }
}

/// Intersection over union (0 when both are empty), COCO's convention (no +1 pixel).
pub fn iou(a: &BBox, b: &BBox) -> f32 {
    let inter = a.intersection(b);
    let union = a.area() + b.area() - inter;
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

/// Complete IoU: IoU minus the squared centre distance over the squared diagonal of the
/// enclosing box, minus `alpha * v` for the aspect ratios (`v = 4/pi^2 (atan(wg/hg) -
/// atan(w/h))^2`, `alpha = v / (1 - IoU + v)`). 1 for identical boxes, down to -1.
pub fn ciou(pred: &BBox, target: &BBox) -> f32 {
    const EPS: f32 = 1e-7;
    let i = iou(pred, target);
    let cw = pred.x1.max(target.x1) - pred.x0.min(target.x0);
    let ch = pred.y1.max(target.y1) - pred.y0.min(target.y0);
    let c2 = cw * cw + ch * ch + EPS;
    let (px, py) = pred.centre();
    let (tx, ty) = target.centre();
    let rho2 = (px - tx).powi(2) + (py - ty).powi(2);
    let atan = |b: &BBox| (b.width() / (b.height() + EPS)).atan();
    let v = 4.0 / std::f32::consts::PI.powi(2) * (atan(target) - atan(pred)).powi(2);
    let alpha = v / (v - i + 1.0 + EPS);
    i - (rho2 / c2 + v * alpha)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(x0: f32, y0: f32, x1: f32, y1: f32) -> BBox {
        BBox { x0, y0, x1, y1 }
    }

    #[test]
    fn iou_by_hand() {
        let a = b(0.0, 0.0, 10.0, 10.0);
        assert_eq!(iou(&a, &a), 1.0);
        // Half overlap: 50 / (100 + 100 - 50).
        assert!((iou(&a, &b(5.0, 0.0, 15.0, 10.0)) - 1.0 / 3.0).abs() < 1e-6);
        assert_eq!(iou(&a, &b(20.0, 20.0, 30.0, 30.0)), 0.0);
        assert_eq!(iou(&b(1.0, 1.0, 1.0, 1.0), &b(1.0, 1.0, 1.0, 1.0)), 0.0);
    }

    #[test]
    fn ciou_by_hand() {
        let a = b(0.0, 0.0, 10.0, 10.0);
        assert!((ciou(&a, &a) - 1.0).abs() < 1e-5);
        // Same shape shifted by 5: IoU 1/3, enclosing 15x10 (c^2 = 325), rho^2 = 25, v = 0.
        let s = b(5.0, 0.0, 15.0, 10.0);
        assert!((ciou(&s, &a) - (1.0 / 3.0 - 25.0 / 325.0)).abs() < 1e-5);
        // Same centre, 20x10 against 10x10: IoU 0.5, rho 0, c^2 = 500,
        // v = 4/pi^2 (atan 1 - atan 2)^2, alpha = v / (0.5 + v).
        let wide = b(-5.0, 0.0, 15.0, 10.0);
        let v = 4.0 / std::f32::consts::PI.powi(2) * (1f32.atan() - 2f32.atan()).powi(2);
        let expected = 0.5 - v * v / (0.5 + v);
        assert!(
            (ciou(&wide, &a) - expected).abs() < 1e-5,
            "{}",
            ciou(&wide, &a)
        );
        // Far apart: negative, above -1.
        let far = ciou(&b(100.0, 100.0, 110.0, 110.0), &a);
        assert!(far < 0.0 && far > -1.0, "{far}");
    }
}
