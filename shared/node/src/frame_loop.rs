//! The loop every model node runs (attention inference, detector, policy): read everything
//! already queued, then run the model on the newest frame (or on every frame in order, for a
//! lockstep closed loop), paired with its companion (an attention map, attention points) when
//! the model needs one; count what was received, processed, skipped and rejected; print a
//! status line every few seconds and at the end. One loop, so the three nodes behave and
//! report alike, and a fourth model node only writes what it does with a frame.

use crate::pairing::{Dropped, Pairing, MAX_PENDING};
use crate::timing::Latencies;
use crate::{Event, InputMessage, Lineage, Node, NodeError};
use gazeflow_msg::{ImageView, PixelEncoding};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// What a model node counts of its frames.
#[derive(Debug, Default)]
pub struct FrameCounts {
    /// Frames that arrived.
    pub received: u64,
    /// Frames the model ran on and whose result was sent.
    pub processed: u64,
    /// Frames replaced by a newer one before the model got to them.
    pub skipped: u64,
    /// Frames, companions and results refused (malformed, wrong encoding, model errors).
    pub rejected: u64,
    /// Model times of the processed frames.
    pub infer: Latencies,
}

impl FrameCounts {
    /// "N frames received, M `results` (R per s), S skipped for newer ones": the status line's
    /// start, the same in every model node (tests and users read it).
    pub fn head(&self, since: Instant, results: &str, dropped: Dropped) -> String {
        format!(
            "{} frames received, {} {results} ({:.2} per s), {} skipped for newer ones",
            self.received,
            self.processed,
            self.processed as f64 / since.elapsed().as_secs_f64().max(1e-9),
            self.skipped + dropped.for_newer,
        )
    }

    /// "N without their `companion` in time, S stray `companions`, R rejected": what a node
    /// that pairs frames adds after [`FrameCounts::head`].
    pub fn paired(&self, dropped: Dropped, companion: &str, companions: &str) -> String {
        format!(
            "{} without their {companion} in time, {} stray {companions}, {} rejected",
            dropped.unpaired, dropped.stray, self.rejected
        )
    }

    /// Counts a refused message and says why in the log.
    pub fn reject(&mut self, what: &str, sequence: u64, why: &dyn std::fmt::Display) {
        self.rejected += 1;
        tracing::warn!("{what} {sequence} rejected: {why}");
    }
}

/// A frame copied out of shared memory (rows packed) while it waits for its companion or its
/// turn.
#[derive(Debug, Clone)]
pub struct OwnedFrame {
    pixels: Vec<u8>,
    width: usize,
    height: usize,
    bytes_per_pixel: usize,
    /// Lineage to pass on to the result.
    pub lineage: Lineage,
}

impl OwnedFrame {
    /// The message's image, if it is `encoding`, copied once with its rows packed; the reason
    /// for the log otherwise.
    pub fn copy_of(msg: &InputMessage, encoding: PixelEncoding) -> Result<Self, String> {
        let view = msg.image_view(encoding)?;
        Ok(Self {
            pixels: view.to_packed().into_owned(),
            width: view.width(),
            height: view.height(),
            bytes_per_pixel: view.bytes_per_pixel(),
            lineage: msg.lineage(),
        })
    }

    /// The packed pixels (a map that waits as a companion needs no more).
    pub fn into_pixels(self) -> Vec<u8> {
        self.pixels
    }

    /// The frame as a view.
    pub fn view(&self) -> ImageView<'_> {
        ImageView::packed(
            &self.pixels,
            (self.width, self.height),
            self.bytes_per_pixel,
        )
        .expect("an owned frame was packed from a valid view")
    }
}

/// Frames waiting for the model: alone (the newest, or every one in order), or waiting for
/// their companion in a [`Pairing`].
pub struct FrameQueue<F, C> {
    pairing: Option<Pairing<F, C>>,
    frames: VecDeque<F>,
    every_frame: bool,
}

