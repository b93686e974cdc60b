//! Streams arriving from other machines. zenoh's callback only queues the sample and wakes
//! the main thread, which owns the shared-memory ports: it checks the attachment and header,
//! then unpacks straight into a loan (one copy for raw, one decode otherwise) and publishes it
//! with the writer's own header, under the writer's own service name.

use crate::stamps::{self, Stage};
use anyhow::{anyhow, Result};
use gazeflow_graph::remote::{IngressEdge, Reliability};
use gazeflow_msg::time::now_ns;
use gazeflow_msg::validate::{check_payload, check_times};
use gazeflow_msg::{MessageKind, HEADER_LEN};
use gazeflow_node::{LinkCounter, Output, Waker};
use gazeflow_remote::codec;
use gazeflow_remote::wire::Attachment;
use gazeflow_remote::zenoh::bytes::ZBytes;
use gazeflow_remote::zenoh::pubsub::Subscriber;
use gazeflow_remote::zenoh::sample::Sample;
use gazeflow_remote::zenoh::{Session, Wait};
use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// Samples a latest-wins stream keeps while the main thread is busy (older ones are replaced,
/// and counted as lost by the link sequence).
const LATEST_QUEUE: usize = 2;
/// Samples a reliable stream queues before zenoh's receive thread waits (back-pressure).
const RELIABLE_QUEUE: usize = 64;

/// Samples waiting for the main thread, per stream, each with its arrival (ns).
pub type Queue = Arc<(Mutex<Vec<VecDeque<(Sample, u64)>>>, Condvar)>;

/// A sample the main thread took, with when it arrived and when it was taken (ns, for
/// [`stamps`]).
pub struct Taken {
    /// Its stream's index.
    pub stream: usize,
    /// The sample.
    pub sample: Sample,
    /// When zenoh's callback queued it and when the main thread took it.
    pub times: [u64; 2],
}

/// One incoming stream.
pub struct Ingress {
    /// Its plan.
    pub edge: IngressEdge,
    /// Where it is published here.
    pub output: Option<Output>,
    /// Link loss and malformed counts for `gazeflow list`.
    pub counter: Option<LinkCounter>,
    /// The writer finished.
    pub ended: bool,
    /// When the last sample of the stream arrived (or the stream was declared).
    pub last_sample: Instant,
    /// Dropped at the end: the sending bridge sees it unmatched and knows the end arrived.
    subscriber: Option<Subscriber<()>>,
    /// Its slot in the shared queue.
    index: usize,
}

/// Declares the subscriber of stream `index`; its samples go to `queue`.
pub fn declare(
    session: &Session,
    edge: IngressEdge,
    index: usize,
    queue: &Queue,
) -> Result<Ingress> {
    let subscriber = subscribe(session, &edge, index, queue)?;
    Ok(Ingress {
        edge,
        output: None,
        counter: None,
        ended: false,
        last_sample: Instant::now(),
        subscriber: Some(subscriber),
        index,
    })
}

/// The stream's zenoh subscriber: the callback only queues the sample and wakes the main
/// thread.
fn subscribe(
    session: &Session,
    edge: &IngressEdge,
    index: usize,
    queue: &Queue,
) -> Result<Subscriber<()>> {
    let q = queue.clone();
    let cap = match edge.reliability {
        Reliability::Latest => LATEST_QUEUE,
        Reliability::Reliable => RELIABLE_QUEUE,
    };
    let reliable = edge.reliability == Reliability::Reliable;
    let waker = Waker::default();
    session
        .declare_subscriber(edge.key.clone())
        .callback(move |sample| {
            let arrived = now_ns();
            let (lock, cv) = &*q;
            let Ok(mut queues) = lock.lock() else { return };
            if reliable {
                while queues[index].len() >= cap {
                    match cv.wait_timeout(queues, Duration::from_millis(100)) {
                        Ok((g, _)) => queues = g,
                        Err(_) => return,
                    }
                }
            } else if queues[index].len() >= cap {
                queues[index].pop_front();
            }
            queues[index].push_back((sample, arrived));
            cv.notify_all();
            waker.wake();
        })
        .wait()
        .map_err(|e| anyhow!("cannot subscribe to {}: {e}", edge.key))
}

/// Takes every queued sample, oldest first per stream.
pub fn take_all(queue: &Queue) -> Vec<Taken> {
    let (lock, cv) = &**queue;
    let Ok(mut queues) = lock.lock() else {
        return Vec::new();
    };
    let now = now_ns();
    let mut out = Vec::new();
    for (i, q) in queues.iter_mut().enumerate() {
        out.extend(q.drain(..).map(|(sample, arrived)| Taken {
            stream: i,
            sample,
            times: [arrived, now],
        }));
    }
    cv.notify_all();
    out
}

/// Waits until a sample is queued or `timeout` passes.
pub fn wait(queue: &Queue, timeout: Duration) {
    let (lock, cv) = &**queue;
    if let Ok(g) = lock.lock() {
        if g.iter().all(VecDeque::is_empty) {
            let _ = cv.wait_timeout(g, timeout);
        }
    }
}

