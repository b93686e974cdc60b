//! What [`crate::Node::recv`] hands a node.

use crate::output::Lineage;
use gazeflow_msg::{
    FrameInfo, Header, ImageView, PayloadError, PixelEncoding, FRAME_INFO_LEN, HEADER_LEN,
};
use gazeflow_transport::ReceivedSample;
use std::rc::Rc;

/// One thing that happened.
#[derive(Debug)]
pub enum Event {
    /// A message arrived on an input.
    Input(InputMessage),
    /// A built-in timer input fired.
    Tick {
        /// Input name.
        input: Rc<str>,
        /// Ticks skipped because the node was too slow for the timer.
        missed: u64,
    },
    /// The node feeding this input finished and everything it sent was handed over.
    InputClosed {
        /// Input name.
        input: Rc<str>,
    },
}

/// A received message, still in shared memory; dropping it releases the buffer.
pub struct InputMessage {
    /// Input it arrived on.
    pub input: Rc<str>,
    /// Its validated header.
    pub header: Header,
    pub(crate) sample: ReceivedSample,
}

impl std::fmt::Debug for InputMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InputMessage")
            .field("input", &self.input)
            .field("header", &self.header)
            .finish_non_exhaustive()
    }
}

impl InputMessage {
    /// The payload bytes after the header (borrowed from shared memory).
    pub fn payload(&self) -> &[u8] {
        let bytes = self.sample.bytes();
        &bytes[HEADER_LEN..HEADER_LEN + self.header.payload_len as usize]
    }

    /// The whole message as sent, header included (a bridge forwards it as it is).
    pub fn bytes(&self) -> &[u8] {
        &self.sample.bytes()[..HEADER_LEN + self.header.payload_len as usize]
    }

    /// The sample itself, to hand to another thread (a bridge lends it to zenoh without
    /// copying); the writer's slot stays taken until it is dropped, and a reader holds at most
    /// [`gazeflow_transport::MAX_BORROWED`] at once, this one included.
    pub fn into_sample(self) -> ReceivedSample {
        self.sample
    }

    /// The payload as an image: geometry and pixel bytes.
    pub fn image(&self) -> Result<(FrameInfo, &[u8]), PayloadError> {
        let p = self.payload();
        let info = FrameInfo::read_from(p)?;
        Ok((info, &p[FRAME_INFO_LEN..info.payload_len()]))
    }

    /// The payload as an image of `encoding`, its geometry checked; the reason for a person
    /// (for the node's warning) when it is another encoding or malformed.
    pub fn image_view(&self, encoding: PixelEncoding) -> Result<ImageView<'_>, String> {
        let (info, px) = self.image().map_err(|e| e.to_string())?;
        ImageView::of_encoding(&info, px, encoding)
    }

    /// Lineage to pass on to messages derived from this one.
    pub fn lineage(&self) -> Lineage {
        Lineage {
            capture_ns: self.header.capture_ns,
            source_sequence: self.header.source_sequence,
        }
    }

    /// Nanoseconds from the writer's send to now.
    pub fn transport_latency_ns(&self) -> u64 {
        gazeflow_msg::time::now_ns().saturating_sub(self.header.publish_ns)
    }
}
