//! A machine's bridge: the one process that links this machine's part of a graph with the
//! others over zenoh. `gazeflow run --machine NAME` adds it (id `remote.NAME`), supervised with
//! `restart: always`; it is never written in a graph file.
//!
//! Start-up: open the zenoh session, declare every stream, then wait (up to the launcher's
//! `--remote-wait`) until every peer machine is linked and every outgoing stream has its
//! subscriber, printing what is missing and why; only then join the start-up barrier, so no
//! first frame is lost to a peer that is still starting. After that a link that drops is
//! redialled by zenoh while the graph runs on; what the gap lost is counted per stream. A
//! relink that zenoh wedges (the streams stay silent though the link is back) is mended with
//! a new session ([`mend`]).
//!
//! End: every outgoing stream sends its end marker, and the bridge declares that this
//! machine's graph has ended (a liveliness token zenoh replays on relink). A stream from
//! another machine ends here on its marker, or once that machine's graph has ended and the
//! stream has been quiet for [`QUIET`], or once that machine has been unlinked for
//! `--remote-give-up` seconds: no graph waits forever for an end a link flap lost.

mod egress;
mod ingress;
mod links;
mod mend;
mod stamps;

use anyhow::{Context, Result};
use gazeflow_graph::remote::BridgeParams;
use gazeflow_node::{Event, Node};
use std::time::{Duration, Instant};

fn main() -> Result<()> {
    if std::env::args().any(|a| a == "--help" || a == "-h" || a == "--describe") {
        println!("{}", include_str!("../node.yaml"));
        return Ok(());
    }
    let config = gazeflow_node::config_from_env()?;
    let params: BridgeParams =
        serde_json::from_value(serde_json::Value::Object(config.params.clone()))
            .context("bridge params")?;
    let wait_s = std::env::var("GAZEFLOW_START_WAIT_S")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(params.start_wait_s);
    let session = gazeflow_remote::session::open(&params.zenoh)?;
    let peers = links::peers(params.peers.clone());
    let presence = links::watch(&session, &params.graph, &params.machine, &peers)?;
    let queue: ingress::Queue = Default::default();
    if let Ok(mut q) = queue.0.lock() {
        q.resize_with(params.ingress.len(), Default::default);
    }
    let mut incoming = Vec::new();
    for (i, edge) in params.ingress.iter().enumerate() {
        incoming.push(ingress::declare(&session, edge.clone(), i, &queue)?);
    }
    let mut outgoing = Vec::new();
    for edge in &params.egress {
        outgoing.push(egress::Egress::declare(&session, edge.clone())?);
    }
    wait_for_peers(&peers, &outgoing, wait_s);

    let link_names: Vec<String> = params.ingress.iter().map(|e| e.output.clone()).collect();
    let mut node = Node::with_links(config, None, &link_names)?;
    for inc in &mut incoming {
        inc.output = Some(node.take_output(&inc.edge.output)?);
        inc.counter = node.link_counter(&inc.edge.output);
    }
    let give_up = Duration::from_secs_f64(params.give_up_s.max(0.0));
    let mut link = mend::Link::new(session, presence);
    pump(
        &mut node,
        (&mut incoming, &mut outgoing),
        (&mut link, &queue, &params),
        (&peers, give_up),
    )?;
    // The graph here is stopping: its streams end for the readers elsewhere too.
    for out in &mut outgoing {
        out.end();
    }
    let ended = match links::announce_end(link.session(), &params.graph, &params.machine) {
        Ok(token) => Some(token),
        Err(e) => {
            tracing::warn!("{e:#}");
            None
        }
    };
    for out in &mut outgoing {
        out.flush(Duration::from_secs(2), &peers);
    }
    drop(incoming);
    drop(outgoing);
    drop(ended);
    drop(node);
    mend::close(link.session());
    drop(link);
    stamps::write(&params.machine);
    Ok(())
}

