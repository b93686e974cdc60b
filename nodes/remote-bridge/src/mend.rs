//! A relink that zenoh wedges, mended by a new session. zenoh 1.10.2 can close the old
//! transport to a peer while the peer's redial is being accepted (the old transport's send
//! was blocked when its lease expired; docs/remote.md, "Known limits"). Two states follow:
//! the listening side keeps the new transport alive (keep-alives, the peers' tokens) but
//! routes no data over it, or the dialling side loses the new transport at once and never
//! dials again. The first shows as a stream that flowed up to the loss and has carried
//! nothing for [`SILENT_AFTER_RELINK`] since its machine came back; the second as a machine
//! this one dials, unlinked for [`UNLINKED_WHILE_REACHABLE`] while its endpoint answers a
//! plain TCP dial. Either way this machine closes its session and opens a new one, with a
//! new zenoh id, so both machines build their routes afresh; its streams are declared again
//! on it.

use crate::links::{self, Peer, Peers, Presence};
use crate::{egress::Egress, ingress::Ingress, ingress::Queue};
use anyhow::Result;
use gazeflow_graph::remote::BridgeParams;
use gazeflow_remote::zenoh::Session;
use std::time::{Duration, Instant};

/// How long a stream that flowed up to the loss may stay silent once its machine is back: a
/// camera-rate stream has sent 60 frames by then, and each side sees the relink at its own
/// time (under load seconds apart).
pub const SILENT_AFTER_RELINK: Duration = Duration::from_secs(2);

/// How recently before the loss was noticed a stream must have carried a sample to count as
/// flowing: zenoh notices a loss a lease (3 s) after the last sample crossed.
const FLOWING: Duration = Duration::from_secs(10);

/// How long a machine this one dials may stay unlinked, its endpoint answering, before the
/// session is replaced: zenoh redials it every second at the most.
pub const UNLINKED_WHILE_REACHABLE: Duration = Duration::from_secs(4);

/// How often an unlinked machine's endpoint is dialled to see whether it answers.
const PROBE_EVERY: Duration = Duration::from_secs(2);

/// A dial of a stuck machine's endpoints, in a thread of its own (it may take a while on a
/// link that drops packets); answers the machine's name if an endpoint accepted.
struct Probe {
    started: Instant,
    answer: std::sync::mpsc::Receiver<Option<String>>,
}

/// This machine's zenoh session and its presence on it.
pub struct Link {
    session: Session,
    presence: Option<Presence>,
    probe: Option<Probe>,
    /// When the session was last replaced: a new one gets its own time to link.
    reopened: Option<Instant>,
}

impl Link {
    /// The session opened at the start.
    pub fn new(session: Session, presence: Presence) -> Self {
        Self {
            session,
            presence: Some(presence),
            probe: None,
            reopened: None,
        }
    }

    /// Whether the session is old enough to be judged: a new one gets
    /// [`UNLINKED_WHILE_REACHABLE`] to link before it may be replaced again.
    pub fn settled(&self) -> bool {
        self.reopened
            .is_none_or(|t| t.elapsed() >= UNLINKED_WHILE_REACHABLE)
    }

