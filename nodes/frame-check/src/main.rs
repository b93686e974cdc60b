//! Verifying sink: proves that frames arrived intact, in order, and how fast.

use anyhow::{bail, Result};
use gazeflow_node::{pattern, Event, InputMessage, Node};
use serde::{Deserialize, Serialize};
use std::io::Write;

#[derive(Deserialize)]
struct Params {
    check_content: bool,
    expect_frames: u64,
    width: u32,
    height: u32,
    report: String,
    min_fps: f64,
    digests: bool,
    arrivals: bool,
    pattern_sequence: String,
}

#[derive(Serialize, Default)]
struct Report {
    frames: u64,
    corrupt: u64,
    wrong_size: u64,
    gaps: u64,
    restarts_seen: u64,
    first_sequence: Option<u64>,
    last_sequence: Option<u64>,
    p50_us: f64,
    p99_us: f64,
    max_us: f64,
    /// Frames per second between the first and the last arrival (0 with fewer than 2 frames).
    fps: f64,
    /// Arrival of the first and last frame (ns, Unix epoch), for throughput.
    first_arrival_ns: u64,
    last_arrival_ns: u64,
    /// Payload bytes received.
    bytes: u64,
    /// Per frame, when asked: which source frame it was and an xxh3-64 digest of its payload
    /// (geometry and pixels), for comparing two runs byte for byte.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    digests: Vec<Digest>,
    /// Per frame, when asked: `[publish_ns, arrival_ns]` (the writer's send time, which keys
    /// the bridges' stage stamps, and this node's arrival), for a breakdown by stage.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    arrivals: Vec<[u64; 2]>,
}

#[derive(Serialize)]
struct Digest {
    source_sequence: u64,
    capture_ns: u64,
    xxh3: String,
}

impl Report {
    /// Counts one frame: order, arrival, size and (with `check_content`) its pixels.
    fn add(
        &mut self,
        msg: &InputMessage,
        p: &Params,
        by_source: bool,
        latencies_us: &mut Vec<f64>,
    ) {
        let seq = msg.header.sequence;
        match self.last_sequence {
            Some(last) if seq > last.saturating_add(1) => {
                self.gaps = self.gaps.saturating_add(seq - last - 1)
            }
            Some(last) if seq <= last => self.restarts_seen += 1,
            _ => {}
        }
        self.first_sequence.get_or_insert(seq);
        self.last_sequence = Some(seq);
        self.frames += 1;
        let now = gazeflow_node::msg::time::now_ns();
        if self.first_arrival_ns == 0 {
            self.first_arrival_ns = now;
        }
        self.last_arrival_ns = now;
        self.bytes += msg.payload().len() as u64;
        latencies_us.push(now.saturating_sub(msg.header.publish_ns) as f64 / 1e3);
        if p.arrivals {
            self.arrivals.push([msg.header.publish_ns, now]);
        }
        if p.digests {
            self.digests.push(Digest {
                source_sequence: msg.header.source_sequence,
                capture_ns: msg.header.capture_ns,
                xxh3: format!("{:016x}", xxhash_rust::xxh3::xxh3_64(msg.payload())),
            });
        }
        let (info, pixels) = match msg.image() {
            Ok(x) => x,
            Err(e) => {
                tracing::warn!("frame {seq}: {e}");
                self.corrupt += 1;
                return;
            }
        };
        if (p.width > 0 && info.width != p.width) || (p.height > 0 && info.height != p.height) {
            self.wrong_size += 1;
        }
        if p.check_content {
            let n = if by_source {
                msg.header.source_sequence
            } else {
                seq
            };
            if let Some(at) = pattern::first_mismatch(pixels, info.stride as usize, n) {
                tracing::warn!("frame {seq} differs from the pattern at byte {at}");
                self.corrupt += 1;
            }
        }
    }

    /// Latency percentiles and the rate, once every frame is in.
    fn finish(&mut self, mut latencies_us: Vec<f64>) {
        latencies_us.sort_by(f64::total_cmp);
        let pct = |q: f64| {
            latencies_us
                .get(((latencies_us.len() as f64 - 1.0) * q).round() as usize)
                .copied()
                .unwrap_or(0.0)
        };
        self.p50_us = pct(0.5);
        self.p99_us = pct(0.99);
        self.max_us = latencies_us.last().copied().unwrap_or(0.0);
        let span_s = self.last_arrival_ns.saturating_sub(self.first_arrival_ns) as f64 / 1e9;
        if self.frames >= 2 && span_s > 0.0 {
            self.fps = (self.frames - 1) as f64 / span_s;
        }
    }

    /// The run's verdict against the params.
    fn verdict(&self, p: &Params) -> Result<()> {
        if self.corrupt > 0 || self.wrong_size > 0 {
            bail!(
                "{} corrupt and {} wrongly sized frames",
                self.corrupt,
                self.wrong_size
            );
        }
        if p.min_fps > 0.0 && self.fps < p.min_fps {
            bail!(
                "frames arrived at {:.1} fps, below min_fps {}",
                self.fps,
                p.min_fps
            );
        }
        if p.expect_frames > 0 && self.frames != p.expect_frames {
            bail!("expected {} frames, got {}", p.expect_frames, self.frames);
        }
        Ok(())
    }
}

fn main() -> Result<()> {
    let mut node = Node::from_env(include_str!("../node.yaml"))?;
    let p: Params = node.params()?;
    let by_source = match p.pattern_sequence.as_str() {
        "own" => false,
        "source" => true,
        other => bail!("pattern_sequence must be own or source, not `{other}`"),
    };
    let mut r = Report::default();
    let mut latencies_us = Vec::new();
    // A lost control channel (the launcher killed) ends the stream like a stop: the report of
    // what was seen is written either way, then the error is returned.
    let mut ended = None;
    loop {
        let event = match node.recv() {
            Ok(Some(event)) => event,
            Ok(None) => break,
            Err(e) => {
                ended = Some(e);
                break;
            }
        };
        if let Event::Input(msg) = event {
            r.add(&msg, &p, by_source, &mut latencies_us);
        }
    }
    r.finish(latencies_us);
    let json = serde_json::to_string(&r)?;
    // The report file first: when the launcher was killed its log pipe is gone, and a line to
    // stdout can fail (it is not worth a panic).
    if !p.report.is_empty() {
        std::fs::write(&p.report, &json)?;
    }
    let _ = writeln!(std::io::stdout().lock(), "frame-check: {json}");
    if let Some(e) = ended {
        return Err(e.into());
    }
    r.verdict(&p)
}
