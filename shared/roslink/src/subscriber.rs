//! A ROS 1 topic the node reads.

use crate::status::LinkStatus;
use crate::supervise::{self, Role, Served};
use crate::{Config, LinkError};
use bytes::Bytes;
use crossbeam_channel::{Receiver, Sender, TrySendError};
use roslibrust_ros1::{MasterClient, NodeHandle, SubscriberAny, SystemState};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;
use tokio::sync::oneshot;

/// Receives message bodies (ROS 1 serialised, length prefix removed) from one topic of any
/// type (the subscription asks for `*`, as `rospy.AnyMsg` does).
pub struct SubscriberLink {
    rx: Receiver<Bytes>,
    stop: Option<oneshot::Sender<()>>,
    status: Arc<LinkStatus>,
    thread: Option<JoinHandle<()>>,
    master_uri: String,
}

impl SubscriberLink {
    /// Starts the link; at most `queue` messages wait for the node, older ones are dropped
    /// and counted when it falls behind (a camera wants the newest frame, not a backlog).
    pub fn start(cfg: Config, queue: usize) -> Result<Self, LinkError> {
        let queue = queue.max(1);
        let (tx, rx) = crossbeam_channel::bounded(queue);
        let (stop_tx, stop_rx) = oneshot::channel();
        let status = Arc::new(LinkStatus::default());
        let master_uri = cfg.master_uri.clone();
        let role = Subscribe {
            topic: cfg.topic.clone(),
            queue,
            tx,
            oldest: rx.clone(),
            stop: stop_rx,
            sub: None,
            status: status.clone(),
        };
        let thread_status = status.clone();
        let thread = std::thread::Builder::new()
            .name("ros-subscriber".into())
            .spawn(move || supervise::run(cfg, role, thread_status))?;
        Ok(Self {
            rx,
            stop: Some(stop_tx),
            status,
            thread: Some(thread),
            master_uri,
        })
    }

    /// The next message body, or `None` after `timeout` without one.
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Bytes> {
        self.rx.recv_timeout(timeout).ok()
    }

    /// What the link has done.
    pub fn status(&self) -> &LinkStatus {
        &self.status
    }

    /// One line for the node's note.
    pub fn summary(&self) -> String {
        self.status.summary(&self.master_uri)
    }
}

impl Drop for SubscriberLink {
    fn drop(&mut self) {
        self.stop = None;
        if let Some(thread) = self.thread.take() {
            if thread.join().is_err() {
                tracing::error!("the ROS subscriber's thread panicked");
            }
        }
    }
}

/// The supervisor's side of a subscriber.
struct Subscribe {
    topic: String,
    queue: usize,
    tx: Sender<Bytes>,
    /// The node's end too, to drop the oldest waiting message when the queue is full.
    oldest: Receiver<Bytes>,
    stop: oneshot::Receiver<()>,
    sub: Option<SubscriberAny>,
    status: Arc<LinkStatus>,
}

impl Subscribe {
    /// Hands one received frame to the node; `Some` when the node side is gone.
    fn deliver(&self, framed: Bytes) -> Option<Served> {
        let Some(body) = unframe(framed) else {
            self.status.count_malformed();
            return None;
        };
        let mut body = body;
        loop {
            match self.tx.try_send(body) {
                Ok(()) => {
                    self.status.count_message();
                    return None;
                }
                Err(TrySendError::Full(back)) => {
                    if self.oldest.try_recv().is_ok() {
                        self.status.count_dropped(1);
                    }
                    body = back;
                }
                Err(TrySendError::Disconnected(_)) => return Some(Served::Stop),
            }
        }
    }
}

impl Role for Subscribe {
    fn what(&self) -> String {
        format!("subscribed to {}", self.topic)
    }

    async fn register(&mut self, nh: &NodeHandle) -> Result<(), String> {
        let s = nh
            .subscribe_any(&self.topic, self.queue)
            .await
            .map_err(|e| format!("cannot subscribe to {}: {e}", self.topic))?;
        self.sub = Some(s);
        Ok(())
    }

    fn listed(&self, state: &SystemState, node: &str) -> bool {
        state.is_subscribed(&self.topic, node)
    }

    async fn reregister(&mut self, master: &MasterClient, node_uri: &str) -> Result<(), String> {
        let publishers = master
            .register_subscriber(&self.topic, "*")
            .await
            .map_err(|e| e.to_string())?;
        // Publishers that registered with the new master before us: our node learns of them
        // the way it learns of later ones, through its own `publisherUpdate`.
        if publishers.is_empty() {
            return Ok(());
        }
        publisher_update(node_uri, &self.topic, publishers).await
    }

    async fn step(&mut self) -> Option<Served> {
        let Some(sub) = self.sub.as_mut() else {
            return Some(Served::Reconnect);
        };
        tokio::select! {
            _ = &mut self.stop => Some(Served::Stop),
            m = sub.next() => match m {
                Some(Ok(framed)) => self.deliver(framed),
                // A raw subscription's only error is falling behind ("... N messages were
                // skipped"); the error type is not exported, so the count is read off its text.
                Some(Err(e)) => {
                    let text = e.to_string();
                    let n = text.split_whitespace().find_map(|w| w.parse().ok());
                    self.status.count_dropped(n.unwrap_or(1));
                    None
                }
                None => Some(Served::Reconnect),
            },
        }
    }

    async fn idle(&mut self) {
        let _ = (&mut self.stop).await;
    }

    async fn release(&mut self, _stopping: bool) {
        self.sub = None;
    }
}

/// Calls `publisherUpdate` on a node's XML-RPC server, as a master does.
async fn publisher_update(
    node_uri: &str,
    topic: &str,
    publishers: Vec<String>,
) -> Result<(), String> {
    let list: Vec<serde_xmlrpc::Value> = publishers.into_iter().map(Into::into).collect();
    let body = serde_xmlrpc::request_to_string(
        "publisherUpdate",
        vec!["/master".into(), topic.into(), list.into()],
    )
    .map_err(|e| e.to_string())?;
    let response = reqwest::Client::new()
        .post(node_uri)
        .body(body)
        .send()
        .await
        .map_err(|e| format!("publisherUpdate to {node_uri}: {e}"))?;
    if !response.status().is_success() {
        return Err(format!(
            "publisherUpdate to {node_uri}: HTTP {}",
            response.status()
        ));
    }
    Ok(())
}

/// The body of one TCPROS frame (4-byte length, then exactly that many bytes), or `None`
/// when the length does not match.
fn unframe(framed: Bytes) -> Option<Bytes> {
    let len = u32::from_le_bytes(framed.get(..4)?.try_into().ok()?) as usize;
    (framed.len() == len + 4).then(|| framed.slice(4..))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_with_a_wrong_length_are_not_messages() {
        let ok = Bytes::from_static(&[2, 0, 0, 0, 9, 8]);
        assert_eq!(unframe(ok).as_deref(), Some(&[9u8, 8][..]));
        assert!(unframe(Bytes::from_static(&[5, 0, 0, 0, 9])).is_none());
        assert!(unframe(Bytes::from_static(&[0, 0])).is_none());
        assert_eq!(
            unframe(Bytes::from_static(&[0, 0, 0, 0])).as_deref(),
            Some(&[][..])
        );
    }
}
