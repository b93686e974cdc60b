//! Writing messages: the header is filled by the SDK, the payload in place by the node.

use crate::error::NodeError;
use crate::stats::OutputCounters;
use gazeflow_msg::{FrameInfo, Header, MessageKind, HEADER_LEN};
use gazeflow_transport::Publisher;
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// Which source frame a message derives from: copied from the input that caused it, so the
/// logger can compute end-to-end latency. `Lineage::default()` on a source means "a new
/// source frame, captured now".
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Lineage {
    /// Capture time of the source frame (ns, Unix epoch); 0 = now.
    pub capture_ns: u64,
    /// Sequence of the source frame.
    pub source_sequence: u64,
}

/// One output port of this node.
pub struct Output {
    name: String,
    kind: MessageKind,
    producer: String,
    publisher: Publisher,
    sequence: u64,
    counters: Arc<OutputCounters>,
    reporter: Option<Arc<crate::control::Reporter>>,
}

impl Drop for Output {
    fn drop(&mut self) {
        // iceoryx2 discards queued samples of a writer that goes away: let readers drain first.
        if let Some(r) = &self.reporter {
            r.drain(&self.name, self.sequence);
        }
    }
}

impl std::fmt::Debug for Output {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Output")
            .field("name", &self.name)
            .field("kind", &self.kind)
            .field("sequence", &self.sequence)
            .finish_non_exhaustive()
    }
}

impl Output {
    pub(crate) fn new(
        name: String,
        kind: MessageKind,
        producer: String,
        publisher: Publisher,
        counters: Arc<OutputCounters>,
    ) -> Self {
        Self {
            name,
            kind,
            producer,
            publisher,
            sequence: 0,
            counters,
            reporter: None,
        }
    }

    pub(crate) fn set_reporter(&mut self, reporter: Option<Arc<crate::control::Reporter>>) {
        self.reporter = reporter;
    }

    /// The output's name in the graph.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Readers currently subscribed to this output (for tools and tests that start processes
    /// without the launcher's barrier).
    pub fn reader_count(&self) -> usize {
        self.publisher.reader_count()
    }

    /// The message kind this output sends (from the node's manifest).
    pub fn kind(&self) -> MessageKind {
        self.kind
    }

    /// Sequence number the next message will carry.
    pub fn next_sequence(&self) -> u64 {
        self.sequence
    }

    /// Loans `payload_len` bytes in shared memory, lets `fill` write the payload in place, then
    /// sends. This is the zero-copy path: nothing is copied after `fill`.
    pub fn send_with(
        &mut self,
        payload_len: usize,
        lineage: Lineage,
        fill: impl FnOnce(&mut [u8]),
    ) -> Result<(), NodeError> {
        match self.try_send_with(payload_len, lineage, |out| {
            fill(out);
            Ok::<(), std::convert::Infallible>(())
        })? {
            Ok(()) => Ok(()),
            Err(never) => match never {},
        }
    }

    /// Like [`Output::send_with`], but `fill` may fail (a decoder hitting a corrupt file): then
    /// the loan goes back unsent and the error is returned inside `Ok`, so a reader never sees
    /// a half-written message.
    pub fn try_send_with<E>(
        &mut self,
        payload_len: usize,
        lineage: Lineage,
        fill: impl FnOnce(&mut [u8]) -> Result<(), E>,
    ) -> Result<Result<(), E>, NodeError> {
        let mut header = Header::new(self.kind, &self.producer);
        header.sequence = self.sequence;
        header.capture_ns = lineage.capture_ns;
        header.source_sequence = lineage.source_sequence;
        // Stamped once the payload is written, so latency counts from the send.
        self.fill_and_send(header, payload_len, fill, |h| {
            h.publish_ns = gazeflow_msg::time::now_ns();
            if lineage.capture_ns == 0 {
                h.capture_ns = h.publish_ns;
                h.source_sequence = h.sequence;
            }
        })
    }

    /// Sends a message another machine's writer made, keeping its header (sequence, times,
    /// lineage, producer) so readers count gaps and latency end to end; only `payload_len`
    /// is the given one. `fill` writes the payload in place, as in [`Output::try_send_with`].
    pub fn try_forward_with<E>(
        &mut self,
        header: &Header,
        payload_len: usize,
        fill: impl FnOnce(&mut [u8]) -> Result<(), E>,
    ) -> Result<Result<(), E>, NodeError> {
        self.fill_and_send(*header, payload_len, fill, |_| {})
    }

    /// Loans, lets `fill` write the payload, lets `stamp` finish the header, then writes it
    /// (with `payload_len`) and sends; the next sequence follows the header's.
    fn fill_and_send<E>(
        &mut self,
        mut header: Header,
        payload_len: usize,
        fill: impl FnOnce(&mut [u8]) -> Result<(), E>,
        stamp: impl FnOnce(&mut Header),
    ) -> Result<Result<(), E>, NodeError> {
        let mut sample = self.publisher.loan(HEADER_LEN + payload_len)?;
        let bytes = sample.bytes_mut();
        if let Err(e) = fill(&mut bytes[HEADER_LEN..]) {
            return Ok(Err(e));
        }
        stamp(&mut header);
        header.payload_len = payload_len as u32;
        header.write_to(bytes);
        sample.send()?;
        self.sequence = header.sequence.saturating_add(1);
        self.counters.sent.fetch_add(1, Ordering::Relaxed);
        self.counters
            .bytes
            .fetch_add((HEADER_LEN + payload_len) as u64, Ordering::Relaxed);
        Ok(Ok(()))
    }

    /// Tells the launcher this output's stream ended (its remote writer finished), so the
    /// readers here end their inputs once drained, as they would for a local writer.
    pub fn close(&mut self) {
        if let Some(r) = &self.reporter {
            r.output_closed(&self.name);
        }
    }

    /// [`Output::try_send_with`] for images: geometry first, then `fill` writes the pixels.
    pub fn try_send_image<E>(
        &mut self,
        info: FrameInfo,
        lineage: Lineage,
        fill: impl FnOnce(&mut [u8]) -> Result<(), E>,
    ) -> Result<Result<(), E>, NodeError> {
        self.try_send_with(info.payload_len(), lineage, |out| {
            info.write_to(out);
            fill(&mut out[gazeflow_msg::FRAME_INFO_LEN..])
        })
    }

    /// Sends a copy of `payload` (for small messages).
    pub fn send(&mut self, payload: &[u8], lineage: Lineage) -> Result<(), NodeError> {
        self.send_with(payload.len(), lineage, |out| out.copy_from_slice(payload))
    }

    /// Sends an image: writes its geometry, then lets `fill` write `info.pixel_bytes()` bytes of
    /// pixels straight into shared memory (a camera decodes into it).
    pub fn send_image(
        &mut self,
        info: FrameInfo,
        lineage: Lineage,
        fill: impl FnOnce(&mut [u8]),
    ) -> Result<(), NodeError> {
        self.send_with(info.payload_len(), lineage, |out| {
            info.write_to(out);
            fill(&mut out[gazeflow_msg::FRAME_INFO_LEN..]);
        })
    }
}
