//! The training loss of the reference (the simple, non-OTA variant): for the predictions
//! [`crate::assign`] picks, `1 - CIoU` of the decoded box against the object and BCE of the
//! class scores against one-hot targets; over every prediction, BCE of the objectness against
//! the detached IoU of its assigned box (0 elsewhere), weighted 4, 1, 0.4 from stride 8 to 32.
//! Gains box 0.05, class 0.5, objectness 1.0, scaled as the reference by 3 / levels,
//! classes / 80 and (input / 640)^2; the sum is multiplied by the batch size.

use crate::assign::{assign, Target};
use crate::config::DetectorConfig;
use burn::tensor::activation::sigmoid;
use burn::tensor::{Int, Tensor, TensorData};

/// Objectness weight per level (strides 8, 16, 32).
pub const LEVEL_WEIGHTS: [f32; 3] = [4.0, 1.0, 0.4];

/// The loss to minimise and its parts (already weighted) for the log.
pub struct Loss {
    /// Total (what `backward` is called on), shape `[1]`.
    pub total: Tensor<1>,
    /// Box part.
    pub boxes: f32,
    /// Objectness part.
    pub objectness: f32,
    /// Class part.
    pub classes: f32,
}

/// Binary cross-entropy with logits, elementwise, in the stable form.
fn bce_logits<const D: usize>(x: Tensor<D>, t: Tensor<D>) -> Tensor<D> {
    let relu = x.clone().clamp_min(0.0);
    relu - x.clone() * t + (x.abs().neg().exp() + 1.0).log()
}

/// CIoU of boxes `[m, 4]` given as `(cx, cy, w, h)`; `[m]`.
pub fn ciou_tensor(p: Tensor<2>, t: Tensor<2>) -> Tensor<1> {
    const EPS: f32 = 1e-7;
    let col = |x: &Tensor<2>, i: usize| x.clone().narrow(1, i, 1).squeeze_dim::<1>(1);
    let (px, py, pw, ph) = (col(&p, 0), col(&p, 1), col(&p, 2), col(&p, 3));
    let (tx, ty, tw, th) = (col(&t, 0), col(&t, 1), col(&t, 2), col(&t, 3));
    let (p0x, p1x) = (px.clone() - pw.clone() / 2.0, px.clone() + pw.clone() / 2.0);
    let (p0y, p1y) = (py.clone() - ph.clone() / 2.0, py.clone() + ph.clone() / 2.0);
    let (t0x, t1x) = (tx.clone() - tw.clone() / 2.0, tx.clone() + tw.clone() / 2.0);
    let (t0y, t1y) = (ty.clone() - th.clone() / 2.0, ty.clone() + th.clone() / 2.0);
    let iw = (p1x.clone().min_pair(t1x.clone()) - p0x.clone().max_pair(t0x.clone())).clamp_min(0.0);
    let ih = (p1y.clone().min_pair(t1y.clone()) - p0y.clone().max_pair(t0y.clone())).clamp_min(0.0);
    let inter = iw * ih;
    let union = pw.clone() * ph.clone() + tw.clone() * th.clone() - inter.clone() + EPS;
    let iou = inter / union;
    let cw = p1x.max_pair(t1x) - p0x.min_pair(t0x);
    let ch = p1y.max_pair(t1y) - p0y.min_pair(t0y);
    let c2 = cw.powi_scalar(2) + ch.powi_scalar(2) + EPS;
    let rho2 = (px - tx).powi_scalar(2) + (py - ty).powi_scalar(2);
    let k = 4.0 / std::f32::consts::PI.powi(2);
    let v = ((tw / (th + EPS)).atan() - (pw / (ph + EPS)).atan()).powi_scalar(2) * k;
    let alpha = (v.clone() / (v.clone() - iou.clone() + (1.0 + EPS))).detach();
    iou - (rho2 / c2 + v * alpha)
}

