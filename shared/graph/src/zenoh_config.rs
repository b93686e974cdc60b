//! Each machine's zenoh configuration, from the graph's `machines:` (its own module, so the
//! plain option types in `remote.rs`, which the graph spec holds, need nothing of the spec).

use crate::remote::{parse_endpoint, Protocol};
use crate::spec::Graph;
use std::path::PathBuf;

/// Seconds without traffic after which zenoh declares a link dead (then it redials).
pub const LEASE_MS: u64 = 3000;

/// Bytes of receive buffers zenoh keeps for reuse on each link (128 batches of 64 KiB, about
/// six 1.2 MB frames). zenoh's default keeps one batch: a raw frame is 19 batches, and while
/// the bridge holds a frame's fragments until it copies them into the loan, every further batch
/// was a fresh zeroed allocation (memset and page faults on zenoh's receive threads, about
/// 60 us of CPU a frame). Measured on the 2-core machine, 10 interleaved floods: 0.84x ->
/// 0.94x zenoh alone's throughput by the median (BENCHMARKS.md). Allocated when a link opens.
pub const RX_BUFFER_BYTES: u64 = 8 * 1024 * 1024;

/// The zenoh configuration of `machine`'s bridge: peer mode, explicit endpoints only (no
/// multicast scouting, no gossip), a short lease so a dead link is noticed within seconds,
/// redialling every 0.2-1 s, no message size cap below a whole frame, receive buffers a flood
/// can reuse ([`RX_BUFFER_BYTES`]), and mutual TLS with the graph's CA when the machine names
/// certificates.
pub fn zenoh_config(graph: &Graph, machine: &str) -> serde_json::Value {
    use serde_json::json;
    let Some(m) = graph.machines.get(machine) else {
        return json!({});
    };
    let mut config = json!({
        "mode": "peer",
        "listen": { "endpoints": m.listen },
        "connect": {
            "endpoints": m.connect,
            "exit_on_failure": false,
            "retry": { "period_init_ms": 200, "period_max_ms": 1000, "period_increase_factor": 2 }
        },
        "scouting": {
            "multicast": { "enabled": false },
            "gossip": { "enabled": false }
        },
        "transport": {
            "link": {
                "tx": { "lease": LEASE_MS, "keep_alive": 4 },
                "rx": { "max_message_size": 268_435_456u64, "buffer_size": RX_BUFFER_BYTES }
            }
        }
    });
    if let Some(tls) = &m.tls {
        let abs = |p: &PathBuf| {
            let p = if p.is_absolute() {
                p.clone()
            } else {
                graph.base_dir.join(p)
            };
            std::path::absolute(&p).unwrap_or(p).display().to_string()
        };
        let only_tls = m
            .listen
            .iter()
            .chain(&m.connect)
            .all(|e| parse_endpoint(e).is_ok_and(|e| e.protocol == Protocol::Tls));
        config["transport"]["link"]["tls"] = json!({
            "root_ca_certificate": abs(&tls.ca),
            "listen_certificate": abs(&tls.cert),
            "listen_private_key": abs(&tls.key),
            "connect_certificate": abs(&tls.cert),
            "connect_private_key": abs(&tls.key),
            "enable_mtls": true,
            "verify_name_on_connect": true
        });
        if only_tls {
            config["transport"]["link"]["protocols"] = json!(["tls"]);
        }
    }
    config
}