    /// Why the session must be replaced because a machine it dials does not come back though
    /// its endpoint answers (see the module), once a probe has said so; starts the probes.
    pub fn stuck_redial(&mut self, peers: &Peers) -> Option<String> {
        if let Some(p) = &self.probe {
            match p.answer.try_recv() {
                Ok(Some(name)) => {
                    self.probe = None;
                    let still = peers.lock().ok()?.get(&name).is_some_and(|p| !p.up);
                    return still.then(|| {
                        format!(
                            "machine {name} unlinked for {:.0} s though its endpoint answers (zenoh stopped redialling)",
                            UNLINKED_WHILE_REACHABLE.as_secs_f64()
                        )
                    });
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => return None,
                _ if p.started.elapsed() < PROBE_EVERY => return None,
                _ => self.probe = None,
            }
        }
        if !self.settled() {
            return None;
        }
        let now = Instant::now();
        let (name, dials) = {
            let p = peers.lock().ok()?;
            let (name, peer) = p.iter().find(|(_, p)| unlinked_too_long(p, now))?;
            (name.clone(), peer.dials.clone())
        };
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let answers = dials
                .iter()
                .any(|e| gazeflow_graph::probe::dial(e, Duration::from_millis(500)).is_ok());
            let _ = tx.send(answers.then_some(name));
        });
        self.probe = Some(Probe {
            started: Instant::now(),
            answer: rx,
        });
        None
    }

    /// The session in use.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// Closes the session and opens a new one from the same plan: presence, subscribers and
    /// publishers declared again on it. A machine that listens needs its port back, so the
    /// new session is tried for a few seconds.
    pub fn reopen(
        &mut self,
        params: &BridgeParams,
        peers: &Peers,
        (incoming, outgoing): (&mut [Ingress], &mut [Egress]),
        queue: &Queue,
    ) -> Result<()> {
        links::mark_down(peers);
        self.reopened = Some(Instant::now());
        self.presence = None;
        close(&self.session);
        let mut tries = 0;
        let session = loop {
            match gazeflow_remote::session::open(&params.zenoh) {
                Ok(s) => break s,
                Err(e) if tries < 20 => {
                    tracing::debug!("new session: {e}; trying again");
                    tries += 1;
                    std::thread::sleep(Duration::from_millis(250));
                }
                Err(e) => return Err(e.into()),
            }
        };
        self.presence = Some(links::watch(
            &session,
            &params.graph,
            &params.machine,
            peers,
        )?);
        for inc in incoming.iter_mut() {
            inc.rebind(&session, queue)?;
        }
        for out in outgoing.iter_mut() {
            out.rebind(&session)?;
        }
        self.session = session;
        Ok(())
    }
}

/// Closes a session, waiting at most a second: over a link that is down, zenoh's close
/// waits out its own timeout (10 s), longer than the launcher's grace, and the peers notice
/// the end by the lease anyway.
pub fn close(session: &Session) {
    let session = session.clone();
    let (done, closed) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = gazeflow_remote::zenoh::Wait::wait(session.close());
        let _ = done.send(());
    });
    if closed.recv_timeout(Duration::from_secs(1)).is_err() {
        tracing::info!("the zenoh session did not close within 1 s (a link is down); leaving");
    }
}

/// Whether `peer`, which this machine dials, has been unlinked after a loss for
/// [`UNLINKED_WHILE_REACHABLE`] (its graph not ended).
fn unlinked_too_long(peer: &Peer, now: Instant) -> bool {
    let lost = peer.since.filter(|_| !peer.up && peer.lost_at.is_some());
    !peer.dials.is_empty()
        && peer.ended.is_none()
        && lost.is_some_and(|t| now.saturating_duration_since(t) >= UNLINKED_WHILE_REACHABLE)
}

/// Why the session must be replaced, if a stream shows a wedged relink (see the module).
pub fn wedged(incoming: &[Ingress], peers: &Peers) -> Option<String> {
    let p = peers.lock().ok()?;
    let now = Instant::now();
    incoming.iter().filter(|inc| !inc.ended).find_map(|inc| {
        let peer = p.get(&inc.edge.from)?;
        silent_after_relink(peer, inc.last_sample, now).then(|| {
            format!(
                "{} carried nothing for {:.1} s since machine {} came back, and flowed until the link was lost",
                inc.edge.output,
                peer.since.map_or(0.0, |t| now.duration_since(t).as_secs_f64()),
                inc.edge.from
            )
        })
    })
}

