//! Heatmap aggregator: focus points per camera frame in, the paper's attention map out.

use anyhow::{bail, Context, Result};
use gazeflow_heatmap::{Aggregator, HeatmapParams};
use gazeflow_node::msg::{FrameInfo, GazePoint, PixelEncoding};
use gazeflow_node::{Event, Node};
use serde::Deserialize;

#[derive(Deserialize)]
struct Params {
    width: u32,
    height: u32,
    sigma_px: f32,
    decay: f32,
}

fn main() -> Result<()> {
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    let sigma_ok = p.sigma_px.is_finite() && p.sigma_px > 0.0;
    if p.width == 0 || p.height == 0 || !sigma_ok || !(0.0..=1.0).contains(&p.decay) {
        bail!("need width, height > 0, sigma_px > 0 and decay in 0..=1");
    }
    let mut out = node
        .take_output("attention")
        .context("heatmap-aggregator needs its `attention` output")?;
    let params = HeatmapParams {
        sigma_px: p.sigma_px,
        decay: p.decay,
    };
    let mut agg = Aggregator::new(p.width as usize, p.height as usize, params);
    let info = FrameInfo::packed(p.width, p.height, PixelEncoding::Mono8);
    let mut points = Vec::with_capacity(16);
    while let Some(event) = node.recv()? {
        let Event::Input(msg) = event else { continue };
        let gaze = match GazePoint::decode_list(msg.payload()) {
            Ok(g) => g,
            Err(e) => {
                tracing::warn!("skipping gaze message {}: {e}", msg.header.sequence);
                continue;
            }
        };
        points.clear();
        points.extend(gaze.iter().map(|g| (g.x_px, g.y_px)));
        agg.update(&points);
        out.send_image(info, msg.lineage(), |px| agg.write_mono8(px))?;
    }
    Ok(())
}
