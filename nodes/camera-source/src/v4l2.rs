//! The `v4l2` backend (cargo feature `v4l2`): a live camera such as the car's Logitech C930e,
//! memory-mapped capture, each frame converted straight into the loaned shared-memory buffer
//! and stamped with the driver's capture time.

use crate::pixels::yuyv_to_rgb;
use crate::Params;
use anyhow::{bail, Context, Result};
use gazeflow_node::msg::{time::now_ns, FrameInfo, PixelEncoding};
use gazeflow_node::{Lineage, Node};
use image::codecs::jpeg::JpegDecoder;
use image::ImageDecoder;
use v4l::buffer::Type;
use v4l::io::traits::CaptureStream;
use v4l::prelude::*;
use v4l::video::Capture;
use v4l::FourCC;

/// Offset from the driver's monotonic clock to the Unix epoch, so capture times are comparable
/// with every other node's.
fn monotonic_to_epoch_ns() -> i128 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    let mono = i128::from(ts.tv_sec) * 1_000_000_000 + i128::from(ts.tv_nsec);
    i128::from(now_ns()) - mono
}

/// Opens the camera and sets the asked-for size, pixel format and rate; the format it took.
fn open(path: &str, p: &Params) -> Result<(Device, v4l::Format)> {
    let dev = Device::with_path(path).with_context(|| format!("cannot open camera {path}"))?;
    let want = if p.fourcc == "MJPG" {
        FourCC::new(b"MJPG")
    } else {
        FourCC::new(b"YUYV")
    };
    let mut fmt = dev
        .format()
        .with_context(|| format!("{path}: cannot read format"))?;
    fmt.width = p.width;
    fmt.height = p.height;
    fmt.fourcc = want;
    let fmt = dev
        .set_format(&fmt)
        .with_context(|| format!("{path}: cannot set {}x{} {}", p.width, p.height, p.fourcc))?;
    if fmt.fourcc != want {
        bail!(
            "{path} does not offer {} (it chose {})",
            p.fourcc,
            fmt.fourcc
        );
    }
    let fps = p.fps.round().max(1.0) as u32;
    let params = dev
        .set_params(&v4l::video::capture::Parameters::with_fps(fps))
        .with_context(|| format!("{path}: cannot set {fps} FPS"))?;
    tracing::info!(
        "{path}: {}x{} {} at {} ({}x{} requested)",
        fmt.width,
        fmt.height,
        fmt.fourcc,
        params.interval,
        p.width,
        p.height
    );
    Ok((dev, fmt))
}

/// Converts one captured buffer (YUYV or MJPG) into the loaned frame; the inner error is a bad
/// frame (dropped and counted), the outer one a failed send.
fn send(
    out: &mut gazeflow_node::Output,
    fmt: &v4l::Format,
    lineage: Lineage,
    data: &[u8],
) -> Result<Result<()>> {
    let (w, h) = (fmt.width as usize, fmt.height as usize);
    let info = FrameInfo::packed(fmt.width, fmt.height, PixelEncoding::Rgb8);
    if fmt.fourcc == FourCC::new(b"YUYV") {
        if data.len() < fmt.stride as usize * h {
            return Ok(Err(anyhow::anyhow!(
                "short YUYV frame of {} bytes",
                data.len()
            )));
        }
        Ok(out.try_send_image(info, lineage, |px| -> Result<()> {
            yuyv_to_rgb(data, fmt.stride as usize, w, h, px);
            Ok(())
        })?)
    } else {
        Ok(out.try_send_image(info, lineage, |px| -> Result<()> {
            let dec = JpegDecoder::new(std::io::Cursor::new(data))?;
            if dec.dimensions() != (fmt.width, fmt.height) {
                bail!("MJPG frame of {:?}", dec.dimensions());
            }
            dec.read_image(px)?;
            Ok(())
        })?)
    }
}

/// Streams frames until `frames` went out or stop is requested.
pub fn run(node: &mut Node, p: &Params) -> Result<()> {
    let path = if p.path.is_empty() {
        "/dev/video0"
    } else {
        p.path.as_str()
    };
    let (dev, fmt) = open(path, p)?;
    let mut out = node
        .take_output("frame")
        .context("camera-source needs its `frame` output")?;
    let mut stream = MmapStream::with_buffers(&dev, Type::VideoCapture, 4)
        .with_context(|| format!("{path}: cannot start streaming"))?;
    let offset = monotonic_to_epoch_ns();
    let mut bad = 0u64;
    while !node.should_stop() && (p.frames == 0 || out.next_sequence() < p.frames) {
        let (buf, meta) = stream
            .next()
            .with_context(|| format!("{path}: capture failed"))?;
        let ts =
            i128::from(meta.timestamp.sec) * 1_000_000_000 + i128::from(meta.timestamp.usec) * 1000;
        let lineage = Lineage {
            capture_ns: u64::try_from(ts + offset).unwrap_or_else(|_| now_ns()),
            source_sequence: out.next_sequence(),
        };
        let data = &buf[..(meta.bytesused as usize).min(buf.len())];
        if let Err(e) = send(&mut out, &fmt, lineage, data)? {
            bad += 1;
            tracing::warn!("{path}: dropped a bad frame: {e:#}");
        }
    }
    tracing::info!(
        "sent {} frames from {path} ({bad} bad frames dropped)",
        out.next_sequence()
    );
    Ok(())
}
