//! How fast recordings are written: the recorder alone on realistic drive content per
//! compression, and the whole logger node behind a camera sending 848x480 frames at ~300 MB/s,
//! with the drops it had to make.

use anyhow::{Context, Result};
use gazeflow_graph::source::{load_checked, to_stderr, GraphSource};
use gazeflow_heatmap::{Aggregator, HeatmapParams};
use gazeflow_launcher::{self as launcher, RunOptions};
use gazeflow_msg::{
    Detection, DriveCommand, FrameInfo, GazePoint, Header, MessageKind, PixelEncoding,
    FRAME_INFO_LEN,
};
use gazeflow_record::{Compression, RecordOptions, Recorder, Recording};
use gazeflow_sim::{Due, Sim, SimConfig};
use gazeflow_simrec::DriveOptions;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

#[derive(Serialize)]
struct Case {
    case: String,
    compression: String,
    messages: u64,
    size_bytes: u64,
    seconds: f64,
    mb_per_s: f64,
    disk_mb: f64,
    dropped: u64,
    lost: u64,
}

/// One simulated frame's worth of streams: car frame, scene view, attention map, small messages.
struct Set {
    frame: Vec<u8>,
    scene: Vec<u8>,
    map: Vec<u8>,
    gaze: Vec<u8>,
    labels: Vec<u8>,
    expert: Vec<u8>,
}

fn image_payload(info: FrameInfo, fill: impl FnOnce(&mut [u8])) -> Vec<u8> {
    let mut p = vec![0u8; info.payload_len()];
    info.write_to(&mut p);
    fill(&mut p[FRAME_INFO_LEN..]);
    p
}

fn content(sets: usize) -> Result<Vec<Set>> {
    let mut sim = Sim::new(SimConfig::default())?;
    let cfg = sim.config().clone();
    let (w, h) = (cfg.width, cfg.height);
    let mut heat = Aggregator::new(w as usize, h as usize, HeatmapParams::default());
    let mut out = Vec::new();
    let mut scene = Vec::new();
    let mut gaze = (w as f32 / 2.0, h as f32 / 2.0);
    while out.len() < sets {
        match sim.advance() {
            Due::Scene => {
                scene = image_payload(
                    FrameInfo::packed(cfg.scene_width, cfg.scene_height, PixelEncoding::Rgb8),
                    |px| {
                        sim.render_scene(px);
                    },
                )
            }
            Due::Gaze => {
                if let Some(p) = sim.gaze().car_px {
                    gaze = (p.x, p.y);
                }
            }
            // Sets start with the first scene frame, so each carries all six streams.
            Due::Frame if scene.is_empty() => {
                sim.render_frame(&mut vec![0u8; sim.frame_len()]);
            }
            Due::Frame => {
                let mut labels = Vec::new();
                let frame = image_payload(FrameInfo::packed(w, h, PixelEncoding::Rgb8), |px| {
                    labels = sim.render_frame(px).labels;
                });
                heat.update(&[gaze]);
                let map = image_payload(FrameInfo::packed(w, h, PixelEncoding::Mono8), |px| {
                    heat.write_mono8(px)
                });
                let dets = gazeflow_sim::streams::detections(&labels);
                out.push(Set {
                    frame,
                    scene: scene.clone(),
                    map,
                    gaze: GazePoint::encode_list(&[GazePoint {
                        x_px: gaze.0,
                        y_px: gaze.1,
                        stamp_ns: 0,
                    }]),
                    labels: Detection::encode_list(&dets),
                    expert: DriveCommand {
                        steering_rad: 0.1,
                        speed_mps: 1.5,
                    }
                    .encode()
                    .to_vec(),
                });
            }
        }
    }
    Ok(out)
}

/// The recorder alone: `rounds` passes over the content, 30 sets per simulated second.
fn writer_case(
    sets: &[Set],
    rounds: usize,
    compression: Compression,
    threads: u32,
    dir: &Path,
) -> Result<Case> {
    let path = dir.join("bench-writer.mcap");
    let mut rec = Recorder::create(
        &path,
        &RecordOptions {
            compression,
            threads,
            ..RecordOptions::default()
        },
    )?;
    let topics = [
        ("cam/frame", MessageKind::Frame),
        ("cam/scene", MessageKind::Frame),
        ("heat/attention", MessageKind::AttentionMap),
        ("cam/gaze", MessageKind::GazePoints),
        ("cam/labels", MessageKind::Detections),
        ("cam/expert", MessageKind::DriveCommand),
    ];
    let mut ids = Vec::new();
    for (t, k) in topics {
        ids.push((rec.add_topic(t, k)?, k));
    }
    let mut seq = 0u64;
    let start = Instant::now();
    for _ in 0..rounds {
        for s in sets {
            for (i, payload) in [&s.frame, &s.scene, &s.map, &s.gaze, &s.labels, &s.expert]
                .into_iter()
                .enumerate()
            {
                let (id, kind) = ids[i];
                let mut h = Header::new(kind, "bench");
                h.sequence = seq;
                h.payload_len = payload.len() as u32;
                h.publish_ns = gazeflow_msg::time::now_ns();
                h.capture_ns = h.publish_ns;
                rec.write(id, h.publish_ns, &h, payload)?;
            }
            seq += 1;
        }
    }
    let bytes = rec.bytes_in();
    rec.finish()?;
    let seconds = start.elapsed().as_secs_f64();
    let disk = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let _ = std::fs::remove_file(&path);
    Ok(Case {
        case: format!("recorder, drive content, {threads} zstd threads"),
        compression: format!("{compression:?}").to_lowercase(),
        messages: seq * 6,
        size_bytes: bytes,
        seconds,
        mb_per_s: bytes as f64 / seconds / 1e6,
        disk_mb: disk as f64 / 1e6,
        dropped: 0,
        lost: 0,
    })
}

