//! Which peer machines are there: each bridge holds a zenoh liveliness token, so a peer's
//! token appearing or vanishing is its link coming up or going down. Changes are printed (the
//! launcher echoes them) and summed up in the line `gazeflow list` shows. A bridge whose graph
//! has ended declares a second token ([`announce_end`]), which zenoh replays to a peer that
//! relinks: the readers learn of the end even when the streams' own end markers were lost.

use gazeflow_graph::remote::{ended_key, presence_key};
use gazeflow_remote::zenoh::liveliness::LivelinessToken;
use gazeflow_remote::zenoh::pubsub::Subscriber;
use gazeflow_remote::zenoh::sample::SampleKind;
use gazeflow_remote::zenoh::{Session, Wait};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// One peer's link.
#[derive(Debug, Clone)]
pub struct Peer {
    /// Endpoints this machine dials to reach it (empty: it dials us).
    pub dials: Vec<String>,
    /// Linked since, or lost since (`None` = never seen).
    pub since: Option<Instant>,
    /// Whether it is linked now.
    pub up: bool,
    /// Times the link went down after being up.
    pub losses: u32,
    /// When it last went down.
    pub lost_at: Option<Instant>,
    /// When this machine heard that the peer's graph has ended.
    pub ended: Option<Instant>,
}

/// Peers by machine name, updated by zenoh's liveliness callbacks.
pub type Peers = Arc<Mutex<BTreeMap<String, Peer>>>;

/// This machine's presence and its watch on the peers' tokens, alive as long as it is kept.
pub struct Presence {
    _watches: (Subscriber<()>, Subscriber<()>),
    _token: LivelinessToken,
}

/// The peers (by name, with the endpoints this machine dials), none linked yet.
pub fn peers(peers: BTreeMap<String, Vec<String>>) -> Peers {
    Arc::new(Mutex::new(
        peers
            .into_iter()
            .map(|(name, dials)| {
                (
                    name,
                    Peer {
                        dials,
                        since: None,
                        up: false,
                        losses: 0,
                        lost_at: None,
                        ended: None,
                    },
                )
            })
            .collect(),
    ))
}

/// Watches the peers' presence and end tokens on `session` into `state`, and announces this
/// machine.
pub fn watch(
    session: &Session,
    graph: &str,
    machine: &str,
    state: &Peers,
) -> anyhow::Result<Presence> {
    let prefix = presence_key(graph, "");
    let cb_state = state.clone();
    let sub = session
        .liveliness()
        .declare_subscriber(format!("{prefix}*"))
        .history(true)
        .callback(move |s| {
            let key = s.key_expr().as_str().to_string();
            let Some(name) = key.strip_prefix(&prefix) else {
                return;
            };
            let Ok(mut peers) = cb_state.lock() else {
                return;
            };
            let Some(p) = peers.get_mut(name) else {
                return;
            };
            let now = Instant::now();
            match s.kind() {
                SampleKind::Put if !p.up => {
                    match p.since {
                        Some(t) if p.losses > 0 => tracing::info!(
                            "link to machine {name} back after {:.1} s",
                            now.duration_since(t).as_secs_f64()
                        ),
                        _ => tracing::info!("linked to machine {name}"),
                    }
                    p.up = true;
                    p.since = Some(now);
                }
                SampleKind::Delete if p.up && p.ended.is_some() => {
                    tracing::info!("machine {name} has finished");
                    p.up = false;
                    p.since = Some(now);
                }
                SampleKind::Delete if p.up => {
                    tracing::warn!(
                        "link to machine {name} lost; redialling, losses are counted per edge"
                    );
                    p.up = false;
                    p.losses += 1;
                    p.since = Some(now);
                    p.lost_at = Some(now);
                }
                _ => {}
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("cannot watch peers: {e}"))?;
    let ends = watch_ends(session, graph, state)?;
    let token = session
        .liveliness()
        .declare_token(presence_key(graph, machine))
        .wait()
        .map_err(|e| anyhow::anyhow!("cannot announce this machine: {e}"))?;
    Ok(Presence {
        _watches: (sub, ends),
        _token: token,
    })
}

/// Takes every linked peer as lost now, without counting a loss: this machine is replacing
/// its session, and the new one's watch sees the peers come back.
pub fn mark_down(state: &Peers) {
    let Ok(mut peers) = state.lock() else { return };
    let now = Instant::now();
    for p in peers.values_mut().filter(|p| p.up) {
        p.up = false;
        p.since = Some(now);
        p.lost_at = Some(now);
    }
}

/// Marks a peer's graph ended when its end token appears (also one declared before this
/// bridge started, or while the link was down: history and zenoh's replay on relink).
fn watch_ends(session: &Session, graph: &str, state: &Peers) -> anyhow::Result<Subscriber<()>> {
    let prefix = ended_key(graph, "");
    let state = state.clone();
    session
        .liveliness()
        .declare_subscriber(format!("{prefix}*"))
        .history(true)
        .callback(move |s| {
            if s.kind() != SampleKind::Put {
                return;
            }
            let key = s.key_expr().as_str().to_string();
            let Some(name) = key.strip_prefix(&prefix) else {
                return;
            };
            let Ok(mut peers) = state.lock() else { return };
            if let Some(p) = peers.get_mut(name).filter(|p| p.ended.is_none()) {
                tracing::info!("machine {name}'s graph has ended");
                p.ended = Some(Instant::now());
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("cannot watch the peers' ends: {e}"))
}

/// Tells the peers that this machine's graph has ended; the token must be kept until the
/// session closes.
pub fn announce_end(session: &Session, graph: &str, machine: &str) -> anyhow::Result<impl Sized> {
    session
        .liveliness()
        .declare_token(ended_key(graph, machine))
        .wait()
        .map_err(|e| anyhow::anyhow!("cannot announce this machine's end: {e}"))
}

/// Why `peer` is not linked, for a human: the dial probe's answer, or that it must dial us.
pub fn why_missing(peer: &str, p: &Peer) -> String {
    if p.dials.is_empty() {
        return format!("waiting for machine {peer} to connect to this machine");
    }
    let reasons: Vec<String> = p
        .dials
        .iter()
        .map(
            |e| match gazeflow_graph::probe::dial(e, Duration::from_millis(500)) {
                Ok(what) => format!("{e}: {what}, no gazeflow bridge answered yet"),
                Err(why) => format!("{e}: {why}"),
            },
        )
        .collect();
    format!("waiting for machine {peer} at {}", reasons.join("; "))
}

/// The line for `gazeflow list`.
pub fn summary(peers: &Peers) -> String {
    let Ok(peers) = peers.lock() else {
        return String::new();
    };
    let now = Instant::now();
    peers
        .iter()
        .map(|(name, p)| {
            let secs = p
                .since
                .map(|t| now.duration_since(t).as_secs())
                .unwrap_or(0);
            match (p.up, p.since) {
                (true, _) => format!("{name}: linked {secs} s ({} losses)", p.losses),
                (false, Some(_)) => format!("{name}: lost {secs} s ago"),
                (false, None) => format!("{name}: not linked yet"),
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Whether every peer is linked.
pub fn all_up(peers: &Peers) -> bool {
    peers
        .lock()
        .map(|p| p.values().all(|p| p.up))
        .unwrap_or(false)
}
