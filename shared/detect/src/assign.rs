//! Which predictions learn which object (the reference's simple assignment, YOLOv5's
//! `build_targets`, not the OTA one): at each level, an object goes to every anchor whose
//! width and height ratios to it are both below 4 (either way), in its own grid cell and in
//! the two neighbouring cells nearest its centre (left or right, above or below), whose
//! offsets `2 sigmoid - 0.5` can still reach it.

use crate::boxes::BBox;
use crate::config::{DetectorConfig, ANCHORS_PER_LEVEL, STRIDES};

/// The largest width or height ratio between an object and an anchor that still matches.
pub const ANCHOR_RATIO: f32 = 4.0;

/// An object to learn: its image in the batch, class and box in input pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Index in the batch.
    pub image: usize,
    /// Class index.
    pub class: usize,
    /// Box in input pixels.
    pub bbox: BBox,
}

/// One prediction that learns one object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assigned {
    /// Index in the batch.
    pub image: usize,
    /// Anchor of the level (0..3).
    pub anchor: usize,
    /// Grid row.
    pub gy: usize,
    /// Grid column.
    pub gx: usize,
    /// The object's class.
    pub class: usize,
    /// The object in grid units relative to the cell: centre offset `(x, y)` (in -0.5..1.5)
    /// and size `(w, h)`.
    pub target: [f32; 4],
}

/// The assignments of `level` (grid `[h, w]`).
pub fn assign(
    targets: &[Target],
    cfg: &DetectorConfig,
    level: usize,
    grid: [usize; 2],
) -> Vec<Assigned> {
    let stride = STRIDES[level] as f32;
    let [h, w] = grid;
    let mut out = Vec::new();
    for t in targets {
        let (cx, cy) = t.bbox.centre();
        let (gx, gy) = (cx / stride, cy / stride);
        let (gw, gh) = (t.bbox.width() / stride, t.bbox.height() / stride);
        if !(gw > 0.0 && gh > 0.0 && gx.is_finite() && gy.is_finite()) {
            continue;
        }
        // Own cell, and the neighbours the centre is nearest to (not beyond the grid's edge).
        let (fx, fy) = (gx.fract(), gy.fract());
        let (ix, iy) = (w as f32 - gx, h as f32 - gy);
        let mut offsets = vec![(0.0f32, 0.0f32)];
        if fx < 0.5 && gx > 1.0 {
            offsets.push((0.5, 0.0));
        }
        if fy < 0.5 && gy > 1.0 {
            offsets.push((0.0, 0.5));
        }
        if ix.fract() < 0.5 && ix > 1.0 {
            offsets.push((-0.5, 0.0));
        }
        if iy.fract() < 0.5 && iy > 1.0 {
            offsets.push((0.0, -0.5));
        }
        for a in 0..ANCHORS_PER_LEVEL {
            let [aw, ah] = cfg.anchors[level][a];
            let (rw, rh) = (gw * stride / aw, gh * stride / ah);
            if rw.max(1.0 / rw).max(rh.max(1.0 / rh)) >= ANCHOR_RATIO {
                continue;
            }
            for &(ox, oy) in &offsets {
                let cx = ((gx - ox).floor().max(0.0) as usize).min(w.saturating_sub(1));
                let cy = ((gy - oy).floor().max(0.0) as usize).min(h.saturating_sub(1));
                out.push(Assigned {
                    image: t.image,
                    anchor: a,
                    gy: cy,
                    gx: cx,
                    class: t.class,
                    target: [gx - cx as f32, gy - cy as f32, gw, gh],
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hand_made_target_goes_to_its_cell_and_the_two_nearest_neighbours() {
        let cfg = DetectorConfig::tiny(3, 2);
        // Level 0 (stride 8) of a 640x384 input: an 80x48 grid. Centre (97, 58) is grid
        // (12.125, 7.25): nearer the left and the upper neighbour than the others.
        let t = Target {
            image: 1,
            class: 1,
            bbox: BBox::from_centre(97.0, 58.0, 16.0, 30.0), // exactly anchor 1 of level 0
        };
        let got = assign(&[t], &cfg, 0, [48, 80]);
        // Anchors within ratio 4 of 16x30: (10,13) ratios 1.6/2.3 yes; (16,30) yes; (33,23)
        // 2.06/1.30 yes: all three, each in 3 cells.
        assert_eq!(got.len(), 9);
        let cells: std::collections::BTreeSet<(usize, usize)> =
            got.iter().map(|a| (a.gx, a.gy)).collect();
        assert_eq!(cells, [(11, 7), (12, 6), (12, 7)].into_iter().collect());
        let own = got
            .iter()
            .find(|a| a.anchor == 1 && (a.gx, a.gy) == (12, 7))
            .expect("own cell");
        assert_eq!(own.image, 1);
        assert_eq!(own.class, 1);
        let [x, y, w, h] = own.target;
        assert!((x - 0.125).abs() < 1e-5 && (y - 0.25).abs() < 1e-5);
        assert!((w - 2.0).abs() < 1e-5 && (h - 3.75).abs() < 1e-5);
        let left = got.iter().find(|a| (a.gx, a.gy) == (11, 7)).expect("left");
        assert!(
            (left.target[0] - 1.125).abs() < 1e-5,
            "offset reaches from the left cell"
        );
    }

    #[test]
    fn anchors_far_from_the_object_shape_do_not_match() {
        let cfg = DetectorConfig::tiny(3, 2);
        // 200x200 at level 0: every level-0 anchor is over 4x smaller.
        let t = Target {
            image: 0,
            class: 0,
            bbox: BBox::from_centre(320.0, 192.0, 200.0, 200.0),
        };
        assert!(assign(&[t], &cfg, 0, [48, 80]).is_empty());
        // At level 2 (116x90, 156x198, 373x326) all three match.
        let l2 = assign(&[t], &cfg, 2, [12, 20]);
        let anchors: std::collections::BTreeSet<usize> = l2.iter().map(|a| a.anchor).collect();
        assert_eq!(anchors.len(), 3);
    }
}
