//! The reading end of an input: borrowed views of samples plus a wake-up listener.

use crate::error::{Cause, TransportError};
use crate::options::ServiceOptions;
use crate::session::Session;
use crate::Ipc;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::subscriber::Subscriber as IoxSubscriber;
use iceoryx2::sample::Sample;

/// Reads samples of one output from shared memory.
pub struct Subscriber {
    service: String,
    subscriber: IoxSubscriber<Ipc, [u8], ()>,
    listener: Listener<Ipc>,
}

impl std::fmt::Debug for Subscriber {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Subscriber")
            .field("service", &self.service)
            .finish_non_exhaustive()
    }
}

/// A sample still lying in the writer's shared memory; it is released when dropped.
pub struct ReceivedSample {
    sample: Sample<Ipc, [u8], ()>,
}

impl ReceivedSample {
    /// The whole sample: header bytes, then payload. Borrowed, never copied.
    pub fn bytes(&self) -> &[u8] {
        self.sample.payload()
    }

    /// The system-wide id of the writer port that sent it: a restarted or second writer has
    /// another, so readers count sequence gaps per writer.
    pub fn writer_id(&self) -> u128 {
        self.sample.header().publisher_id().value()
    }
}

impl Subscriber {
    pub(crate) fn create(
        session: &Session,
        service: &str,
        opts: &ServiceOptions,
        queue: usize,
    ) -> Result<Self, TransportError> {
        let (data, event) = session.open_services(service, opts)?;
        let port = |e: Cause| TransportError::Port {
            service: service.to_string(),
            source: e,
        };
        let subscriber = data
            .subscriber_builder()
            .buffer_size(queue.clamp(1, opts.max_queue.max(1)))
            .create()
            .map_err(|e| port(Box::new(e)))?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(|e| port(Box::new(e)))?;
        Ok(Self {
            service: service.to_string(),
            subscriber,
            listener,
        })
    }

    /// The service this reads from.
    pub fn service(&self) -> &str {
        &self.service
    }

    /// The next queued sample, if any; never blocks.
    pub fn try_receive(&self) -> Result<Option<ReceivedSample>, TransportError> {
        self.subscriber
            .receive()
            .map(|s| s.map(|sample| ReceivedSample { sample }))
            .map_err(|e| TransportError::Io {
                service: self.service.clone(),
                what: "receive".into(),
                source: Box::new(e),
            })
    }

    /// Attaches to every writer of the service that exists now. A writer's `block` policy only
    /// holds for attached readers (iceoryx2 skips a full queue whose reader never attached), so
    /// readers attach at the start-up barrier, before any writer sends.
    pub fn connect(&self) -> Result<(), TransportError> {
        // `has_samples` attaches to new writers first (iceoryx2 0.10 has no public call for
        // only that).
        self.subscriber
            .has_samples()
            .map(|_| ())
            .map_err(|e| TransportError::Io {
                service: self.service.clone(),
                what: "connect".into(),
                source: Box::new(e),
            })
    }

    /// Consumes pending wake-ups so the next wait sleeps until a new send.
    pub fn clear_wakeups(&self) {
        let _ = self.listener.try_wait(|_| {});
    }

    /// The listener to attach to a wait set.
    pub fn listener(&self) -> &Listener<Ipc> {
        &self.listener
    }
}

impl Subscriber {
    /// The descriptor that becomes readable when a writer wakes this reader, for `poll(2)`.
    pub fn wake_fd(&self) -> i32 {
        use iceoryx2::prelude::FileDescriptorBased;
        // SAFETY: the descriptor belongs to the listener, which lives as long as `self`; callers
        // only poll it and never close it.
        unsafe { self.listener.file_descriptor().native_handle() }
    }
}

/// Ports are made from a session (here, so the session module needs no port module).
impl Session {
    /// Creates a reader of `service` with a queue of `queue` samples.
    pub fn subscriber(
        &self,
        service: &str,
        opts: &ServiceOptions,
        queue: usize,
    ) -> Result<Subscriber, TransportError> {
        Subscriber::create(self, service, opts, queue)
    }
}
