//! The writing end of an output: loan a buffer, fill it in place, send, wake the readers.

use crate::error::{Cause, TransportError};
use crate::options::{OverflowPolicy, ServiceOptions};
use crate::session::Session;
use crate::Ipc;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher as IoxPublisher;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::*;
use iceoryx2::sample_mut::SampleMut;
use std::time::Duration;

/// Writes samples of one output into shared memory.
pub struct Publisher {
    service: String,
    data: crate::session::DataFactory,
    publisher: IoxPublisher<Ipc, [u8], ()>,
    notifier: Notifier<Ipc>,
}

impl std::fmt::Debug for Publisher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Publisher")
            .field("service", &self.service)
            .finish_non_exhaustive()
    }
}

/// A buffer in shared memory that the writer fills before sending; no copy follows.
pub struct LoanedSample<'a> {
    sample: SampleMut<Ipc, [u8], ()>,
    owner: &'a Publisher,
}

/// Polls of a full reader's queue before a blocked writer starts to sleep between them.
const SPINS_BEFORE_SLEEP: u64 = 32;

/// How long a blocked writer sleeps between polls of a full reader's queue.
const BLOCKED_POLL: Duration = Duration::from_micros(50);

/// A `Block` writer whose reader's queue is full waits for room: a few quick polls, then
/// short sleeps. iceoryx2's own wait yields 10,000 times before it sleeps, which kept a
/// flooding source on a core for the whole of every wait, the core its reader (a bridge
/// putting to zenoh) needed on a small machine.
fn wait_politely(info: &BackpressureInfo) -> BackpressureAction {
    if info.retries > SPINS_BEFORE_SLEEP {
        std::thread::sleep(BLOCKED_POLL);
    }
    BackpressureAction::Retry
}

impl Publisher {
    pub(crate) fn create(
        session: &Session,
        service: &str,
        opts: &ServiceOptions,
        initial_len: usize,
    ) -> Result<Self, TransportError> {
        let (data, event) = session.open_services(service, opts)?;
        let port = |e: Cause| TransportError::Port {
            service: service.to_string(),
            source: e,
        };
        let backpressure = match opts.policy {
            OverflowPolicy::Block => BackpressureStrategy::RetryUntilDelivered,
            OverflowPolicy::DropOldest => BackpressureStrategy::DiscardData,
        };
        let builder = data
            .publisher_builder()
            .initial_max_slice_len(initial_len.max(64))
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .backpressure_strategy(backpressure)
            .max_loaned_samples(2);
        let builder = match opts.policy {
            OverflowPolicy::Block => builder.set_backpressure_handler(wait_politely),
            OverflowPolicy::DropOldest => builder,
        };
        let publisher = builder.create().map_err(|e| port(Box::new(e)))?;
        let notifier = event
            .notifier_builder()
            .create()
            .map_err(|e| port(Box::new(e)))?;
        Ok(Self {
            service: service.to_string(),
            data,
            publisher,
            notifier,
        })
    }

    /// The service this writes to.
    pub fn service(&self) -> &str {
        &self.service
    }

    /// Readers currently subscribed to the service (in any process).
    pub fn reader_count(&self) -> usize {
        use iceoryx2::prelude::PortFactory;
        self.data.dynamic_config().number_of_subscribers()
    }

    /// Loans `len` bytes of shared memory to fill in place.
    pub fn loan(&self, len: usize) -> Result<LoanedSample<'_>, TransportError> {
        let uninit = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| TransportError::Io {
                service: self.service.clone(),
                what: format!("loan of {len} bytes"),
                source: Box::new(e),
            })?;
        // SAFETY: the loaned chunk lies in a mapped shared-memory segment whose bytes are always
        // initialised at the machine level (zero-filled by the kernel or left by an earlier
        // sample); callers overwrite what they send, and u8 has no invalid bit patterns.
        let sample = unsafe { uninit.assume_init() };
        Ok(LoanedSample {
            sample,
            owner: self,
        })
    }

    /// Wakes every reader without sending (used after a send and for shutdown).
    pub fn wake(&self) -> Result<(), TransportError> {
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|e| TransportError::Io {
                service: self.service.clone(),
                what: "notify".into(),
                source: Box::new(e),
            })
    }
}

impl LoanedSample<'_> {
    /// The whole buffer: header bytes first, then payload.
    pub fn bytes_mut(&mut self) -> &mut [u8] {
        self.sample.payload_mut()
    }

    /// Sends the sample and wakes the readers; returns how many readers got it.
    pub fn send(self) -> Result<usize, TransportError> {
        let owner = self.owner;
        let n = self.sample.send().map_err(|e| TransportError::Io {
            service: owner.service.clone(),
            what: "send".into(),
            source: Box::new(e),
        })?;
        owner.wake()?;
        Ok(n)
    }
}

/// Ports are made from a session (here, so the session module needs no port module).
impl Session {
    /// Creates the writer of `service`.
    pub fn publisher(
        &self,
        service: &str,
        opts: &ServiceOptions,
        initial_len: usize,
    ) -> Result<Publisher, TransportError> {
        Publisher::create(self, service, opts, initial_len)
    }
}
