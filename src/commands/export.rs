//! `gazeflow export paper REC OUTDIR`: the paper pipeline's own outputs from any recording, so
//! results can be compared with work done on the paper's Python side: `marked_frames/` (each car
//! frame as a PNG with its gaze points marked) and `transformed_coords.csv` (the gaze in car
//! pixels, a row per point; columns in docs/recording.md).

use anyhow::{bail, Context, Result};
use gazeflow_msg::{FrameInfo, GazePoint, ImageView, MessageKind, PixelEncoding, FRAME_INFO_LEN};
use gazeflow_record::{Recording, TopicInfo};
use image::{Rgb, RgbImage};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What to export.
pub struct PaperArgs<'a> {
    /// The recording.
    pub rec: &'a Path,
    /// Where `marked_frames/` and `transformed_coords.csv` go.
    pub out: &'a Path,
    /// The car frames' topic (default: the only `*/frame` topic of frames).
    pub frames: Option<&'a str>,
    /// The gaze topic in car pixels (default: `*/points`, else `*/gaze_truth`).
    pub points: Option<&'a str>,
    /// Every how many frames a marked frame is written (0 = none, only the CSV).
    pub every: u64,
    /// Radius of a mark (pixels).
    pub radius: i32,
}

/// The CSV's header line (documented in docs/recording.md).
pub const CSV_HEADER: &str = "frame,source_sequence,capture_ns,point,stamp_ns,x_px,y_px";

fn pick<'t>(topics: &'t [TopicInfo], kind: MessageKind, suffixes: &[&str]) -> Option<&'t str> {
    for suffix in suffixes {
        let found: Vec<&TopicInfo> = topics
            .iter()
            .filter(|t| t.kind == Some(kind) && t.name.ends_with(suffix))
            .collect();
        if let [one] = found.as_slice() {
            return Some(one.name.as_str());
        }
    }
    None
}

fn choose<'a>(
    topics: &'a [TopicInfo],
    given: Option<&'a str>,
    kind: MessageKind,
    suffixes: &[&str],
    flag: &str,
) -> Result<&'a str> {
    if let Some(t) = given {
        if !topics.iter().any(|i| i.name == t && i.kind == Some(kind)) {
            bail!(
                "{t} is not a {kind} topic of this recording ({})",
                list(topics)
            );
        }
        return Ok(t);
    }
    pick(topics, kind, suffixes).with_context(|| {
        format!(
            "which {kind} topic? name it with {flag} (topics: {})",
            list(topics)
        )
    })
}

fn list(topics: &[TopicInfo]) -> String {
    let names: Vec<String> = topics
        .iter()
        .map(|t| format!("{} ({})", t.name, t.kind.map_or("?", |k| k.name())))
        .collect();
    names.join(", ")
}

/// A car frame as an RGB image (rgb8, bgr8 or mono8; padded rows allowed).
fn rgb_image(payload: &[u8]) -> Result<RgbImage> {
    let info = FrameInfo::read_from(payload)?;
    let px = payload
        .get(FRAME_INFO_LEN..info.payload_len())
        .context("frame shorter than its size says")?;
    let (w, h) = (info.width, info.height);
    let view = ImageView::of_frame(&info, px)?;
    let pixel = |x: usize, y: usize| -> [u8; 3] {
        let row = view.row(y);
        match info.encoding {
            PixelEncoding::Rgb8 => [row[3 * x], row[3 * x + 1], row[3 * x + 2]],
            PixelEncoding::Bgr8 => [row[3 * x + 2], row[3 * x + 1], row[3 * x]],
            _ => [row[x]; 3],
        }
    };
    if !matches!(
        info.encoding,
        PixelEncoding::Rgb8 | PixelEncoding::Bgr8 | PixelEncoding::Mono8
    ) {
        bail!("{} frames cannot be exported", info.encoding.name());
    }
    Ok(RgbImage::from_fn(w, h, |x, y| {
        Rgb(pixel(x as usize, y as usize))
    }))
}

/// Writes frame `n` with `points` marked (magenta discs) as `marked_frames/NNNNNN.png`.
fn write_marked(dir: &Path, n: u64, payload: &[u8], points: &[GazePoint], r: i32) -> Result<()> {
    let mut img = rgb_image(payload)?;
    for p in points {
        let c = (p.x_px.round() as i32, p.y_px.round() as i32);
        imageproc::drawing::draw_filled_circle_mut(&mut img, c, r, Rgb([255, 0, 255]));
    }
    let mut file = Vec::new();
    let (w, h) = img.dimensions();
    gazeflow_imgcodec::png(
        img.as_raw(),
        w,
        h,
        gazeflow_imgcodec::Layout::Rgb,
        &mut file,
    )?;
    let path = dir.join(format!("{n:06}.png"));
    std::fs::write(&path, file).with_context(|| format!("cannot write {}", path.display()))
}

/// The gaze of every frame, by the frame's source sequence (the points' lineage).
fn points_by_frame(rec: &Recording, topic: &str) -> Result<HashMap<u64, Vec<GazePoint>>> {
    let mut out: HashMap<u64, Vec<GazePoint>> = HashMap::new();
    for s in rec.samples(|t| t == topic)? {
        let s = s?;
        let points = GazePoint::decode_list(&s.sample.payload)?;
        out.entry(s.sample.header.source_sequence)
            .or_default()
            .extend(points);
    }
    Ok(out)
}

/// `gazeflow export paper`.
pub fn paper(a: &PaperArgs) -> Result<i32> {
    let rec = Recording::open(a.rec)?;
    let topics = rec.topics()?;
    let frames = choose(
        &topics,
        a.frames,
        MessageKind::Frame,
        &["/frame"],
        "--frames",
    )?;
    let points = choose(
        &topics,
        a.points,
        MessageKind::GazePoints,
        &["/points", "/gaze_truth"],
        "--points",
    )?;
    let marked: PathBuf = a.out.join("marked_frames");
    std::fs::create_dir_all(&marked)
        .with_context(|| format!("cannot create {}", marked.display()))?;
    let gaze = points_by_frame(&rec, points)?;
    let csv_path = a.out.join("transformed_coords.csv");
    let mut csv = std::io::BufWriter::new(
        std::fs::File::create(&csv_path)
            .with_context(|| format!("cannot create {}", csv_path.display()))?,
    );
    writeln!(csv, "{CSV_HEADER}")?;
    let (mut n, mut rows, mut images) = (0u64, 0u64, 0u64);
    for s in rec.samples(|t| t == frames)? {
        let s = s?;
        let h = s.sample.header;
        let empty = Vec::new();
        let pts = gaze.get(&h.source_sequence).unwrap_or(&empty);
        if pts.is_empty() {
            writeln!(csv, "{n},{},{},,,,", h.source_sequence, h.capture_ns)?;
        }
        for (i, p) in pts.iter().enumerate() {
            writeln!(
                csv,
                "{n},{},{},{i},{},{},{}",
                h.source_sequence, h.capture_ns, p.stamp_ns, p.x_px, p.y_px
            )?;
            rows += 1;
        }
        if a.every > 0 && n % a.every == 0 {
            write_marked(&marked, n, &s.sample.payload, pts, a.radius)?;
            images += 1;
        }
        n += 1;
    }
    csv.flush()?;
    tracing::info!(
        "{n} frames of {frames} with {rows} gaze points of {points}: {} ({images} marked frames in {})",
        csv_path.display(),
        marked.display()
    );
    Ok(0)
}
