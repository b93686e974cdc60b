//! A ROS 1 topic the node publishes on.

use crate::status::LinkStatus;
use crate::supervise::{self, Role, Served};
use crate::{Config, LinkError};
use roslibrust_ros1::{MasterClient, NodeHandle, PublisherAny, SystemState};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;
use tokio::sync::mpsc;

/// Messages waiting for the supervisor; a node that publishes faster than TCPROS writes loses
/// the newest (counted), it never waits.
const QUEUE: usize = 16;
/// Time the last messages get to leave before the link's node goes away.
const FLUSH: Duration = Duration::from_millis(300);

/// Publishes message bodies (ROS 1 serialised, without the length prefix) on one topic.
pub struct PublisherLink {
    tx: Option<mpsc::Sender<Vec<u8>>>,
    status: Arc<LinkStatus>,
    thread: Option<JoinHandle<()>>,
    master_uri: String,
}

impl PublisherLink {
    /// Starts the link; it registers in the background (see [`LinkStatus::registered`]).
    /// `definition` is the type's full text as `gendeps --cat` prints it: roslibrust derives
    /// the md5 sum subscribers check from it.
    pub fn start(cfg: Config, msg_type: &str, definition: &str) -> Result<Self, LinkError> {
        let (tx, rx) = mpsc::channel(QUEUE);
        let status = Arc::new(LinkStatus::default());
        let master_uri = cfg.master_uri.clone();
        let role = Publish {
            topic: cfg.topic.clone(),
            msg_type: msg_type.to_string(),
            definition: definition.to_string(),
            rx,
            publisher: None,
            status: status.clone(),
        };
        let thread_status = status.clone();
        let thread = std::thread::Builder::new()
            .name("ros-publisher".into())
            .spawn(move || supervise::run(cfg, role, thread_status))?;
        Ok(Self {
            tx: Some(tx),
            status,
            thread: Some(thread),
            master_uri,
        })
    }

    /// Queues one message body; false when it was dropped (queue full, counted).
    pub fn publish(&self, body: Vec<u8>) -> bool {
        let Some(tx) = &self.tx else { return false };
        match tx.try_send(body) {
            Ok(()) => true,
            Err(_) => {
                self.status.count_dropped(1);
                false
            }
        }
    }

    /// What the link has done.
    pub fn status(&self) -> &LinkStatus {
        &self.status
    }

    /// One line for the node's note.
    pub fn summary(&self) -> String {
        self.status.summary(&self.master_uri)
    }

    /// Sends what is queued, unregisters and stops the link's thread.
    pub fn close(mut self) {
        self.shut();
    }

    fn shut(&mut self) {
        self.tx = None;
        if let Some(thread) = self.thread.take() {
            if thread.join().is_err() {
                tracing::error!("the ROS publisher's thread panicked");
            }
        }
    }
}

impl Drop for PublisherLink {
    fn drop(&mut self) {
        self.shut();
    }
}

/// The supervisor's side of a publisher.
struct Publish {
    topic: String,
    msg_type: String,
    definition: String,
    rx: mpsc::Receiver<Vec<u8>>,
    publisher: Option<PublisherAny>,
    status: Arc<LinkStatus>,
}

impl Role for Publish {
    fn what(&self) -> String {
        format!("publishing {} ({})", self.topic, self.msg_type)
    }

    async fn register(&mut self, nh: &NodeHandle) -> Result<(), String> {
        let p = nh
            .advertise_any(&self.topic, &self.msg_type, &self.definition, QUEUE, false)
            .await
            .map_err(|e| format!("cannot advertise {}: {e}", self.topic))?;
        self.publisher = Some(p);
        Ok(())
    }

    fn listed(&self, state: &SystemState, node: &str) -> bool {
        state.is_publishing(&self.topic, node)
    }

    async fn reregister(&mut self, master: &MasterClient, _node_uri: &str) -> Result<(), String> {
        // The master tells the subscribers it knows about us itself.
        master
            .register_publisher(&self.topic, &self.msg_type)
            .await
            .map(drop)
            .map_err(|e| e.to_string())
    }

    async fn step(&mut self) -> Option<Served> {
        let Some(body) = self.rx.recv().await else {
            return Some(Served::Stop);
        };
        let Some(p) = &self.publisher else {
            self.status.count_dropped(1);
            return None;
        };
        let framed = framed(&body);
        match p.publish(&framed).await {
            Ok(()) => self.status.count_message(),
            Err(e) => {
                self.status.count_dropped(1);
                tracing::warn!("publishing on {} failed: {e}", self.topic);
            }
        }
        None
    }

    async fn idle(&mut self) {
        while self.rx.recv().await.is_some() {
            self.status.count_dropped(1);
        }
    }

    async fn release(&mut self, stopping: bool) {
        if stopping {
            tokio::time::sleep(FLUSH).await;
        }
        self.publisher = None;
    }
}

/// The body behind its 4-byte little-endian length, as TCPROS sends it.
fn framed(body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(body);
    out
}

#[cfg(test)]
mod tests {
    use gazeflow_ros1::msgs::AckermannDriveStamped;

    #[test]
    fn the_definition_gives_the_md5_subscribers_check() {
        // roslibrust derives the connection header's md5 from the text we hand it.
        let md5 = roslibrust_common::md5sum::from_message_definition(
            AckermannDriveStamped::TYPE,
            AckermannDriveStamped::DEFINITION,
        )
        .expect("md5");
        assert_eq!(md5, AckermannDriveStamped::MD5);
    }

    #[test]
    fn without_a_master_sends_never_block_and_close_returns() {
        // Port 1 on loopback: nothing listens, every attempt is refused at once.
        let cfg = crate::Config::new("http://127.0.0.1:1", "gazeflow_test", "/nav").expect("cfg");
        let link = super::PublisherLink::start(
            cfg,
            AckermannDriveStamped::TYPE,
            AckermannDriveStamped::DEFINITION,
        )
        .expect("start");
        for _ in 0..100 {
            link.publish(AckermannDriveStamped::default().encode());
        }
        // Every message is discarded (no master) or refused (queue full), none kept back.
        let waited = std::time::Instant::now();
        while link.status().dropped() < 100 && waited.elapsed().as_secs() < 10 {
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        assert_eq!(link.status().dropped(), 100);
        assert!(!link.status().registered());
        assert_eq!(link.status().messages(), 0);
        assert!(
            link.summary().contains("not registered, retrying"),
            "{}",
            link.summary()
        );
        let started = std::time::Instant::now();
        link.close();
        // A hang would never return; the bound only keeps a broken build from waiting forever.
        assert!(started.elapsed() < std::time::Duration::from_secs(10));
    }

    #[test]
    fn bodies_go_out_behind_their_length() {
        assert_eq!(super::framed(&[7, 8, 9]), vec![3, 0, 0, 0, 7, 8, 9]);
    }
}
