//! Frames and what a node needs beside each (the detector's attention map, the policy's
//! attention points), paired by lineage (the source frame's sequence number): a frame is only
//! ever paired with the companion of the same frame. Newest first: when a pair is ready, older
//! frames still waiting are dropped (the node is behind; their companions would come later
//! still). A frame whose companion has not come within the wait is dropped and counted.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// At most this many frames or companions wait (an input that stalls cannot grow memory).
pub const MAX_PENDING: usize = 64;

/// What pairing dropped.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Dropped {
    /// Frames dropped because a newer frame was ready.
    pub for_newer: u64,
    /// Frames whose companion did not come in time.
    pub unpaired: u64,
    /// Companions of frames already processed or dropped, or never seen.
    pub stray: u64,
}

/// Waiting frames (`F`) and companions (`M`) by source sequence.
pub struct Pairing<F, M> {
    frames: BTreeMap<u64, (F, Instant)>,
    maps: BTreeMap<u64, M>,
    wait: Duration,
    /// Everything at or below this sequence is done with.
    done_upto: Option<u64>,
    /// Counts of what was dropped.
    pub dropped: Dropped,
}

impl<F, M> Pairing<F, M> {
    /// Frames wait at most `wait` for their companion.
    pub fn new(wait: Duration) -> Self {
        Self {
            frames: BTreeMap::new(),
            maps: BTreeMap::new(),
            wait,
            done_upto: None,
            dropped: Dropped::default(),
        }
    }

    fn is_done(&self, seq: u64) -> bool {
        self.done_upto.is_some_and(|d| seq <= d)
    }

    /// A frame arrived.
    pub fn frame(&mut self, seq: u64, frame: F, now: Instant) {
        if self.is_done(seq) {
            self.dropped.for_newer += 1;
            return;
        }
        self.frames.insert(seq, (frame, now));
        while self.frames.len() > MAX_PENDING {
            self.frames.pop_first();
            self.dropped.unpaired += 1;
        }
    }

    /// A companion arrived.
    pub fn companion(&mut self, seq: u64, map: M) {
        if self.is_done(seq) {
            self.dropped.stray += 1;
            return;
        }
        self.maps.insert(seq, map);
        while self.maps.len() > MAX_PENDING {
            self.maps.pop_first();
            self.dropped.stray += 1;
        }
    }

    /// The newest frame whose companion is here, with it; every older frame and map is dropped.
    pub fn take_ready(&mut self) -> Option<(u64, F, M)> {
        let seq = *self
            .frames
            .keys()
            .rev()
            .find(|s| self.maps.contains_key(s))?;
        let (older, pair) = self.take(seq)?;
        self.dropped.for_newer += older;
        Some(pair)
    }

    /// The oldest frame whose companion is here, with it, for nodes that process every frame
    /// in order (a lockstep closed loop); frames before it are dropped as unpaired (in order,
    /// they can no longer come first), companions before it are stray.
    pub fn take_oldest_ready(&mut self) -> Option<(u64, F, M)> {
        let seq = *self.frames.keys().find(|s| self.maps.contains_key(s))?;
        let (older, pair) = self.take(seq)?;
        self.dropped.unpaired += older;
        Some(pair)
    }

    /// Takes the pair `seq` and drops everything before it: the frames dropped, and the pair.
    fn take(&mut self, seq: u64) -> Option<(u64, (u64, F, M))> {
        let (frame, _) = self.frames.remove(&seq)?;
        let map = self.maps.remove(&seq)?;
        let older_frames = self.frames.range(..seq).count() as u64;
        self.dropped.stray += self.maps.range(..seq).count() as u64;
        self.frames.retain(|&s, _| s > seq);
        self.maps.retain(|&s, _| s > seq);
        self.done_upto = Some(seq);
        Some((older_frames, (seq, frame, map)))
    }

    /// Drops frames that waited longer than the wait at `now`; how many.
    pub fn expire(&mut self, now: Instant) -> u64 {
        let wait = self.wait;
        let before = self.frames.len();
        self.frames
            .retain(|_, (_, at)| now.saturating_duration_since(*at) <= wait);
        let n = (before - self.frames.len()) as u64;
        self.dropped.unpaired += n;
        n
    }

    /// When the oldest waiting frame expires, if one waits.
    pub fn next_deadline(&self) -> Option<Instant> {
        self.frames.values().map(|(_, at)| *at + self.wait).min()
    }

    /// Frames waiting.
    pub fn waiting(&self) -> usize {
        self.frames.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_is_only_paired_with_its_own_map() {
        let t0 = Instant::now();
        let mut p: Pairing<&str, &str> = Pairing::new(Duration::from_millis(100));
        p.frame(1, "f1", t0);
        p.companion(2, "m2");
        assert!(p.take_ready().is_none(), "frame 1 has no map yet");
        p.frame(2, "f2", t0);
        assert_eq!(p.take_ready(), Some((2, "f2", "m2")));
        // Frame 1 was older than the pair: dropped for a newer one, never paired with m2.
        assert_eq!(p.dropped.for_newer, 1);
        assert_eq!(p.waiting(), 0);
        // Its map arriving late is stray, as is a frame at or below what was done.
        p.companion(1, "m1");
        p.frame(2, "again", t0);
        assert_eq!(p.dropped.stray, 1);
        assert_eq!(p.dropped.for_newer, 2);
        assert!(p.take_ready().is_none());
    }

    #[test]
    fn in_order_pairing_takes_the_oldest_ready_frame() {
        let t0 = Instant::now();
        let mut p: Pairing<u64, u64> = Pairing::new(Duration::from_millis(100));
        for s in 1..=3 {
            p.frame(s, s, t0);
        }
        p.companion(3, 30);
        p.companion(2, 20);
        assert_eq!(p.take_oldest_ready(), Some((2, 2, 20)));
        // Frame 1 never got its companion: it can never be paired after 2.
        assert_eq!(p.dropped.unpaired, 1);
        assert_eq!(p.take_oldest_ready(), Some((3, 3, 30)));
        assert!(p.take_oldest_ready().is_none());
    }

    #[test]
    fn frames_without_a_map_expire_and_pending_is_bounded() {
        let t0 = Instant::now();
        let mut p: Pairing<u64, u64> = Pairing::new(Duration::from_millis(100));
        p.frame(5, 5, t0);
        assert_eq!(p.next_deadline(), Some(t0 + Duration::from_millis(100)));
        assert_eq!(p.expire(t0 + Duration::from_millis(50)), 0);
        assert_eq!(p.expire(t0 + Duration::from_millis(150)), 1);
        assert_eq!(p.dropped.unpaired, 1);
        for s in 10..10 + MAX_PENDING as u64 + 5 {
            p.frame(s, s, t0);
            p.companion(s + 1000, s);
        }
        assert_eq!(p.waiting(), MAX_PENDING);
        assert_eq!(p.dropped.unpaired, 1 + 5);
        assert_eq!(p.dropped.stray, 5);
    }
}