impl Ingress {
    /// Publishes one sample here; a malformed one is counted and dropped whole.
    pub fn handle(&mut self, taken: &Taken) -> Result<()> {
        let sample = &taken.sample;
        if self.ended {
            return Ok(());
        }
        self.last_sample = Instant::now();
        let Some(att) = sample
            .attachment()
            .and_then(|a| Attachment::parse(&a.to_bytes()))
        else {
            self.malformed();
            return Err(anyhow!(
                "{}: sample without a gazeflow attachment",
                self.edge.key
            ));
        };
        if let Some(c) = &mut self.counter {
            c.received(att.link_seq);
        }
        if att.end {
            self.end();
            return Ok(());
        }
        let Some(out) = self.output.as_mut() else {
            return Ok(());
        };
        let payload = sample.payload();
        if att.codec == 0 && payload.slices().nth(1).is_some() {
            return self.forward_fragments(payload, taken.times);
        }
        // Contiguous (fragmented raw frames take the path above, compressed ones are small).
        let wire = payload.to_bytes();
        let header = match codec::wire_header(&wire, Some(out.kind())) {
            Ok(h) => h,
            Err(e) => {
                self.malformed();
                return Err(anyhow!("{}: {e}", self.edge.key));
            }
        };
        let body = &wire[HEADER_LEN..];
        if let Err(e) = check_times(&header, now_ns()) {
            self.malformed();
            return Err(anyhow!("{}: {e}", self.edge.key));
        }
        let kind = header.kind();
        let sent = header.publish_ns;
        match out.try_forward_with(&header, header.payload_len as usize, |buf| {
            codec::decode_into(att.codec, body, buf)?;
            stamps::mark(sent, Stage::Unpacked);
            check_decoded(kind, buf)
        })? {
            Ok(()) => {
                stamp(sent, taken.times);
                Ok(())
            }
            Err(e) => {
                self.malformed();
                Err(anyhow!("{}: {e}", self.edge.key))
            }
        }
    }

    /// Subscribes on `session` from now on (a new session after a wedged relink).
    pub fn rebind(&mut self, session: &Session, queue: &Queue) -> Result<()> {
        if self.ended {
            return Ok(());
        }
        self.subscriber = None;
        self.subscriber = Some(subscribe(session, &self.edge, self.index, queue)?);
        Ok(())
    }

    /// Ends the stream for the readers here and stops listening to it.
    pub fn end(&mut self) {
        if let (false, Some(out)) = (self.ended, self.output.as_mut()) {
            out.close();
            self.ended = true;
            self.subscriber = None;
        }
    }

    /// A raw message zenoh reassembled from fragments: copied piece by piece straight into
    /// the loan, so it is still the one copy.
    fn forward_fragments(&mut self, payload: &ZBytes, times: [u64; 2]) -> Result<()> {
        let Some(out) = self.output.as_mut() else {
            return Ok(());
        };
        let mut head = [0u8; HEADER_LEN];
        let mut filled = 0;
        for s in payload.slices() {
            let n = (HEADER_LEN - filled).min(s.len());
            head[filled..filled + n].copy_from_slice(&s[..n]);
            filled += n;
            if filled == HEADER_LEN {
                break;
            }
        }
        let header = match codec::wire_header(&head[..filled], Some(out.kind())) {
            Ok(h) if check_times(&h, now_ns()).is_err() => {
                self.malformed();
                return Err(anyhow!(
                    "{}: implausible times in the header",
                    self.edge.key
                ));
            }
            Ok(h) if payload.len() == HEADER_LEN + h.payload_len as usize => h,
            Ok(h) => {
                self.malformed();
                return Err(anyhow!(
                    "{}: {} bytes where the header says {}",
                    self.edge.key,
                    payload.len(),
                    HEADER_LEN + h.payload_len as usize
                ));
            }
            Err(e) => {
                self.malformed();
                return Err(anyhow!("{}: {e}", self.edge.key));
            }
        };
        let copied = out.try_forward_with(&header, header.payload_len as usize, |buf| {
            let mut skip = HEADER_LEN;
            let mut at = 0;
            for s in payload.slices() {
                let s = if skip >= s.len() {
                    skip -= s.len();
                    continue;
                } else {
                    let rest = &s[skip..];
                    skip = 0;
                    rest
                };
                buf[at..at + s.len()].copy_from_slice(s);
                at += s.len();
            }
            stamps::mark(header.publish_ns, Stage::Unpacked);
            check_decoded(header.kind(), buf)
        })?;
        match copied {
            Ok(()) => {
                stamp(header.publish_ns, times);
                Ok(())
            }
            Err(e) => {
                self.malformed();
                Err(anyhow!("{}: {e}", self.edge.key))
            }
        }
    }

    fn malformed(&self) {
        if let Some(c) = &self.counter {
            c.malformed();
        }
    }
}

/// Notes when a published message arrived and was taken from the queue.
fn stamp(publish_ns: u64, [arrived, unqueued]: [u64; 2]) {
    stamps::mark_at(publish_ns, Stage::Arrived, arrived);
    stamps::mark_at(publish_ns, Stage::Unqueued, unqueued);
}

/// The decoded payload must hold its kind's layout before it is published here, exactly as
/// the SDK checks every local sample.
fn check_decoded(kind: Option<MessageKind>, buf: &[u8]) -> Result<()> {
    if let Some(kind) = kind {
        check_payload(kind, buf).map_err(|e| anyhow!("{kind} payload: {e}"))?;
    }
    Ok(())
}
