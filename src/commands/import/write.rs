//! The imported recording: the topics a live graph's logger would write for the same drive
//! (`camera/frame`, `camera/scene`, `camera/gaze`, `projector/points`, `heatmap/attention`) and
//! the driver's commands on `car/expert`, each message with the lineage of the car frame (or
//! scene frame) it belongs to, so training and replay treat it like any recording.

use anyhow::Result;
use gazeflow_msg::{
    DriveCommand, FrameInfo, GazePoint, Header, MessageKind, PixelEncoding, FRAME_INFO_LEN,
};
use gazeflow_record::{ImageCodec, RecordOptions, Recorder, TopicId};
use std::collections::BTreeMap;
use std::path::Path;

/// Which topic a message goes to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Out {
    /// Car frames.
    Frame,
    /// The glasses' scene frames.
    Scene,
    /// Gaze samples in scene pixels.
    Gaze,
    /// Gaze per car frame in car pixels.
    Points,
    /// The attention map per car frame.
    Attention,
    /// The driver's command per car frame.
    Expert,
}

impl Out {
    fn topic(self) -> (&'static str, &'static str, MessageKind) {
        match self {
            Out::Frame => ("camera", "frame", MessageKind::Frame),
            Out::Scene => ("camera", "scene", MessageKind::Frame),
            Out::Gaze => ("camera", "gaze", MessageKind::GazePoints),
            Out::Points => ("projector", "points", MessageKind::GazePoints),
            Out::Attention => ("heatmap", "attention", MessageKind::AttentionMap),
            Out::Expert => ("car", "expert", MessageKind::DriveCommand),
        }
    }
}

/// A message's lineage: the car frame (or scene frame) it belongs to.
#[derive(Debug, Clone, Copy)]
pub struct Of {
    /// That frame's sequence number.
    pub sequence: u64,
    /// Its capture time (ns).
    pub capture_ns: u64,
}

/// Writes one section's recording.
pub struct Writer {
    rec: Recorder,
    topics: Vec<(Out, TopicId, u64)>,
    buf: Vec<u8>,
}

impl Writer {
    /// Creates the file with the topics in `outs`; images stored with `codec`.
    pub fn create(path: &Path, outs: &[Out], codec: ImageCodec) -> Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let mut rec = Recorder::create(path, &RecordOptions::default())?;
        let mut topics = Vec::new();
        for &o in outs {
            let (node, output, kind) = o.topic();
            let c = if kind == MessageKind::Frame {
                codec
            } else {
                ImageCodec::Raw
            };
            let id = rec.add_topic_as(&format!("{node}/{output}"), kind, c)?;
            topics.push((o, id, 0));
        }
        Ok(Self {
            rec,
            topics,
            buf: Vec::new(),
        })
    }

    fn put(&mut self, out: Out, of: Of, payload_len: usize) -> Result<u64> {
        let Some(slot) = self.topics.iter_mut().find(|(o, _, _)| *o == out) else {
            return Ok(0);
        };
        let (node, _, kind) = out.topic();
        let mut h = Header::new(kind, node);
        h.sequence = slot.2;
        h.capture_ns = of.capture_ns;
        h.source_sequence = of.sequence;
        h.publish_ns = of.capture_ns;
        h.payload_len = payload_len as u32;
        slot.2 += 1;
        let id = slot.1;
        let buf = std::mem::take(&mut self.buf);
        let r = self.rec.write(id, of.capture_ns, &h, &buf[..payload_len]);
        self.buf = buf;
        r?;
        Ok(h.sequence)
    }

    /// An RGB8 frame (car or scene); returns its sequence number on its topic.
    pub fn image(&mut self, out: Out, of: Of, w: u32, h: u32, rgb: &[u8]) -> Result<u64> {
        self.pixels(out, of, FrameInfo::packed(w, h, PixelEncoding::Rgb8), rgb)
    }

    /// A mono8 attention map.
    pub fn attention(
        &mut self,
        of: Of,
        w: u32,
        h: u32,
        write: impl FnOnce(&mut [u8]),
    ) -> Result<()> {
        let info = FrameInfo::packed(w, h, PixelEncoding::Mono8);
        self.buf.resize(info.payload_len(), 0);
        info.write_to(&mut self.buf);
        write(&mut self.buf[FRAME_INFO_LEN..]);
        self.put(Out::Attention, of, info.payload_len()).map(|_| ())
    }

    fn pixels(&mut self, out: Out, of: Of, info: FrameInfo, px: &[u8]) -> Result<u64> {
        self.buf.resize(info.payload_len(), 0);
        info.write_to(&mut self.buf);
        self.buf[FRAME_INFO_LEN..].copy_from_slice(px);
        self.put(out, of, info.payload_len())
    }

    /// Gaze points (scene pixels on `Gaze`, car pixels on `Points`).
    pub fn gaze(&mut self, out: Out, of: Of, points: &[GazePoint]) -> Result<()> {
        self.buf = GazePoint::encode_list(points);
        let n = self.buf.len();
        self.put(out, of, n).map(|_| ())
    }

    /// The driver's command for a car frame.
    pub fn command(&mut self, of: Of, c: DriveCommand) -> Result<()> {
        self.buf.clear();
        self.buf.extend_from_slice(&c.encode());
        let n = self.buf.len();
        self.put(Out::Expert, of, n).map(|_| ())
    }

    /// Writes the facts of the import as metadata `gazeflow.import` and closes the file.
    pub fn finish(mut self, facts: BTreeMap<String, String>) -> Result<()> {
        self.rec.metadata("gazeflow.import", facts)?;
        self.rec.finish()?;
        Ok(())
    }
}
