//! The `video` backend: H.264 in .mp4 or .mkv (as the paper's recordings), decoded by
//! `gazeflow-video` straight into loaned frames.

use crate::pacing::Pacer;
use crate::Params;
use anyhow::{bail, Context, Result};
use gazeflow_node::msg::{FrameInfo, PixelEncoding};
use gazeflow_node::{Lineage, Node, Output};
use gazeflow_video::decode_file;
use std::path::Path;

/// Publishes every picture of the file once, at its own timing (or as fast as readers accept).
pub fn run(node: &mut Node, p: &Params, realtime: bool) -> Result<()> {
    if p.path.is_empty() {
        bail!("backend `video` needs the `path` param: an .mp4 or .mkv file");
    }
    let path = Path::new(&p.path);
    let mut out: Output = node
        .take_output("frame")
        .context("camera-source needs its `frame` output")?;
    let pacer = Pacer::new(realtime);
    // Capture times follow the container's presentation times from the start of the run, so
    // gaze recorded against the same video lines up by time, not by an assumed frame rate.
    let epoch = gazeflow_node::msg::time::now_ns();
    let mut first_pts = None;
    let (pictures, rejected) = decode_file(path, |pic| -> Result<bool> {
        if node.should_stop() || (p.frames > 0 && out.next_sequence() >= p.frames) {
            return Ok(false);
        }
        let t0 = *first_pts.get_or_insert(pic.pts_ns);
        pacer.wait_until(pic.pts_ns.saturating_sub(t0));
        let (w, h) = pic.dimensions();
        let info = FrameInfo::packed(w as u32, h as u32, PixelEncoding::Rgb8);
        let lineage = Lineage {
            capture_ns: epoch + pic.pts_ns.saturating_sub(t0),
            source_sequence: out.next_sequence(),
        };
        out.send_image(info, lineage, |px| pic.write_rgb8(px))?;
        Ok(true)
    })?;
    tracing::info!(
        "sent {} frames of {} ({} decoded, {} corrupt packets skipped)",
        out.next_sequence(),
        p.path,
        pictures,
        rejected
    );
    Ok(())
}