impl<F, C> FrameQueue<F, C> {
    /// Frames that need no companion; `every_frame` keeps every one in order (up to
    /// [`MAX_PENDING`]), else only the newest.
    pub fn alone(every_frame: bool) -> Self {
        Self {
            pairing: None,
            frames: VecDeque::new(),
            every_frame,
        }
    }

    /// Frames that wait up to `wait` for their companion.
    pub fn paired(wait: Duration, every_frame: bool) -> Self {
        Self {
            pairing: Some(Pairing::new(wait)),
            frames: VecDeque::new(),
            every_frame,
        }
    }

    /// Whether frames wait for a companion.
    pub fn is_paired(&self) -> bool {
        self.pairing.is_some()
    }

    /// A frame arrived (its source sequence `seq`); a frame alone replaces the waiting one
    /// unless every frame is kept.
    pub fn frame(&mut self, seq: u64, frame: F, counts: &mut FrameCounts) {
        if let Some(p) = &mut self.pairing {
            p.frame(seq, frame, Instant::now());
            return;
        }
        if !self.every_frame || self.frames.len() >= MAX_PENDING {
            counts.skipped += self.frames.len() as u64;
            self.frames.clear();
        }
        self.frames.push_back(frame);
    }

    /// A companion arrived (dropped as stray when frames need none).
    pub fn companion(&mut self, seq: u64, companion: C) {
        if let Some(p) = &mut self.pairing {
            p.companion(seq, companion);
        }
    }

    /// The next frame to run the model on, with its companion when frames are paired.
    pub fn take_next(&mut self) -> Option<(F, Option<C>)> {
        let Some(p) = &mut self.pairing else {
            return self.frames.pop_front().map(|f| (f, None));
        };
        p.expire(Instant::now());
        let ready = if self.every_frame {
            p.take_oldest_ready()
        } else {
            p.take_ready()
        };
        ready.map(|(_, f, c)| (f, Some(c)))
    }

    /// Whether no frame alone waits (frames still waiting for a companion are given up when
    /// the inputs end: their companions will not come).
    pub fn is_idle(&self) -> bool {
        self.frames.is_empty()
    }

    /// What pairing dropped so far.
    pub fn dropped(&self) -> Dropped {
        self.pairing.as_ref().map(|p| p.dropped).unwrap_or_default()
    }

    /// How long the loop may sleep once everything queued was read: until the oldest paired
    /// frame gives up on its companion, else a tenth of a second.
    fn sleep(&self) -> Duration {
        self.pairing
            .as_ref()
            .and_then(Pairing::next_deadline)
            .map_or(Duration::from_millis(100), |d| {
                d.saturating_duration_since(Instant::now())
            })
    }
}

/// Files a message the way the detector and the policy do: one on the `frame` input is an RGB8
/// frame, copied (counted received); any other, when frames wait for a companion, is read by
/// `companion` (a `what` for the log: "map", "points"); what cannot be read is rejected.
pub fn file_frame_or<C>(
    msg: InputMessage,
    queue: &mut FrameQueue<OwnedFrame, C>,
    counts: &mut FrameCounts,
    what: &str,
    companion: impl FnOnce(&InputMessage) -> Result<C, String>,
) {
    let seq = msg.header.source_sequence;
    if &*msg.input == "frame" {
        counts.received += 1;
        match OwnedFrame::copy_of(&msg, PixelEncoding::Rgb8) {
            Ok(f) => queue.frame(seq, f, counts),
            Err(e) => counts.reject("frame", msg.header.sequence, &e),
        }
    } else if queue.is_paired() {
        match companion(&msg) {
            Ok(c) => queue.companion(seq, c),
            Err(e) => counts.reject(what, msg.header.sequence, &e),
        }
    }
}

