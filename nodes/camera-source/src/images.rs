//! The `images` backend: a directory of PNG or JPEG files, in name order, decoded straight into
//! the loaned frame when the file is already RGB8.

use crate::pacing::Pacer;
use crate::Params;
use anyhow::{bail, Context, Result};
use gazeflow_node::msg::{FrameInfo, PixelEncoding};
use gazeflow_node::{Lineage, Node};
use image::{ColorType, DynamicImage, ImageDecoder, ImageReader};
use std::path::{Path, PathBuf};

/// Image files in `dir`, sorted by name.
pub fn list(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read image directory {}", dir.display()))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry?.path();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if matches!(ext.as_deref(), Some("png" | "jpg" | "jpeg")) {
            files.push(path);
        }
    }
    files.sort();
    if files.is_empty() {
        bail!("no .png, .jpg or .jpeg files in {}", dir.display());
    }
    Ok(files)
}

/// Publishes every image once at `fps` (or as fast as readers accept).
pub fn run(node: &mut Node, p: &Params, realtime: bool) -> Result<()> {
    if p.path.is_empty() {
        bail!("backend `images` needs the `path` param: a directory of images");
    }
    let files = list(Path::new(&p.path))?;
    let mut out = node
        .take_output("frame")
        .context("camera-source needs its `frame` output")?;
    let pacer = Pacer::new(realtime);
    let period_ns = 1e9 / p.fps;
    let mut skipped = 0usize;
    for (i, path) in files.iter().enumerate() {
        if node.should_stop() || (p.frames > 0 && out.next_sequence() >= p.frames) {
            break;
        }
        pacer.wait_until((i as f64 * period_ns) as u64);
        if let Err(e) = send_file(&mut out, path) {
            skipped += 1;
            tracing::warn!("skipping {}: {e:#}", path.display());
        }
    }
    tracing::info!(
        "sent {} of {} images from {} ({skipped} unreadable)",
        out.next_sequence(),
        files.len(),
        p.path
    );
    Ok(())
}

fn send_file(out: &mut gazeflow_node::Output, path: &Path) -> Result<()> {
    let decoder = ImageReader::open(path)?
        .with_guessed_format()?
        .into_decoder()?;
    let (w, h) = decoder.dimensions();
    let info = FrameInfo::packed(w, h, PixelEncoding::Rgb8);
    if decoder.color_type() == ColorType::Rgb8 {
        // Decode in place: the pixels land in shared memory with no copy.
        out.try_send_image(info, Lineage::default(), |px| decoder.read_image(px))??;
    } else {
        let rgb = DynamicImage::from_decoder(decoder)?.to_rgb8();
        out.send_image(info, Lineage::default(), |px| {
            px.copy_from_slice(rgb.as_raw())
        })?;
    }
    Ok(())
}
