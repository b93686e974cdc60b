//! Zero-copy local transport over iceoryx2 shared memory.
//!
//! Only this crate touches shared memory. Each graph output is one iceoryx2 publish-subscribe
//! service carrying `[u8]` samples (gazeflow header + payload, see `gazeflow-msg`) and one event
//! service of the same name that wakes readers. Writers loan a buffer, fill it in place and
//! send; readers get borrowed views. Every participant of one graph uses the same file prefix
//! ([`shm_prefix`]), so a graph's files in `/dev/shm` can be found and cleaned up.
//!
//! Contract of a port pair (what the SDK and any other transport must keep):
//! - samples from one writer arrive in order; a reader sees a gap in `sequence` when it lost any;
//! - a reader is woken by an event after every send, so nobody polls;
//! - a writer never blocks unless its service was configured for back-pressure.

mod cleanup;
mod error;
mod namespace;
mod options;
mod publisher;
mod session;
mod subscriber;

pub use cleanup::{cleanup_stale, remove_idle_namespace, shm_files};
pub use error::{Cause, TransportError};
pub use namespace::shm_prefix;
pub use options::{OverflowPolicy, ServiceOptions};
pub use publisher::{LoanedSample, Publisher};
pub use session::Session;
pub use subscriber::{ReceivedSample, Subscriber};

/// The iceoryx2 service flavour used between processes: the thread-safe one, so a received
/// sample can be handed to another thread (the machine bridge lends a frame to zenoh's sender
/// instead of copying it). Its shared memory is the same as plain `ipc`'s; only the ports'
/// bookkeeping inside a process sits behind a mutex.
pub type Ipc = iceoryx2::prelude::ipc_threadsafe::Service;

/// Samples one reader may hold at once: one it reads, up to three a machine bridge has lent to
/// zenoh while they are on the wire or queued for it, and one spare (each reader's share of
/// the writer's pool).
pub const MAX_BORROWED: usize = 5;
