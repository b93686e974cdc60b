//! Reading side of each input: shared-memory readers with gap and malformed counting, and
//! built-in timers.

use crate::event::{Event, InputMessage};
use crate::stats::InputCounters;
use gazeflow_msg::{Header, MessageKind};
use gazeflow_transport::Subscriber;
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

pub(crate) enum Feed {
    Shm {
        sub: Box<Subscriber>,
        last_sequence: Option<u64>,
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
    last_warning: Option<Instant>,
}

impl Input {
    pub fn new(name: &str, kind: MessageKind, feed: Feed, counters: Arc<InputCounters>) -> Self {
        Self {
            name: name.into(),
            kind,
            feed,
            counters,
            last_warning: None,
        }
    }

    /// The next valid message, if one is queued; malformed ones are counted and skipped.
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
            let header = match Header::read_from(sample.bytes()) {
                Ok(h) if self.kind == MessageKind::Bytes || h.kind == self.kind as u16 => h,
                Ok(h) => {
                    let why = format!(
                        "type {} where {} was expected",
                        h.kind().map(|k| k.name()).unwrap_or("unknown"),
                        self.kind
                    );
                    Self::reject(&self.counters, &mut self.last_warning, &self.name, &why);
                    continue;
                }
                Err(e) => {
                    Self::reject(
                        &self.counters,
                        &mut self.last_warning,
                        &self.name,
                        &e.to_string(),
                    );
                    continue;
                }
            };
            if let Some(last) = *last_sequence {
                if header.sequence > last + 1 {
                    self.counters
                        .dropped
                        .fetch_add(header.sequence - last - 1, Ordering::Relaxed);
                }
            }
            *last_sequence = Some(header.sequence);
            self.counters
                .next_sequence
                .store(header.sequence + 1, Ordering::Relaxed);
            self.counters.received.fetch_add(1, Ordering::Relaxed);
            return Ok(Some(InputMessage {
                input: self.name.clone(),
                header,
                sample,
            }));
        }
        Ok(None)
    }

    fn reject(counters: &InputCounters, last: &mut Option<Instant>, name: &str, why: &str) {
        let n = counters.malformed.fetch_add(1, Ordering::Relaxed) + 1;
        if last.is_none_or(|t| t.elapsed() > Duration::from_secs(1)) {
            eprintln!("gazeflow: input `{name}`: rejected malformed message ({why}); {n} so far");
            *last = Some(Instant::now());
        }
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
        self.counters.received.fetch_add(1, Ordering::Relaxed);
        if missed > 0 {
            self.counters.dropped.fetch_add(missed, Ordering::Relaxed);
        }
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