/// What a model node does with its messages; [`run`] calls it.
pub trait FrameModel {
    /// What waits in the queue (a copied frame, or the message itself).
    type Frame;
    /// What a frame waits for (none: `()`).
    type Companion;
    /// Files an arriving message into the queue (a frame or a companion), or rejects it.
    fn file(
        &mut self,
        msg: InputMessage,
        queue: &mut FrameQueue<Self::Frame, Self::Companion>,
        counts: &mut FrameCounts,
    );
    /// Runs the model on a frame and sends its result (counting it processed), or rejects the
    /// frame; an error stops the node (an output that cannot be written).
    fn process(
        &mut self,
        frame: Self::Frame,
        companion: Option<Self::Companion>,
        counts: &mut FrameCounts,
    ) -> Result<(), NodeError>;
    /// The status line.
    fn line(&self, counts: &FrameCounts, since: Instant, dropped: Dropped) -> String;
}

/// Runs `model` until every input has ended (or a stop is asked), a status line every
/// `report_every` and one at the end. Everything already queued is read before the model
/// runs, so the newest frame (or the newest frame with its companion) is the one processed.
pub fn run<M: FrameModel>(
    node: &mut Node,
    model: &mut M,
    mut queue: FrameQueue<M::Frame, M::Companion>,
    report_every: Option<Duration>,
) -> Result<FrameCounts, NodeError> {
    let mut counts = FrameCounts::default();
    let start = Instant::now();
    let mut last = Instant::now();
    let mut drained = false;
    loop {
        let timeout = if drained {
            queue.sleep()
        } else {
            Duration::ZERO
        };
        match node.recv_timeout(timeout)? {
            Some(Event::Input(msg)) => {
                drained = false;
                model.file(msg, &mut queue, &mut counts);
            }
            Some(_) => drained = false,
            None if node.is_finished() && queue.is_idle() => break,
            None => {
                drained = true;
                if let Some((frame, companion)) = queue.take_next() {
                    model.process(frame, companion, &mut counts)?;
                    drained = false;
                }
            }
        }
        if report_every.is_some_and(|d| last.elapsed() >= d) {
            last = Instant::now();
            tracing::info!("{}", model.line(&counts, start, queue.dropped()));
        }
    }
    tracing::info!("{}", model.line(&counts, start, queue.dropped()));
    Ok(counts)
}

/// `report_secs` of a node's params as the status line's period (0 or less: only at the end).
pub fn report_period(report_secs: f64) -> Option<Duration> {
    (report_secs.is_finite() && report_secs > 0.0).then(|| Duration::from_secs_f64(report_secs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_queue_alone_keeps_the_newest_or_every_frame() {
        let mut counts = FrameCounts::default();
        let mut newest: FrameQueue<u32, ()> = FrameQueue::alone(false);
        for f in 0..3 {
            newest.frame(f as u64, f, &mut counts);
        }
        assert_eq!(counts.skipped, 2);
        assert_eq!(newest.take_next(), Some((2, None)));
        assert!(newest.is_idle());
        let mut every: FrameQueue<u32, ()> = FrameQueue::alone(true);
        for f in 0..3 {
            every.frame(f as u64, f, &mut counts);
        }
        assert_eq!(
            counts.skipped, 2,
            "nothing skipped when every frame is kept"
        );
        let order: Vec<u32> = std::iter::from_fn(|| every.take_next().map(|(f, _)| f)).collect();
        assert_eq!(order, [0, 1, 2]);
    }

    #[test]
    fn a_paired_queue_gives_a_frame_only_with_its_companion() {
        let mut counts = FrameCounts::default();
        let mut q: FrameQueue<&str, u8> = FrameQueue::paired(Duration::from_secs(5), false);
        q.frame(1, "a", &mut counts);
        q.frame(2, "b", &mut counts);
        assert_eq!(q.take_next(), None, "no companion yet");
        assert!(
            q.is_idle(),
            "frames waiting for a companion do not hold the end"
        );
        q.companion(2, 20);
        assert_eq!(q.take_next(), Some(("b", Some(20))));
        assert_eq!(q.dropped().for_newer, 1, "the older frame");
        assert!(q.is_paired());
    }

    #[test]
    fn the_report_period_is_off_for_nonsense() {
        assert_eq!(report_period(0.0), None);
        assert_eq!(report_period(-1.0), None);
        assert_eq!(report_period(f64::NAN), None);
        assert_eq!(report_period(2.0), Some(Duration::from_secs(2)));
    }
}
