//! Per-service settings that every participant of a service must agree on.
//!
//! The launcher computes them from the whole graph (how many readers, their queue sizes and
//! policies) and hands the same values to the writer and all readers, because iceoryx2 rejects
//! participants whose settings disagree with the service's.

/// What happens when a reader's queue is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OverflowPolicy {
    /// The oldest queued sample is replaced; the reader sees a sequence gap (counted).
    DropOldest,
    /// The writer waits until the reader has room (back-pressure; nothing is lost).
    Block,
}

/// Settings of one output's service.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceOptions {
    /// Largest reader queue on this service.
    pub max_queue: usize,
    /// Readers that may connect (graph readers plus spare for tools and restarts).
    pub max_readers: usize,
    /// Overflow behaviour; `Block` if any reader asked for it.
    pub policy: OverflowPolicy,
}

impl Default for ServiceOptions {
    fn default() -> Self {
        Self {
            max_queue: 4,
            max_readers: 4,
            policy: OverflowPolicy::DropOldest,
        }
    }
}
