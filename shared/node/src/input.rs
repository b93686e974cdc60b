//! Reading side of each input: shared-memory readers with gap and malformed counting, and
//! built-in timers.

use crate::event::{Event, InputMessage};
use crate::stats::{saturating_add, saturating_inc, InputCounters};
use gazeflow_msg::header::PRODUCER_LEN;
use gazeflow_msg::time::now_ns;
use gazeflow_msg::{check_sample, Header, MessageKind};
use gazeflow_transport::Subscriber;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

pub(crate) enum Feed {
    Shm {
        sub: Box<Subscriber>,
        last_sequence: Gaps,
        closed: Arc<AtomicBool>,
        closed_reported: bool,
    },
    Timer {
        period: Duration,
        next: Instant,
    },
}

pub(crate) struct Input {
    pub name: Rc<str>,
    pub kind: MessageKind,
    pub feed: Feed,
    pub counters: Arc<InputCounters>,
    /// The source node's id as written in headers (NUL-padded), if the input reads a node.
    producer: Option<[u8; PRODUCER_LEN]>,
    warn_malformed: Warnings,
    warn_foreign: Warnings,
}

impl Input {
    pub fn new(
        name: &str,
        kind: MessageKind,
        feed: Feed,
        counters: Arc<InputCounters>,
        source_node: Option<&str>,
    ) -> Self {
        Self {
            name: name.into(),
            kind,
            feed,
            counters,
            producer: source_node.map(|n| Header::new(MessageKind::Bytes, n).producer),
            warn_malformed: Warnings::default(),
            warn_foreign: Warnings::default(),
        }
    }

    /// The next valid message, if one is queued. Malformed ones (bad header, length, time or
    /// payload layout) and foreign ones (another producer than the input's source) are
    /// counted and skipped: node code only ever sees checked samples.
    pub fn try_message(
        &mut self,
    ) -> Result<Option<InputMessage>, gazeflow_transport::TransportError> {
        let Feed::Shm {
            sub, last_sequence, ..
        } = &mut self.feed
        else {
            return Ok(None);
        };
        while let Some(sample) = sub.try_receive()? {
            let header = match check_sample(sample.bytes(), self.kind, now_ns()) {
                Ok(h) => h,
                Err(e) => {
                    let n = saturating_inc(&self.counters.malformed);
                    self.warn_malformed
                        .say(&self.name, "malformed", &e.to_string(), n);
                    continue;
                }
            };
            if self.producer.is_some_and(|p| p != header.producer) {
                let n = saturating_inc(&self.counters.foreign);
                let why = format!(
                    "producer `{}` is not this input's source",
                    header.producer()
                );
                self.warn_foreign.say(&self.name, "foreign", &why, n);
                continue;
            }
            let lost = last_sequence.gap(sample.writer_id(), header.sequence);
            saturating_add(&self.counters.dropped, lost);
            self.counters
                .next_sequence
                .store(header.sequence.saturating_add(1), Ordering::Relaxed);
            saturating_inc(&self.counters.received);
            return Ok(Some(InputMessage {
                input: self.name.clone(),
                header,
                sample,
            }));
        }
        Ok(None)
    }

    /// A timer tick if due now.
    pub fn due_tick(&mut self, now: Instant) -> Option<Event> {
        let Feed::Timer { period, next } = &mut self.feed else {
            return None;
        };
        if now < *next {
            return None;
        }
        let behind = now.duration_since(*next).as_nanos() / period.as_nanos().max(1);
        let missed = behind as u64;
        *next += *period * (missed as u32 + 1);
        saturating_inc(&self.counters.received);
        saturating_add(&self.counters.dropped, missed);
        Some(Event::Tick {
            input: self.name.clone(),
            missed,
        })
    }

    /// When this input's timer is next due.
    pub fn deadline(&self) -> Option<Instant> {
        match &self.feed {
            Feed::Timer { next, .. } => Some(*next),
            Feed::Shm { .. } => None,
        }
    }

    /// Whether upstream finished and the end was already reported (or this input never ends).
    pub fn is_finished(&self) -> bool {
        match &self.feed {
            Feed::Shm {
                closed_reported, ..
            } => *closed_reported,
            Feed::Timer { .. } => false,
        }
    }
}

/// The last sequence seen from each writer port (a restarted or stray writer has its own), so
/// two writers' numbers never mix into false gaps. Bounded: the oldest writer is forgotten.
#[derive(Debug, Default)]
pub(crate) struct Gaps {
    writers: Vec<(u128, u64)>,
}

impl Gaps {
    const WRITERS: usize = 4;

    /// Records `sequence` from `writer`; returns how many of its messages were skipped.
    pub fn gap(&mut self, writer: u128, sequence: u64) -> u64 {
        match self.writers.iter().position(|(w, _)| *w == writer) {
            Some(i) => {
                let (_, last) = self.writers.remove(i);
                self.writers.push((writer, sequence));
                sequence.saturating_sub(last.saturating_add(1))
            }
            None => {
                if self.writers.len() == Self::WRITERS {
                    self.writers.remove(0);
                }
                self.writers.push((writer, sequence));
                0
            }
        }
    }
}

/// At most one warning a second per input, so a flood of bad samples cannot flood the log.
#[derive(Debug, Default)]
struct Warnings {
    last: Option<Instant>,
}

impl Warnings {
    fn say(&mut self, input: &str, what: &str, why: &str, n: u64) {
        if self
            .last
            .is_none_or(|t| t.elapsed() > Duration::from_secs(1))
        {
            tracing::warn!("input `{input}`: rejected {what} message ({why}); {n} so far");
            self.last = Some(Instant::now());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Gaps;

    #[test]
    fn gaps_are_counted_per_writer_and_never_wrap() {
        let mut g = Gaps::default();
        assert_eq!(g.gap(1, 0), 0);
        assert_eq!(g.gap(1, 1), 0);
        assert_eq!(
            g.gap(2, 9_000_000_000),
            0,
            "a second writer starts its own count"
        );
        assert_eq!(g.gap(1, 5), 3);
        assert_eq!(g.gap(2, 9_000_000_001), 0);
        assert_eq!(g.gap(1, 2), 0, "a step back is a restart, not a loss");
        assert_eq!(g.gap(1, u64::MAX), u64::MAX - 3);
        assert_eq!(g.gap(1, u64::MAX), 0);
    }
}
