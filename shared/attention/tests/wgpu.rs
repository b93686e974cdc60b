//! The same weights on the CPU (Flex) and on the GPU (wgpu) give the same map: the shipped
//! checkpoint, loaded on each, predicts one frame. Built only with `--features wgpu`; needs a
//! Vulkan, Metal or DX12 adapter (CI uses Mesa's lavapipe, a Vulkan driver on the CPU).
#![cfg(feature = "wgpu")]

use gazeflow_attention::predict::Predictor;
use gazeflow_attention::{backend, checkpoint};
use std::path::PathBuf;

fn shipped() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/attention-small.bpk")
}

/// A frame with structure at every scale: a gradient, stripes and a bright box.
fn frame(w: usize, h: usize) -> Vec<u8> {
    let mut rgb = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) * 3;
            let in_box = (500..600).contains(&x) && (300..380).contains(&y);
            rgb[i] = if in_box { 250 } else { (x * 255 / w) as u8 };
            rgb[i + 1] = (((x / 16) + (y / 16)) % 2 * 120) as u8;
            rgb[i + 2] = (y * 255 / h) as u8;
        }
    }
    rgb
}

fn predict(name: &str, rgb: &[u8], w: usize, h: usize) -> Vec<u8> {
    let device = backend::device(name).expect("backend built in");
    let (model, cfg) = checkpoint::load(&shipped(), None, &device).expect("shipped checkpoint");
    let p = Predictor::new(model, cfg, device);
    let mut out = vec![0u8; w * h];
    let frame = gazeflow_msg::ImageView::packed(rgb, (w, h), 3).expect("view");
    p.predict(frame, &mut out).expect("prediction");
    out
}

#[test]
fn flex_and_wgpu_agree_on_the_shipped_model() {
    let (w, h) = (848, 480);
    let rgb = frame(w, h);
    let cpu = predict("flex", &rgb, w, h);
    let gpu = predict("wgpu", &rgb, w, h);
    let worst = cpu
        .iter()
        .zip(&gpu)
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap_or(0);
    let mean = cpu
        .iter()
        .zip(&gpu)
        .map(|(a, b)| a.abs_diff(*b) as f64)
        .sum::<f64>()
        / cpu.len() as f64;
    assert!(
        cpu.iter().any(|&v| v > 0),
        "the model predicts something on this frame"
    );
    eprintln!("flex vs wgpu: largest difference {worst}/255, mean {mean:.4}");
    // mono8 rounding plus float order differences: at most a step or two anywhere.
    assert!(
        worst <= 2,
        "largest difference {worst}/255 (mean {mean:.4})"
    );
}
