//! Test-pattern camera: frames whose content a sink can verify byte by byte.

use anyhow::{bail, Context, Result};
use gazeflow_node::msg::{FrameInfo, PixelEncoding};
use gazeflow_node::{pattern, Event, Lineage, Node};
use serde::Deserialize;
use std::time::{Duration, Instant};

#[derive(Deserialize)]
struct Params {
    width: u32,
    height: u32,
    encoding: String,
    fps: f64,
    frames: u64,
}

fn encoding(name: &str) -> Result<PixelEncoding> {
    Ok(match name {
        "rgb8" => PixelEncoding::Rgb8,
        "bgr8" => PixelEncoding::Bgr8,
        "mono8" => PixelEncoding::Mono8,
        "mono16" => PixelEncoding::Mono16,
        other => bail!("unknown encoding `{other}` (rgb8, bgr8, mono8, mono16)"),
    })
}

fn main() -> Result<()> {
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    if p.width == 0 || p.height == 0 {
        bail!("width and height must be positive");
    }
    let info = FrameInfo::packed(p.width, p.height, encoding(&p.encoding)?);
    let mut out = node
        .take_output("frame")
        .context("test-pattern needs its `frame` output")?;
    let stride = info.stride as usize;
    let send = |out: &mut gazeflow_node::Output| -> Result<()> {
        let seq = out.next_sequence();
        out.send_image(info, Lineage::default(), |px| {
            pattern::fill(px, stride, seq)
        })?;
        Ok(())
    };
    let done = |out: &gazeflow_node::Output| p.frames > 0 && out.next_sequence() >= p.frames;
    if node.has_input("tick") {
        while let Some(event) = node.recv()? {
            if let Event::Tick { .. } = event {
                send(&mut out)?;
                if done(&out) {
                    break;
                }
            }
        }
        return Ok(());
    }
    let period = (p.fps > 0.0).then(|| Duration::from_secs_f64(1.0 / p.fps));
    let start = Instant::now();
    while !node.should_stop() && !done(&out) {
        if let Some(period) = period {
            let due = start + period * out.next_sequence() as u32;
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        send(&mut out)?;
    }
    tracing::info!(
        "sent {} frames of {}x{} {}",
        out.next_sequence(),
        p.width,
        p.height,
        p.encoding
    );
    Ok(())
}
