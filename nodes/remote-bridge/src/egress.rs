//! Streams leaving this machine: each bridge input is a local output some node elsewhere
//! reads. One pass over shared memory packs the message into the wire buffer (a copy for raw,
//! the codec's output otherwise); zenoh sends that buffer without copying it again.

use anyhow::{anyhow, Result};
use gazeflow_graph::remote::{EgressEdge, Reliability};
use gazeflow_remote::codec;
use gazeflow_remote::wire::Attachment;
use gazeflow_remote::zenoh::bytes::ZBytes;
use gazeflow_remote::zenoh::pubsub::Publisher;
use gazeflow_remote::zenoh::qos::{CongestionControl, Priority};
use gazeflow_remote::zenoh::{Session, Wait};

/// One outgoing stream.
pub struct Egress {
    /// Its plan.
    pub edge: EgressEdge,
    publisher: Publisher<'static>,
    session: Session,
    priority: Priority,
    /// Messages accepted so far (the next one's link sequence).
    link_seq: u64,
    /// The end was sent.
    pub ended: bool,
    /// Messages that could not be packed (counted, never sent half).
    pub failed: u64,
}

impl Egress {
    /// Declares the stream's publisher: latest-wins edges drop under congestion, reliable
    /// ones block; images are batched, small messages go out at once.
    pub fn declare(session: &Session, edge: EgressEdge) -> Result<Self> {
        let image = matches!(edge.kind.as_str(), "frame" | "attention_map");
        let priority = if image {
            Priority::Data
        } else {
            Priority::InteractiveHigh
        };
        let publisher = session
            .declare_publisher(edge.key.clone())
            .congestion_control(match edge.reliability {
                Reliability::Latest => CongestionControl::Drop,
                Reliability::Reliable => CongestionControl::Block,
            })
            .priority(priority)
            .express(!image)
            .wait()
            .map_err(|e| anyhow!("cannot publish {}: {e}", edge.key))?;
        Ok(Self {
            edge,
            publisher,
            session: session.clone(),
            priority,
            link_seq: 0,
            ended: false,
            failed: 0,
        })
    }

    /// Whether some subscriber elsewhere listens.
    pub fn matched(&self) -> bool {
        self.publisher
            .matching_status()
            .wait()
            .map(|m| m.matching())
            .unwrap_or(false)
    }

    /// Packs and sends one message (header + payload as in shared memory).
    pub fn send(&mut self, message: &[u8]) -> Result<()> {
        let seq = self.link_seq;
        self.link_seq += 1;
        let (used, wire) = match codec::encode(self.edge.codec, message) {
            Ok(x) => x,
            Err(e) => {
                self.failed += 1;
                return Err(anyhow!("{}: {e}", self.edge.input));
            }
        };
        let att = Attachment {
            codec: used.id(),
            end: false,
            link_seq: seq,
        };
        self.publisher
            .put(ZBytes::from(wire))
            .attachment(ZBytes::from(att.to_bytes().to_vec()))
            .wait()
            .map_err(|e| anyhow!("{}: {e}", self.edge.key))
    }

    /// Tells the readers elsewhere that the writer finished (always sent reliably).
    pub fn end(&mut self) -> Result<()> {
        if self.ended {
            return Ok(());
        }
        self.ended = true;
        let att = Attachment {
            codec: 0,
            end: true,
            link_seq: self.link_seq,
        };
        // Through the session, so it blocks even on a latest-wins stream; same key and priority,
        // so it stays behind the stream's last message.
        self.session
            .put(self.edge.key.clone(), ZBytes::from(Vec::new()))
            .attachment(ZBytes::from(att.to_bytes().to_vec()))
            .congestion_control(CongestionControl::Block)
            .priority(self.priority)
            .wait()
            .map_err(|e| anyhow!("{}: {e}", self.edge.key))
    }
}
