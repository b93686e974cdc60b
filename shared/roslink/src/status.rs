//! What a link has done, readable from the node's thread while the supervisor works.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Counters and state of one link, updated by its supervisor.
#[derive(Debug, Default)]
pub struct LinkStatus {
    registered: AtomicBool,
    master_up: AtomicBool,
    registrations: AtomicU64,
    messages: AtomicU64,
    dropped: AtomicU64,
    malformed: AtomicU64,
}

impl LinkStatus {
    /// Whether the master currently lists us (false before the first registration, and from a
    /// lost master until we are registered again).
    pub fn registered(&self) -> bool {
        self.registered.load(Ordering::Relaxed)
    }

    /// Times we registered with a master: more than one means a master restart was survived.
    pub fn registrations(&self) -> u64 {
        self.registrations.load(Ordering::Relaxed)
    }

    /// Messages published (a publisher) or handed to the node (a subscriber).
    pub fn messages(&self) -> u64 {
        self.messages.load(Ordering::Relaxed)
    }

    /// Messages lost to a full queue or to no master being there.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Received messages that were not framed as ROS 1 messages.
    pub fn malformed(&self) -> u64 {
        self.malformed.load(Ordering::Relaxed)
    }

    /// One line for `gazeflow list`.
    pub fn summary(&self, master_uri: &str) -> String {
        let state = match (self.registered(), self.master_up.load(Ordering::Relaxed)) {
            (true, true) => "registered",
            (true, false) => "master unreachable, connections kept",
            (false, _) => "not registered, retrying",
        };
        format!(
            "ROS {master_uri}: {state}; {} messages, {} dropped, {} registrations",
            self.messages(),
            self.dropped(),
            self.registrations()
        )
    }

    pub(crate) fn set_registered(&self, yes: bool) {
        if yes {
            self.registrations.fetch_add(1, Ordering::Relaxed);
            self.master_up.store(true, Ordering::Relaxed);
        }
        self.registered.store(yes, Ordering::Relaxed);
    }

    pub(crate) fn set_master_up(&self, yes: bool) {
        self.master_up.store(yes, Ordering::Relaxed);
    }

    pub(crate) fn count_message(&self) {
        self.messages.fetch_add(1, Ordering::Relaxed);
    }

    pub(crate) fn count_dropped(&self, n: u64) {
        self.dropped.fetch_add(n, Ordering::Relaxed);
    }

    pub(crate) fn count_malformed(&self) {
        self.malformed.fetch_add(1, Ordering::Relaxed);
    }
}
