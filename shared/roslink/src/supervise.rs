//! The loop every link runs on its own thread: connect and register (retrying while there is
//! no master), serve, watch the master, and register again with a master that forgot us (a
//! restarted `roscore`) from the same node, so the connections made before stay up.

use crate::status::LinkStatus;
use crate::Config;
use roslibrust_ros1::{MasterClient, NodeHandle, SystemState};
use std::sync::Arc;
use std::time::Duration;
use tokio::time::{sleep, timeout, MissedTickBehavior};

/// Pause between connection attempts while there is no master.
const RETRY: Duration = Duration::from_secs(1);
/// How long one attempt to reach the master and register may take (a host that drops
/// packets would otherwise hold us for the TCP timeout).
const ATTEMPT: Duration = Duration::from_secs(3);
/// How often the master is asked whether it still lists us.
const WATCH: Duration = Duration::from_secs(1);
/// Failed attempts between two "still no master" warnings (one every half minute).
const WARN_EVERY: u64 = 30;

/// Why serving ended.
pub(crate) enum Served {
    /// The node side closed the link.
    Stop,
    /// The link's node shut down under us: start a new one.
    Reconnect,
}

/// A publisher's or subscriber's part of the loop.
pub(crate) trait Role {
    /// "publishing /nav", for messages.
    fn what(&self) -> String;
    /// Advertises or subscribes through a fresh node.
    async fn register(&mut self, nh: &NodeHandle) -> Result<(), String>;
    /// Whether the master's state lists our registration.
    fn listed(&self, state: &SystemState, node: &str) -> bool;
    /// Registers the running node's topic with a master that forgot it; `node_uri` is the
    /// node's own XML-RPC address.
    async fn reregister(&mut self, master: &MasterClient, node_uri: &str) -> Result<(), String>;
    /// Waits for and handles one message; `Some` ends serving. Must be cancel-safe up to its
    /// first await.
    async fn step(&mut self) -> Option<Served>;
    /// Waits while there is no master (discarding what the node sends); returns when the
    /// node side closed the link.
    async fn idle(&mut self);
    /// Drops the registration's handles before the node they belong to goes.
    async fn release(&mut self, stopping: bool);
}

/// Runs `role` on a single-threaded runtime until the node side closes it.
pub(crate) fn run(cfg: Config, mut role: impl Role, status: Arc<LinkStatus>) {
    let rt = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            tracing::error!("cannot start the ROS link's runtime: {e}");
            return;
        }
    };
    rt.block_on(async move {
        while let Some((nh, master)) = connect(&cfg, &mut role, &status).await {
            let served = serve(&cfg, &mut role, &status, &master).await;
            role.release(matches!(served, Served::Stop)).await;
            status.set_registered(false);
            drop(nh);
            match served {
                Served::Stop => return,
                Served::Reconnect => tracing::warn!(
                    "the ROS link's node for {} shut down: starting a new one",
                    role.what()
                ),
            }
        }
    });
}

/// A registered node and a client to watch the master with; `None` when the node side closed
/// the link first.
async fn connect(
    cfg: &Config,
    role: &mut impl Role,
    status: &LinkStatus,
) -> Option<(NodeHandle, Watch)> {
    let mut failures = 0u64;
    loop {
        let attempt = async {
            let nh = NodeHandle::new(&cfg.master_uri, &cfg.node_name)
                .await
                .map_err(|e| e.to_string())?;
            role.register(&nh).await?;
            let node_uri = nh.get_client_uri().await.map_err(|e| e.to_string())?;
            let master = MasterClient::new(&cfg.master_uri, &node_uri, &cfg.node_name)
                .await
                .map_err(|e| e.to_string())?;
            Ok::<_, String>((nh, Watch { master, node_uri }))
        };
        let why = match timeout(ATTEMPT, attempt).await {
            Ok(Ok(pair)) => {
                status.set_registered(true);
                tracing::info!(
                    "ROS master {}: registered as {}, {}",
                    cfg.master_uri,
                    cfg.node_name,
                    role.what()
                );
                return Some(pair);
            }
            Ok(Err(e)) => e,
            Err(_) => format!("no answer within {} s", ATTEMPT.as_secs()),
        };
        if failures.is_multiple_of(WARN_EVERY) {
            tracing::warn!(
                "cannot register with the ROS master at {} ({why}); the graph runs on, retrying \
                 every {} s (set the node's master_uri or ROS_MASTER_URI; is roscore running?)",
                cfg.master_uri,
                RETRY.as_secs()
            );
        }
        failures += 1;
        tokio::select! {
            _ = sleep(RETRY) => {}
            _ = role.idle() => return None,
        }
    }
}

/// What watching the master needs: a client to it, and our node's address to register.
pub(crate) struct Watch {
    master: MasterClient,
    node_uri: String,
}

/// Serves until the node side closes the link (or its node shut down).
async fn serve(cfg: &Config, role: &mut impl Role, status: &LinkStatus, watch: &Watch) -> Served {
    let mut tick = tokio::time::interval(WATCH);
    tick.set_missed_tick_behavior(MissedTickBehavior::Delay);
    let mut master_down = false;
    loop {
        tokio::select! {
            done = role.step() => if let Some(s) = done { return s },
            _ = tick.tick() => {
                let up = check(cfg, role, status, watch).await;
                if up == master_down {
                    master_down = !up;
                    status.set_master_up(up);
                    if up {
                        tracing::info!("ROS master {} answers again", cfg.master_uri);
                    } else {
                        tracing::warn!(
                            "ROS master {} went away: existing connections keep running, and we \
                             register again when it is back",
                            cfg.master_uri
                        );
                    }
                }
            }
        }
    }
}

/// Asks the master whether it lists us and registers again if not; whether it answered.
async fn check(cfg: &Config, role: &mut impl Role, status: &LinkStatus, watch: &Watch) -> bool {
    let Ok(Ok(state)) = timeout(WATCH, watch.master.get_system_state()).await else {
        return false;
    };
    if role.listed(&state, &cfg.node_name) {
        return true;
    }
    match timeout(ATTEMPT, role.reregister(&watch.master, &watch.node_uri)).await {
        Ok(Ok(())) => {
            status.set_registered(true);
            tracing::info!(
                "ROS master {} did not list us (restarted?): registered again, {}",
                cfg.master_uri,
                role.what()
            );
        }
        Ok(Err(e)) => tracing::warn!("registering again with {} failed: {e}", cfg.master_uri),
        Err(_) => tracing::warn!("registering again with {}: no answer", cfg.master_uri),
    }
    true
}
