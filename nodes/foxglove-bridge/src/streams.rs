//! One Foxglove channel per input, each with a one-message slot: the receiving thread puts the
//! newest message there (only while some client subscribes), the sending thread takes it,
//! encodes it and hands it to the SDK's server. A slow encoder or client therefore skips to the
//! newest message and never holds a producer's shared memory.

use crate::look::Look;
use anyhow::Result;
use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};
use foxglove::{ChannelBuilder, PartialMetadata, RawChannel, Schema};
use gazeflow_msg::{time::now_ns, Header, MessageKind};
use gazeflow_record::schema::{self, KIND_KEY, SOURCE_KEY};
use gazeflow_record::ImageCodec;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// An input of the node: its name, the output it reads (`node/output`, the topic) and kind.
pub struct Input {
    /// Input name in the graph.
    pub name: String,
    /// Topic: the source output, as the logger names it.
    pub topic: String,
    /// Message kind.
    pub kind: MessageKind,
}

/// Per-channel counters (shown on the health channel and in the final line).
#[derive(Default)]
pub struct Counts {
    /// Messages that arrived.
    pub received: AtomicU64,
    /// Arrived while no client subscribed: not copied.
    pub unwatched: AtomicU64,
    /// Replaced in the slot by a newer one before the encoder took it.
    pub replaced: AtomicU64,
    /// Encoded and handed to the server.
    pub sent: AtomicU64,
    /// Could not be encoded (a payload that does not fit its kind).
    pub failed: AtomicU64,
}

struct Pending {
    header: Header,
    payload: Vec<u8>,
}

/// One channel.
pub struct Stream {
    /// The input it serves.
    pub input: Input,
    channel: Arc<RawChannel>,
    slot: Mutex<Option<Pending>>,
    /// Its counters.
    pub counts: Counts,
}

/// Every channel, and the wake-up from the receiving to the sending thread.
pub struct Streams {
    list: Vec<Stream>,
    wake_tx: Sender<()>,
    wake_rx: Receiver<()>,
    spare: Mutex<Vec<Vec<u8>>>,
}

impl Streams {
    /// Advertises one channel per input, with the schema the logger writes for its kind when
    /// images use `codec`.
    pub fn advertise(inputs: Vec<Input>, codec: ImageCodec) -> Result<Self> {
        let mut list = Vec::with_capacity(inputs.len());
        for input in inputs {
            let spec = schema::for_kind_as(input.kind, codec);
            let channel = ChannelBuilder::new(&input.topic)
                .schema(Schema::new(spec.name, spec.encoding, spec.data))
                .message_encoding(spec.message_encoding)
                .add_metadata(KIND_KEY, input.kind.name())
                .add_metadata(SOURCE_KEY, &input.topic)
                .build_raw()?;
            list.push(Stream {
                input,
                channel,
                slot: Mutex::new(None),
                counts: Counts::default(),
            });
        }
        let (wake_tx, wake_rx) = crossbeam_channel::bounded(1);
        Ok(Self {
            list,
            wake_tx,
            wake_rx,
            spare: Mutex::new(Vec::new()),
        })
    }

    /// The channels.
    pub fn list(&self) -> &[Stream] {
        &self.list
    }

    /// A message arrived on channel `i`: copied into its slot if someone watches.
    pub fn offer(&self, i: usize, header: &Header, payload: &[u8]) {
        let Some(s) = self.list.get(i) else { return };
        s.counts.received.fetch_add(1, Ordering::Relaxed);
        if !s.channel.has_sinks() {
            s.counts.unwatched.fetch_add(1, Ordering::Relaxed);
            return;
        }
        let Ok(mut slot) = s.slot.lock() else { return };
        let mut buf = match slot.take() {
            Some(old) => {
                s.counts.replaced.fetch_add(1, Ordering::Relaxed);
                old.payload
            }
            None => self
                .spare
                .lock()
                .ok()
                .and_then(|mut v| v.pop())
                .unwrap_or_default(),
        };
        buf.clear();
        buf.extend_from_slice(payload);
        *slot = Some(Pending {
            header: *header,
            payload: buf,
        });
        drop(slot);
        let _ = self.wake_tx.try_send(());
    }

    /// The sending thread: encodes and sends what the slots hold until `done` is set and
    /// every slot is empty.
    pub fn send_loop(&self, look: &mut Look, done: &AtomicBool) {
        let mut out = Vec::new();
        loop {
            match self.wake_rx.recv_timeout(Duration::from_millis(100)) {
                Ok(()) | Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
            let mut any = false;
            for s in &self.list {
                let taken = s.slot.lock().ok().and_then(|mut slot| slot.take());
                let Some(p) = taken else { continue };
                any = true;
                match look.encode(&p.header, &p.payload, &mut out) {
                    Ok(()) => {
                        s.channel
                            .log_with_meta(&out, PartialMetadata::with_log_time(now_ns()));
                        s.counts.sent.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(e) => {
                        if s.counts.failed.fetch_add(1, Ordering::Relaxed) == 0 {
                            tracing::warn!("{}: cannot encode a message: {e:#}", s.input.topic);
                        }
                    }
                }
                if let Ok(mut spare) = self.spare.lock() {
                    if spare.len() < self.list.len() {
                        spare.push(p.payload);
                    }
                }
            }
            if !any && done.load(Ordering::Relaxed) {
                return;
            }
        }
    }

    /// Per-channel counters as JSON (for the health channel).
    pub fn counts_json(&self) -> serde_json::Value {
        let mut map = serde_json::Map::new();
        for s in &self.list {
            let c = &s.counts;
            let get = |a: &AtomicU64| a.load(Ordering::Relaxed);
            map.insert(
                s.input.topic.clone(),
                serde_json::json!({
                    "received": get(&c.received),
                    "unwatched": get(&c.unwatched),
                    "replaced": get(&c.replaced),
                    "sent": get(&c.sent),
                    "failed": get(&c.failed),
                    "subscribed": s.channel.has_sinks(),
                }),
            );
        }
        serde_json::Value::Object(map)
    }
}