/// Whether a stream from `peer` whose last sample came at `last_sample` shows a wedged
/// relink at `now`: back after a loss for [`SILENT_AFTER_RELINK`], nothing since, and
/// flowing up to the loss. A machine whose graph has ended sends nothing more: its silence
/// is no evidence.
fn silent_after_relink(peer: &Peer, last_sample: Instant, now: Instant) -> bool {
    let (Some(back), Some(lost)) = (peer.since.filter(|_| peer.up), peer.lost_at) else {
        return false;
    };
    if peer.ended.is_some() {
        return false;
    }
    let quiet_since_back = last_sample < back;
    let long_enough = now.saturating_duration_since(back) >= SILENT_AFTER_RELINK;
    let flowing_at_loss = last_sample + FLOWING >= lost;
    quiet_since_back && long_enough && flowing_at_loss
}

#[cfg(test)]
mod tests {
    use super::*;

    fn peer(up: bool, lost: Instant, back: Instant) -> Peer {
        Peer {
            dials: Vec::new(),
            since: Some(back),
            up,
            losses: 1,
            lost_at: Some(lost),
            ended: None,
        }
    }

    #[test]
    fn a_dialled_machine_unlinked_long_after_a_loss_is_worth_a_probe() {
        let t0 = Instant::now();
        let lost = t0 + Duration::from_secs(10);
        let long = lost + UNLINKED_WHILE_REACHABLE;
        let dialled = Peer {
            dials: vec!["tcp/10.0.0.1:7447".into()],
            ..peer(false, lost, lost)
        };
        assert!(unlinked_too_long(&dialled, long));
        assert!(!unlinked_too_long(&dialled, lost + Duration::from_secs(1)));
        // A machine that dials us, one that is linked, one never lost, or one whose graph
        // ended: not ours to chase.
        assert!(!unlinked_too_long(&peer(false, lost, lost), long));
        let up = Peer {
            up: true,
            ..dialled.clone()
        };
        assert!(!unlinked_too_long(&up, long));
        let never = Peer {
            lost_at: None,
            ..dialled.clone()
        };
        assert!(!unlinked_too_long(&never, long));
        let ended = Peer {
            ended: Some(lost),
            ..dialled
        };
        assert!(!unlinked_too_long(&ended, long));
    }

    #[test]
    fn a_stream_that_flowed_until_the_loss_and_not_since_the_relink_is_wedged() {
        let t0 = Instant::now();
        let lost = t0 + Duration::from_secs(60);
        let back = lost + Duration::from_secs(2);
        let later = back + SILENT_AFTER_RELINK;
        // zenoh notices the loss a lease after the last sample crossed.
        let flowing = lost - Duration::from_secs(3);
        assert!(silent_after_relink(&peer(true, lost, back), flowing, later));
        // Not yet long enough, still down, or a sample since the relink: not wedged.
        assert!(!silent_after_relink(&peer(true, lost, back), flowing, back));
        assert!(!silent_after_relink(
            &peer(false, lost, back),
            flowing,
            later
        ));
        let fresh = back + Duration::from_millis(40);
        assert!(!silent_after_relink(&peer(true, lost, back), fresh, later));
        // A stream that was already quiet long before the loss (a finished source) is not
        // evidence, and a stream silent that long stops making new sessions.
        assert!(!silent_after_relink(&peer(true, lost, back), t0, later));
        let reopened = flowing + FLOWING + Duration::from_millis(100);
        let again = reopened + Duration::from_millis(300);
        let after = again + SILENT_AFTER_RELINK;
        assert!(!silent_after_relink(
            &peer(true, reopened, again),
            flowing,
            after
        ));
        // Never linked after a loss: nothing to judge.
        let never = Peer {
            lost_at: None,
            ..peer(true, lost, back)
        };
        assert!(!silent_after_relink(&never, flowing, later));
        // A machine whose graph has ended is silent for a reason.
        let ended = Peer {
            ended: Some(back),
            ..peer(true, lost, back)
        };
        assert!(!silent_after_relink(&ended, flowing, later));
    }
}
