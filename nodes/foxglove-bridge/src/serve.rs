//! The WebSocket server (the foxglove SDK's) on its own one-thread runtime, and the graph's
//! health channel.

use anyhow::{anyhow, Context, Result};
use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{ChannelBuilder, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Topic of the health channel.
pub const HEALTH_TOPIC: &str = "/gazeflow/health";

const HEALTH_SCHEMA: &str = r#"{"title": "gazeflow.Health", "type": "object", "description": "the graph's state as `gazeflow list --json` prints it (nodes with status, restarts and per-port count, rate_hz, dropped, malformed), and the live view's own per-channel counters under `bridge`", "properties": {"graph": {"type": "string"}, "uptime_s": {"type": "number"}, "nodes": {"type": "array"}, "bridge": {"type": "object"}}}"#;

/// Logs clients coming and going, and what they watch; counts the clients.
struct Listener {
    clients: Arc<AtomicUsize>,
}

impl ServerListener for Listener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        tracing::debug!("client {} watches {}", client.id(), channel.topic());
    }
    fn on_unsubscribe(&self, client: Client, channel: ChannelView) {
        tracing::debug!(
            "client {} stopped watching {}",
            client.id(),
            channel.topic()
        );
    }
    fn on_client_connect(&self) {
        let n = self.clients.fetch_add(1, Ordering::Relaxed) + 1;
        tracing::info!("a Foxglove client connected ({n} now)");
    }
    fn on_client_disconnect(&self) {
        let n = self
            .clients
            .fetch_sub(1, Ordering::Relaxed)
            .saturating_sub(1);
        tracing::info!("a Foxglove client left ({n} now)");
    }
}

/// The running server and the runtime it lives on.
pub struct Server {
    /// The server (kept to stop it).
    pub handle: WebSocketServerHandle,
    /// Clients connected now.
    pub clients: Arc<AtomicUsize>,
    _runtime: tokio::runtime::Runtime,
}

/// Listens on `address` (`host:port`); `backlog` messages queue per client.
pub fn start(address: &str, backlog: usize, graph: &str) -> Result<Server> {
    let (host, port) = address
        .rsplit_once(':')
        .ok_or_else(|| anyhow!("address `{address}` is not host:port"))?;
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let port: u16 = port
        .parse()
        .with_context(|| format!("address `{address}`: port `{port}` is not a number 0-65535"))?;
    if backlog == 0 {
        anyhow::bail!("backlog must be at least 1");
    }
    let clients = Arc::new(AtomicUsize::new(0));
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .thread_name("foxglove-ws")
        .enable_all()
        .build()
        .context("cannot start the server's runtime")?;
    let handle = WebSocketServer::new()
        .name(format!("gazeflow {graph}"))
        .bind(host, port)
        .message_backlog_size(backlog)
        .listener(Arc::new(Listener {
            clients: clients.clone(),
        }))
        .tokio_runtime(runtime.handle())
        .start_blocking()
        .map_err(|e| match e {
            foxglove::FoxgloveError::Bind(io) if io.kind() == std::io::ErrorKind::AddrInUse => {
                anyhow!(
                    "cannot listen on {address}: the port is taken (another foxglove-bridge, or ROS's foxglove_bridge?); set this node's `address` param to another port"
                )
            }
            other => anyhow!("cannot listen on {address}: {other}"),
        })?;
    Ok(Server {
        handle,
        clients,
        _runtime: runtime,
    })
}

/// The health channel.
pub fn health_channel() -> Result<Arc<RawChannel>> {
    Ok(ChannelBuilder::new(HEALTH_TOPIC)
        .schema(Schema::new(
            "gazeflow.Health",
            "jsonschema",
            HEALTH_SCHEMA.as_bytes(),
        ))
        .message_encoding("json")
        .build_raw()?)
}

/// This process's resident memory in KiB (Linux), to watch the bridge's own footprint.
pub fn rss_kb() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    // SAFETY: sysconf has no preconditions.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    Some(pages * u64::try_from(page).ok()? / 1024)
}

/// One health message: the launcher's view of the graph (when there is a launcher) and `bridge`.
pub fn health(control: Option<&Path>, bridge: serde_json::Value) -> serde_json::Value {
    let mut v = match control {
        Some(socket) => match gazeflow_node::graph_state(socket, Duration::from_millis(500)) {
            Ok(view) => serde_json::to_value(view)
                .unwrap_or_else(|e| serde_json::json!({ "error": e.to_string() })),
            Err(e) => serde_json::json!({ "error": e.to_string() }),
        },
        None => serde_json::json!({}),
    };
    if let Some(map) = v.as_object_mut() {
        map.insert("bridge".into(), bridge);
    }
    v
}
