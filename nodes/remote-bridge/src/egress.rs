//! Streams leaving this machine: each bridge input is a local output some node elsewhere
//! reads. A raw message is lent to zenoh as it lies in shared memory (the sample itself goes
//! to the sender thread, and zenoh copies it once into its batches); a compressed one is the
//! codec's output. The stream's sender thread puts it on zenoh. At most [`LEND`] samples are
//! lent at once (within the reader's share of the writer's pool); beyond that a raw message
//! is copied (a latest-wins stream under a slow link; a reliable one waits for room before
//! it packs, so a flood is lent, not copied).
//!
//! Latest-wins streams keep one message waiting: a newer one replaces it (the receiver counts
//! the replaced one as lost, by the link sequence), so a slow link carries whole, fresh frames
//! instead of zenoh dropping fragments of many. Reliable streams queue up to `RELIABLE_QUEUE`
//! (2) messages for their sender thread and then hold the main thread, so back-pressure
//! reaches the bridge's input queue and, through a `block` policy, the producer.

use crate::links::Peers;
use crate::stamps::{self, Stage};
use anyhow::{anyhow, Result};
use bytes::Bytes;
use gazeflow_graph::remote::{Codec, EgressEdge, Reliability};
use gazeflow_node::{InputMessage, ReceivedSample};
use gazeflow_remote::codec;
use gazeflow_remote::wire::Attachment;
use gazeflow_remote::zenoh::bytes::ZBytes;
use gazeflow_remote::zenoh::pubsub::Publisher;
use gazeflow_remote::zenoh::qos::{CongestionControl, Priority};
use gazeflow_remote::zenoh::{Session, Wait};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Samples lent to zenoh at once: the one being put and the two queued behind it, within the
/// reader's borrow limit with the one it reads and one to spare. Measured on the 2-core
/// machine, 6 interleaved floods: lending 3 carried more than lending 1 and copying the
/// backlog in 5 of 6 (median 0.77x zenoh's against 0.60x; BENCHMARKS.md).
const LEND: usize = 3;
const _: () = assert!(LEND + 2 <= gazeflow_node::MAX_BORROWED);

/// Messages a reliable stream queues for its sender thread (one waiting keeps it busy; a
/// deeper queue of 8 carried less in the flood).
const RELIABLE_QUEUE: usize = 2;

/// A sample lent to zenoh; it goes back to the writer's pool when zenoh drops it.
struct Lent {
    sample: ReceivedSample,
    count: Arc<AtomicUsize>,
}

impl AsRef<[u8]> for Lent {
    fn as_ref(&self) -> &[u8] {
        self.sample.bytes()
    }
}

impl Drop for Lent {
    fn drop(&mut self) {
        self.count.fetch_sub(1, Ordering::AcqRel);
    }
}

#[derive(Default)]
struct Mailbox {
    /// Packed messages with their writer's send time (for [`stamps`]).
    queue: VecDeque<(ZBytes, Attachment, u64)>,
    closed: bool,
}

type Shared = Arc<(Mutex<Mailbox>, Condvar)>;

/// The stream's publisher, which a new session replaces under the sender thread.
type Current = Arc<Mutex<Arc<Publisher<'static>>>>;

/// One outgoing stream.
pub struct Egress {
    /// Its plan.
    pub edge: EgressEdge,
    publisher: Current,
    mailbox: Shared,
    sender: Option<JoinHandle<()>>,
    /// Messages accepted so far (the next one's link sequence).
    link_seq: u64,
    /// Samples lent to zenoh right now.
    lent: Arc<AtomicUsize>,
    /// The end was sent.
    pub ended: bool,
}

impl Egress {
    /// Declares the stream's publisher and starts its sender thread.
    pub fn declare(session: &Session, edge: EgressEdge) -> Result<Self> {
        let publisher: Current = Arc::new(Mutex::new(Arc::new(publish(session, &edge)?)));
        let mailbox: Shared = Default::default();
        let (p, m, key) = (publisher.clone(), mailbox.clone(), edge.key.clone());
        let sender = std::thread::Builder::new()
            .name(format!("send {}", edge.input))
            .spawn(move || send_loop(&p, &m, &key))?;
        Ok(Self {
            edge,
            publisher,
            mailbox,
            sender: Some(sender),
            link_seq: 0,
            lent: Arc::default(),
            ended: false,
        })
    }