/// The loss of `outputs` (the detector's raw levels) against `targets`.
pub fn loss(outputs: &[Tensor<5>], targets: &[Target], cfg: &DetectorConfig) -> Loss {
    let levels = outputs.len().max(1) as f32;
    let no = cfg.outputs_per_anchor();
    let scale = 3.0 / levels;
    let size = (cfg.input[0].max(cfg.input[1]) as f32 / 640.0).powi(2);
    let gains = (
        0.05 * scale,
        1.0 * size * scale,
        0.5 * cfg.classes as f32 / 80.0 * scale,
    );
    let device = outputs.first().map(|o| o.device()).unwrap_or_default();
    let mut lbox = Tensor::<1>::zeros([1], &device);
    let mut lobj = Tensor::<1>::zeros([1], &device);
    let mut lcls = Tensor::<1>::zeros([1], &device);
    let batch = outputs.first().map_or(1, |o| o.dims()[0]);
    for (l, out) in outputs.iter().enumerate() {
        let [n, na, h, w, _] = out.dims();
        let flat = out.clone().reshape([n * na * h * w, no]);
        let assigned = assign(targets, cfg, l, [h, w]);
        let mut tobj = vec![0.0f32; n * na * h * w];
        if !assigned.is_empty() {
            let m = assigned.len();
            let rows: Vec<i64> = assigned
                .iter()
                .map(|a| (((a.image * na + a.anchor) * h + a.gy) * w + a.gx) as i64)
                .collect();
            let idx = Tensor::<1, Int>::from_data(TensorData::new(rows.clone(), [m]), &device);
            let ps = flat.clone().select(0, idx);
            let pxy = sigmoid(ps.clone().narrow(1, 0, 2)) * 2.0 - 0.5;
            let anchors: Vec<f32> = assigned
                .iter()
                .flat_map(|a| {
                    let [aw, ah] = cfg.anchors[l][a.anchor];
                    let s = crate::config::STRIDES[l] as f32;
                    [aw / s, ah / s]
                })
                .collect();
            let anchors = Tensor::<2>::from_data(TensorData::new(anchors, [m, 2]), &device);
            let pwh = (sigmoid(ps.clone().narrow(1, 2, 2)) * 2.0).powi_scalar(2) * anchors;
            let tbox: Vec<f32> = assigned.iter().flat_map(|a| a.target).collect();
            let tbox = Tensor::<2>::from_data(TensorData::new(tbox, [m, 4]), &device);
            let ciou = ciou_tensor(Tensor::cat(vec![pxy, pwh], 1), tbox);
            lbox = lbox + (ciou.clone().neg() + 1.0).mean();
            let ious: Vec<f32> = ciou
                .detach()
                .into_data()
                .try_to_vec::<f32>()
                .unwrap_or_default();
            for (r, iou) in rows.iter().zip(ious) {
                tobj[*r as usize] = iou.max(0.0);
            }
            if cfg.classes > 1 {
                let mut onehot = vec![0.0f32; m * cfg.classes];
                for (i, a) in assigned.iter().enumerate() {
                    onehot[i * cfg.classes + a.class.min(cfg.classes - 1)] = 1.0;
                }
                let t = Tensor::<2>::from_data(TensorData::new(onehot, [m, cfg.classes]), &device);
                lcls = lcls + bce_logits(ps.narrow(1, 5, cfg.classes), t).mean();
            }
        }
        let tobj = Tensor::<1>::from_data(TensorData::new(tobj, [n * na * h * w]), &device);
        let pobj = flat.narrow(1, 4, 1).squeeze_dim::<1>(1);
        let weight = LEVEL_WEIGHTS.get(l).copied().unwrap_or(0.4);
        lobj = lobj + bce_logits(pobj, tobj).mean() * weight;
    }
    let (lbox, lobj, lcls) = (lbox * gains.0, lobj * gains.1, lcls * gains.2);
    let part = |t: &Tensor<1>| -> f32 { t.clone().into_scalar() };
    let (boxes, objectness, classes) = (part(&lbox), part(&lobj), part(&lcls));
    Loss {
        total: (lbox + lobj + lcls) * batch as f32,
        boxes: boxes * batch as f32,
        objectness: objectness * batch as f32,
        classes: classes * batch as f32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boxes::{ciou, BBox};
    use burn::tensor::Device;

    #[test]
    fn the_tensor_ciou_equals_the_host_ciou() {
        let d = Device::flex();
        let pairs = [
            (
                BBox::from_centre(5.0, 5.0, 10.0, 10.0),
                BBox::from_centre(10.0, 5.0, 10.0, 10.0),
            ),
            (
                BBox::from_centre(5.0, 5.0, 20.0, 10.0),
                BBox::from_centre(5.0, 5.0, 10.0, 10.0),
            ),
            (
                BBox::from_centre(1.0, 2.0, 3.0, 7.0),
                BBox::from_centre(1.5, 2.5, 4.0, 5.0),
            ),
        ];
        let cwh = |b: &BBox| {
            let (x, y) = b.centre();
            [x, y, b.width(), b.height()]
        };
        let p: Vec<f32> = pairs.iter().flat_map(|(p, _)| cwh(p)).collect();
        let t: Vec<f32> = pairs.iter().flat_map(|(_, t)| cwh(t)).collect();
        let got: Vec<f32> = ciou_tensor(
            Tensor::from_data(TensorData::new(p, [3, 4]), &d),
            Tensor::from_data(TensorData::new(t, [3, 4]), &d),
        )
        .into_data()
        .try_to_vec::<f32>()
        .unwrap_or_default();
        for ((p, t), g) in pairs.iter().zip(got) {
            assert!((ciou(p, t) - g).abs() < 1e-5, "{} vs {g}", ciou(p, t));
        }
    }

    #[test]
    fn bce_with_logits_matches_its_definition() {
        let d = Device::flex();
        let x = Tensor::<1>::from_data(
            TensorData::new(vec![-30.0f32, -1.0, 0.0, 2.0, 30.0], [5]),
            &d,
        );
        let t = Tensor::<1>::from_data(TensorData::new(vec![0.0f32, 1.0, 0.5, 0.0, 1.0], [5]), &d);
        let got: Vec<f32> = bce_logits(x, t)
            .into_data()
            .try_to_vec::<f32>()
            .unwrap_or_default();
        let s = |x: f32| 1.0 / (1.0 + (-x).exp());
        let want = |x: f32, t: f32| -(t * s(x).ln() + (1.0 - t) * (1.0 - s(x)).ln());
        for (g, (x, t)) in got.iter().zip([
            (-30.0, 0.0),
            (-1.0, 1.0),
            (0.0, 0.5),
            (2.0, 0.0),
            (30.0, 1.0),
        ]) {
            let w = want(x, t);
            assert!(
                (g - w).abs() < 1e-4 || (x.abs() > 20.0 && *g < 1e-6),
                "{x} {t}: {g} vs {w}"
            );
        }
    }
}