/// Where the bench graph's camera gets its frames.
enum Source<'a> {
    /// The test-pattern camera at this rate (very compressible content).
    Pattern(f64),
    /// A simulated drive replayed as fast as the logger takes it (real content, every stream).
    Drive(&'a Path),
}

/// The whole logger node behind a camera, recording everything it sends.
fn graph_case(
    source: &Source<'_>,
    frames: u64,
    compression: &str,
    threads: u32,
    dir: &Path,
) -> Result<Case> {
    let file = dir.join("bench-graph.mcap");
    let (cam, what) = match source {
        Source::Pattern(fps) => (
            format!("path: test-pattern\n    params: {{fps: {fps}, frames: {frames}}}"),
            format!("test pattern at {fps} fps"),
        ),
        Source::Drive(rec) => (
            format!(
                "path: camera-source\n    params: {{backend: mcap, path: \"{}\", pace: fast}}",
                rec.display()
            ),
            "replayed drive, all streams".to_string(),
        ),
    };
    let text = format!(
        "name: bench_logger\nnodes:\n  - id: cam\n    {cam}\n  - id: log\n    path: logger\n    params: {{path: \"{}\", compression: {compression}, threads: {threads}}}\n",
        file.display()
    );
    let graph_file = dir.join("bench-logger.yaml");
    std::fs::write(&graph_file, &text)?;
    let args = GraphSource {
        file: graph_file.clone(),
        overlays: Vec::new(),
        sets: Vec::new(),
    };
    let (graph, manifests) =
        load_checked(&args, &mut to_stderr).context("the benchmark graph does not check")?;
    let opts = RunOptions::quiet(dir.to_owned(), None);
    launcher::run(&graph, &manifests, &opts)?;
    let rec = Recording::open(&file)?;
    let mut received = 0u64;
    let (mut dropped, mut lost) = (0u64, 0u64);
    let (mut first, mut last, mut bytes) = (u64::MAX, 0u64, 0u64);
    for m in rec.stream()? {
        let m = m?;
        received += 1;
        first = first.min(m.log_time);
        last = last.max(m.log_time);
        bytes += m.data.len() as u64;
    }
    if let Some(summary) = rec.summary()? {
        for idx in &summary.metadata_indexes {
            let meta = mcap::read::metadata(rec.bytes(), idx)?;
            let get = |k: &str| {
                meta.metadata
                    .get(k)
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(0)
            };
            dropped += get("total.queue_dropped");
            lost += get("total.transport_lost");
        }
    }
    let seconds = last.saturating_sub(first) as f64 / 1e9;
    let disk = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
    let _ = std::fs::remove_file(&file);
    Ok(Case {
        case: format!("logger node, {what}, {threads} zstd threads"),
        compression: compression.into(),
        messages: received,
        size_bytes: bytes,
        seconds,
        mb_per_s: bytes as f64 / seconds.max(1e-9) / 1e6,
        disk_mb: disk as f64 / 1e6,
        dropped,
        // Sequence gaps on the inputs, or frames that never arrived at all (a gap at the end).
        lost: match source {
            Source::Pattern(_) => lost.max(frames.saturating_sub(received + dropped)),
            Source::Drive(_) => lost,
        },
    })
}

/// Entry point of `gazeflow bench logger`.
pub fn main(json: bool, rounds: usize, drive_frames: u64, dir: Option<&Path>) -> Result<i32> {
    let dir = match dir {
        Some(d) => d.to_owned(),
        None => std::env::current_dir()?.join(".gazeflow/bench"),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let sets = content(30)?;
    let mut cases = Vec::new();
    for (c, threads) in [
        (Compression::Zstd, 0),
        (Compression::Zstd, 2),
        (Compression::Lz4, 0),
        (Compression::None, 0),
    ] {
        cases.push(writer_case(&sets, rounds, c, threads, &dir)?);
    }
    for (c, threads) in [("zstd", 0), ("zstd", 1), ("none", 0)] {
        cases.push(graph_case(&Source::Pattern(250.0), 2500, c, threads, &dir)?);
    }
    let drive = dir.join("bench-drive.mcap");
    gazeflow_simrec::write_drive(&DriveOptions {
        frames: drive_frames,
        compression: Compression::Lz4,
        node: "cam".into(),
        ..DriveOptions::new(&drive, 1)
    })?;
    for (c, threads) in [("zstd", 0), ("zstd", 1)] {
        cases.push(graph_case(&Source::Drive(&drive), 0, c, threads, &dir)?);
    }
    let _ = std::fs::remove_file(&drive);
    if json {
        for c in &cases {
            println!("{}", serde_json::to_string(c)?);
        }
    } else {
        println!(
            "recordings written under {}; MB/s counts message bytes handed to the recorder",
            dir.display()
        );
        println!(
            "{:<54} {:<6} {:>9} {:>10} {:>8} {:>9} {:>9} {:>8} {:>6}",
            "case", "codec", "messages", "MB", "seconds", "mb_per_s", "disk_mb", "dropped", "lost"
        );
        for c in &cases {
            println!(
                "{:<54} {:<6} {:>9} {:>10.1} {:>8.2} {:>9.1} {:>9.1} {:>8} {:>6}",
                c.case,
                c.compression,
                c.messages,
                c.size_bytes as f64 / 1e6,
                c.seconds,
                c.mb_per_s,
                c.disk_mb,
                c.dropped,
                c.lost
            );
        }
    }
    Ok(0)
}