    /// Publishes on `session` from now on (a new session after a wedged relink); what is
    /// queued goes out on it.
    pub fn rebind(&mut self, session: &Session) -> Result<()> {
        let fresh = Arc::new(publish(session, &self.edge)?);
        if let Ok(mut p) = self.publisher.lock() {
            *p = fresh;
        }
        Ok(())
    }

    fn current(&self) -> Option<Arc<Publisher<'static>>> {
        self.publisher.lock().ok().map(|p| p.clone())
    }

    /// Whether some subscriber elsewhere listens.
    pub fn matched(&self) -> bool {
        self.current().is_some_and(|p| {
            p.matching_status()
                .wait()
                .map(|m| m.matching())
                .unwrap_or(false)
        })
    }

    /// Queues one message: raw, the sample itself while fewer than [`LEND`] are lent, else
    /// packed (a copy, or the codec's output).
    pub fn send(&mut self, msg: InputMessage) -> Result<()> {
        let publish_ns = msg.header.publish_ns;
        let len = msg.bytes().len();
        if self.edge.reliability == Reliability::Reliable {
            // Waiting here, not after packing, frees a lent sample first: a flood's messages
            // are then lent, not copied (about half of them were copied before).
            let (lock, cv) = &*self.mailbox;
            if let Ok(mb) = lock.lock() {
                drop(wait_for_room(mb, cv));
            }
        }
        if self.edge.codec != Codec::Raw || self.lent.load(Ordering::Acquire) >= LEND {
            return self.send_packed(msg.bytes(), publish_ns);
        }
        self.lent.fetch_add(1, Ordering::AcqRel);
        let lent = Lent {
            sample: msg.into_sample(),
            count: self.lent.clone(),
        };
        let wire = ZBytes::from(Bytes::from_owner(lent).slice(..len));
        let att = self.next_attachment(Codec::Raw);
        stamps::mark(publish_ns, Stage::Packed);
        self.push(wire, att, publish_ns);
        Ok(())
    }

    fn next_attachment(&mut self, used: Codec) -> Attachment {
        let seq = self.link_seq;
        self.link_seq += 1;
        Attachment {
            codec: used.id(),
            end: false,
            link_seq: seq,
        }
    }

    /// Packs one message (header + payload as in shared memory, sent by its writer at
    /// `publish_ns`) and queues it.
    fn send_packed(&mut self, message: &[u8], publish_ns: u64) -> Result<()> {
        let (used, wire) = codec::encode(self.edge.codec, message)
            .map_err(|e| anyhow!("{}: {e}", self.edge.input))?;
        let att = self.next_attachment(used);
        stamps::mark(publish_ns, Stage::Packed);
        self.push(ZBytes::from(wire), att, publish_ns);
        Ok(())
    }

    fn push(&self, wire: ZBytes, att: Attachment, publish_ns: u64) {
        let (lock, cv) = &*self.mailbox;
        let Ok(mut mb) = lock.lock() else { return };
        match self.edge.reliability {
            Reliability::Latest if !att.end => {
                // Replace what waits; an end is never replaced.
                if mb.queue.back().is_some_and(|(_, a, _)| !a.end) {
                    mb.queue.pop_back();
                }
            }
            _ => match wait_for_room(mb, cv) {
                Some(g) => mb = g,
                None => return,
            },
        }
        mb.queue.push_back((wire, att, publish_ns));
        cv.notify_all();
    }

    /// Tells the readers elsewhere that the writer finished, behind its last message.
    pub fn end(&mut self) {
        if self.ended {
            return;
        }
        self.ended = true;
        let att = Attachment {
            codec: 0,
            end: true,
            link_seq: self.link_seq,
        };
        self.push(ZBytes::new(), att, 0);
    }

    /// Sends what is queued (for at most `limit`), then stops the sender thread. An end sent
    /// is repeated until every receiving bridge took it (it then drops its subscriber, so the
    /// publisher stops matching), so a last message lost while the session closes cannot
    /// leave the readers elsewhere waiting forever. Unmatched while a reader's machine is
    /// unlinked (a link that dropped and is coming back, or zenoh closing a congested
    /// transport) is not taken for done: the end waits up to another `limit` for it.
    pub fn flush(&mut self, limit: Duration, peers: &Peers) {
        let deadline = Instant::now() + limit;
        let (lock, cv) = &*self.mailbox;
        while Instant::now() < deadline {
            match lock.lock() {
                Ok(mb) if !mb.queue.is_empty() => drop(mb),
                _ => break,
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        if let Ok(mut mb) = lock.lock() {
            mb.closed = true;
            cv.notify_all();
        }
        if let Some(t) = self.sender.take() {
            let _ = t.join();
        }
        if self.ended {
            self.repeat_end(Instant::now().max(deadline) + limit + SETTLED, peers);
        }
    }

    /// Repeats the end until the readers took it (unmatched with their machines linked for at
    /// least [`SETTLED`], three looks in a row: a re-linked machine's subscriber may match a
    /// while after its token is back, and each side sees the link back at its own time) or
    /// `deadline` passes.
    fn repeat_end(&self, deadline: Instant, peers: &Peers) {
        let end = Attachment {
            codec: 0,
            end: true,
            link_seq: self.link_seq,
        };
        let readers_linked = || {
            peers
                .lock()
                .is_ok_and(|p| self.edge.to.iter().all(|m| p.get(m).is_some_and(settled)))
        };
        // A reader's machine whose graph has ended needs no end any more.
        let readers_done = || {
            peers.lock().is_ok_and(|p| {
                self.edge
                    .to
                    .iter()
                    .all(|m| p.get(m).is_some_and(|p| p.ended.is_some()))
            })
        };
        let mut taken = 0;
        while Instant::now() < deadline && taken < 3 && !readers_done() {
            std::thread::sleep(Duration::from_millis(100));
            if self.matched() {
                taken = 0;
                if let Some(p) = self.current() {
                    let _ = p
                        .put(ZBytes::from(Vec::new()))
                        .attachment(ZBytes::from(end.to_bytes().to_vec()))
                        .wait();
                }
            } else if readers_linked() {
                taken += 1;
            } else {
                taken = 0;
            }
        }
    }
}

/// Holds the caller while a reliable stream's queue is full and open; `None` if the lock was
/// poisoned (the sender thread panicked).
fn wait_for_room<'a>(
    mut mb: MutexGuard<'a, Mailbox>,
    cv: &Condvar,
) -> Option<MutexGuard<'a, Mailbox>> {
    while mb.queue.len() >= RELIABLE_QUEUE && !mb.closed {
        mb = cv.wait_timeout(mb, Duration::from_millis(100)).ok()?.0;
    }
    Some(mb)
}

