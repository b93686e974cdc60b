//! The `ros` backend (cargo feature `ros`): frames from a ROS 1 image topic, such as the car's
//! own camera driver, each decoded straight into the loaned shared-memory frame and stamped
//! with its header's capture time.

use crate::Params;
use anyhow::{Context, Result};
use gazeflow_node::msg::{time::now_ns, FrameInfo, PixelEncoding};
use gazeflow_node::{Lineage, Node, Output};
use gazeflow_ros1::msgs::{CompressedImageRef, Header, ImageRef};
use gazeflow_roslink::{Config, SubscriberLink};
use std::time::{Duration, Instant};

/// Frames waiting for the node: the newest two (a camera wants the newest, not a backlog).
const QUEUE: usize = 2;
/// Largest picture taken (a corrupt or hostile header must not make us loan gigabytes).
const MAX_PIXELS: u64 = 8192 * 8192;
/// How often the node's note is refreshed.
const NOTE_EVERY: Duration = Duration::from_secs(1);

/// Streams frames until `frames` went out or stop is requested.
pub fn run(node: &mut Node, p: &Params) -> Result<()> {
    let topic = if p.path.is_empty() {
        "/camera/image_raw"
    } else {
        p.path.as_str()
    };
    let compressed = topic.trim_end_matches('/').ends_with("/compressed");
    let cfg = Config::new(&p.master_uri, &format!("gazeflow_{}", node.id()), topic)?;
    tracing::info!(
        "reading {} as sensor_msgs/{} through the ROS master {}",
        cfg.topic,
        if compressed {
            "CompressedImage"
        } else {
            "Image"
        },
        cfg.master_uri
    );
    let link = SubscriberLink::start(cfg, QUEUE)?;
    let mut out = node
        .take_output("frame")
        .context("camera-source needs its `frame` output")?;
    let mut bad = 0u64;
    let mut noted = Instant::now();
    while !node.should_stop() && (p.frames == 0 || out.next_sequence() < p.frames) {
        if let Some(body) = link.recv_timeout(Duration::from_millis(100)) {
            if let Err(e) = send(&mut out, &body, compressed)? {
                bad += 1;
                if bad <= 10 || bad.is_power_of_two() {
                    tracing::warn!("{topic}: dropped a message ({bad} so far): {e:#}");
                }
            }
        }
        if noted.elapsed() >= NOTE_EVERY {
            noted = Instant::now();
            node.set_note(Some(format!("{}; {bad} bad messages", link.summary())));
        }
    }
    tracing::info!(
        "sent {} frames from {topic} ({bad} bad messages dropped; {})",
        out.next_sequence(),
        link.summary()
    );
    Ok(())
}

/// One received message, of either image type.
enum Picture<'a> {
    Raw(ImageRef<'a>),
    Compressed(CompressedImageRef<'a>),
}

impl Picture<'_> {
    fn header(&self) -> &Header {
        match self {
            Picture::Raw(m) => &m.header,
            Picture::Compressed(m) => &m.header,
        }
    }

    fn size(&self) -> Result<(u32, u32), gazeflow_ros1::Ros1Error> {
        match self {
            Picture::Raw(m) => m.rgb8_size(),
            Picture::Compressed(m) => m.rgb8_size(),
        }
    }

    fn write_rgb8(&self, px: &mut [u8]) -> Result<(), gazeflow_ros1::Ros1Error> {
        match self {
            Picture::Raw(m) => m.write_rgb8(px),
            Picture::Compressed(m) => m.write_rgb8(px),
        }
    }
}

/// Decodes one message into a loaned frame; the inner error is a bad message (dropped and
/// counted), the outer one a failed send.
fn send(out: &mut Output, body: &[u8], compressed: bool) -> Result<Result<()>> {
    let decoded = if compressed {
        CompressedImageRef::decode(body).map(Picture::Compressed)
    } else {
        ImageRef::decode(body).map(Picture::Raw)
    };
    let picture = match decoded {
        Ok(p) => p,
        Err(e) => return Ok(Err(e.into())),
    };
    let (w, h) = match checked(picture.size()) {
        Ok(size) => size,
        Err(e) => return Ok(Err(e)),
    };
    let lineage = lineage(picture.header(), out);
    let info = FrameInfo::packed(w, h, PixelEncoding::Rgb8);
    Ok(out.try_send_image(info, lineage, |px| {
        picture.write_rgb8(px).map_err(Into::into)
    })?)
}

/// A message's picture size, refused when larger than [`MAX_PIXELS`].
fn checked(size: Result<(u32, u32), gazeflow_ros1::Ros1Error>) -> Result<(u32, u32)> {
    let (w, h) = size?;
    if u64::from(w) * u64::from(h) > MAX_PIXELS {
        anyhow::bail!("a {w}x{h} picture is larger than the {MAX_PIXELS} pixels taken");
    }
    Ok((w, h))
}

/// The header's stamp as capture time (now when the driver left it zero).
fn lineage(header: &Header, out: &Output) -> Lineage {
    Lineage {
        capture_ns: if header.stamp_ns == 0 {
            now_ns()
        } else {
            header.stamp_ns
        },
        source_sequence: out.next_sequence(),
    }
}