/// Moves samples both ways until the graph here stops: this machine's outputs to zenoh, the
/// peers' samples into loans; errors are logged at most once a second.
fn pump(
    node: &mut Node,
    (incoming, outgoing): (&mut [ingress::Ingress], &mut [egress::Egress]),
    (link, queue, params): (&mut mend::Link, &ingress::Queue, &BridgeParams),
    (peers, give_up): (&links::Peers, Duration),
) -> Result<()> {
    let mut last_note = Instant::now() - Duration::from_secs(1);
    let mut last_error = Instant::now() - Duration::from_secs(2);
    let mut report = |e: anyhow::Error| {
        if last_error.elapsed() > Duration::from_secs(1) {
            tracing::warn!("{e:#}");
            last_error = Instant::now();
        }
    };
    while !node.should_stop() {
        let event = if node.is_finished() {
            ingress::wait(queue, Duration::from_millis(100));
            None
        } else {
            node.recv_timeout(Duration::from_millis(100))?
        };
        match event {
            Some(Event::Input(msg)) => {
                if let Some(out) = outgoing.iter_mut().find(|o| *o.edge.input == *msg.input) {
                    stamps::mark(msg.header.publish_ns, stamps::Stage::Taken);
                    if let Err(e) = out.send(msg) {
                        report(e);
                    }
                }
            }
            Some(Event::InputClosed { input }) => {
                if let Some(out) = outgoing.iter_mut().find(|o| *o.edge.input == *input) {
                    out.end();
                }
            }
            _ => {}
        }
        for taken in ingress::take_all(queue) {
            if let Err(e) = incoming[taken.stream].handle(&taken) {
                report(e);
            }
        }
        if last_note.elapsed() > Duration::from_millis(500) {
            node.set_note(Some(links::summary(peers)));
            end_orphans(incoming, peers, give_up);
            let why = link
                .settled()
                .then(|| mend::wedged(incoming, peers))
                .flatten();
            if let Some(why) = why.or_else(|| link.stuck_redial(peers)) {
                tracing::warn!("{why}: opening a new zenoh session");
                let streams = (&mut *incoming, &mut *outgoing);
                if let Err(e) = link.reopen(params, peers, streams, queue) {
                    report(e);
                }
            }
            last_note = Instant::now();
        }
    }
    Ok(())
}

/// How long a stream from a machine whose graph has ended may stay quiet before it ends here
/// without its marker (its last samples may still be on their way after the end token).
const QUIET: Duration = Duration::from_secs(2);

/// Ends the streams whose end marker cannot come any more: their machine's graph has ended
/// and they have been quiet for [`QUIET`], or their machine was linked and has been unlinked
/// for `give_up`. Says which and why.
fn end_orphans(incoming: &mut [ingress::Ingress], peers: &links::Peers, give_up: Duration) {
    let why: Vec<Option<String>> = {
        let Ok(p) = peers.lock() else { return };
        incoming
            .iter()
            .map(|inc| {
                let peer = p.get(&inc.edge.from).filter(|_| !inc.ended)?;
                let from = &inc.edge.from;
                if peer.ended.is_some_and(|t| t.elapsed() >= QUIET)
                    && inc.last_sample.elapsed() >= QUIET
                {
                    return Some(format!(
                        "machine {from}'s graph has ended: {} ends here without its end marker (lost with the link)",
                        inc.edge.output
                    ));
                }
                let lost = peer.since.filter(|_| !peer.up && peer.losses > 0)?;
                (lost.elapsed() >= give_up).then(|| {
                    format!(
                        "machine {from} unlinked for {:.0} s: {} ends here (--remote-give-up sets how long a link may be down)",
                        lost.elapsed().as_secs_f64(),
                        inc.edge.output
                    )
                })
            })
            .collect()
    };
    for (inc, why) in incoming.iter_mut().zip(why) {
        if let Some(why) = why {
            tracing::warn!("{why}");
            inc.end();
        }
    }
}

/// Holds the start until every peer is linked and every outgoing stream has a subscriber, or
/// `wait_s` passed; says every few seconds what is missing.
fn wait_for_peers(peers: &links::Peers, outgoing: &[egress::Egress], wait_s: f64) {
    let start = Instant::now();
    let deadline = start + Duration::from_secs_f64(wait_s.max(0.0));
    let mut next_say = start + Duration::from_secs(2);
    loop {
        let ready = links::all_up(peers) && outgoing.iter().all(|o| o.matched());
        if ready {
            return;
        }
        let now = Instant::now();
        if now >= deadline {
            let missing = missing(peers);
            if !missing.is_empty() {
                tracing::warn!(
                    "starting without machine {}: its edges start when it connects",
                    missing.join(", ")
                );
            }
            return;
        }
        if now >= next_say {
            if let Ok(p) = peers.lock() {
                for (name, peer) in p.iter().filter(|(_, p)| !p.up) {
                    tracing::info!(
                        "{} ({:.0} of {:.0} s)",
                        links::why_missing(name, peer),
                        now.duration_since(start).as_secs_f64(),
                        wait_s
                    );
                }
            }
            next_say = now + Duration::from_secs(5);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn missing(peers: &links::Peers) -> Vec<String> {
    peers
        .lock()
        .map(|p| {
            p.iter()
                .filter(|(_, p)| !p.up)
                .map(|(n, _)| n.clone())
                .collect()
        })
        .unwrap_or_default()
}