/// How long a reader's machine must have been linked before its missing subscriber is taken
/// to mean it took the end: under load the other side saw a link back seconds after this one
/// did, and the end sent meanwhile was lost with the transport (the link-flap test hung).
const SETTLED: Duration = Duration::from_secs(2);

/// Whether `peer` is linked and has been for [`SETTLED`].
fn settled(peer: &crate::links::Peer) -> bool {
    peer.up && peer.since.is_some_and(|t| t.elapsed() >= SETTLED)
}

/// The stream's zenoh publisher: images are batched, small messages go out at once.
fn publish(session: &Session, edge: &EgressEdge) -> Result<Publisher<'static>> {
    let image = matches!(edge.kind.as_str(), "frame" | "attention_map");
    session
        .declare_publisher(edge.key.clone())
        .congestion_control(CongestionControl::Block)
        .priority(if image {
            Priority::Data
        } else {
            Priority::InteractiveHigh
        })
        .express(!image)
        .wait()
        .map_err(|e| anyhow!("cannot publish {}: {e}", edge.key))
}

fn send_loop(publisher: &Current, mailbox: &Shared, key: &str) {
    let (lock, cv) = &**mailbox;
    let mut last_error = Instant::now() - Duration::from_secs(2);
    loop {
        let item = {
            let Ok(mut mb) = lock.lock() else { return };
            loop {
                if let Some(item) = mb.queue.pop_front() {
                    cv.notify_all();
                    break item;
                }
                if mb.closed {
                    return;
                }
                mb = match cv.wait_timeout(mb, Duration::from_millis(200)) {
                    Ok((g, _)) => g,
                    Err(_) => return,
                };
            }
        };
        let (wire, att, publish_ns) = item;
        let Some(publisher) = publisher.lock().ok().map(|p| p.clone()) else {
            return;
        };
        stamps::mark(publish_ns, Stage::PutStart);
        let r = publisher
            .put(wire)
            .attachment(ZBytes::from(att.to_bytes().to_vec()))
            .wait();
        stamps::mark(publish_ns, Stage::PutEnd);
        if let Err(e) = r {
            if last_error.elapsed() > Duration::from_secs(1) {
                tracing::warn!("{key}: {e}");
                last_error = Instant::now();
            }
        }
    }
}
