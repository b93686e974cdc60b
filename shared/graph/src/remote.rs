//! What an edge between machines means: its codec and reliability, the zenoh endpoints and TLS
//! files of each machine, the key expression a stream travels under and the zenoh settings a
//! machine's bridge opens its session with. Pure data: the zenoh crate is linked only by
//! `gazeflow-remote`, so the launcher and the checker stay free of it.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// How a stream is packed while it crosses machines (local edges are never encoded).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(tag = "codec", rename_all = "snake_case")]
pub enum Codec {
    /// The message as it is in shared memory: full fidelity, no CPU.
    #[default]
    Raw,
    /// LZ4 frame: lossless and fast, for compressible data on slower links.
    Lz4,
    /// Zstandard frame: lossless, smaller than LZ4, more CPU.
    Zstd {
        /// Compression level, 1-19.
        level: u8,
    },
    /// JPEG of a camera frame (lossy): for video over Wi-Fi.
    Jpeg {
        /// Quality, 1-100.
        quality: u8,
    },
    /// PNG of an image (lossless): for mono8 attention maps.
    Png,
}

/// Default JPEG quality.
pub const DEFAULT_JPEG_QUALITY: u8 = 85;
/// Default zstd level.
pub const DEFAULT_ZSTD_LEVEL: u8 = 3;

impl Codec {
    /// The codec's name in graph files, key expressions and wire attachments.
    pub fn name(&self) -> &'static str {
        match self {
            Codec::Raw => "raw",
            Codec::Lz4 => "lz4",
            Codec::Zstd { .. } => "zstd",
            Codec::Jpeg { .. } => "jpeg",
            Codec::Png => "png",
        }
    }

    /// One-byte id on the wire (see `docs/remote.md`).
    pub fn id(&self) -> u8 {
        match self {
            Codec::Raw => 0,
            Codec::Lz4 => 1,
            Codec::Zstd { .. } => 2,
            Codec::Jpeg { .. } => 3,
            Codec::Png => 4,
        }
    }

    /// Parses a graph file's `codec:` value with its `quality:` (if any).
    pub fn parse(name: &str, quality: Option<u64>) -> Result<Codec, String> {
        let q = |lo: u64, hi: u64, default: u8| match quality {
            None => Ok(default),
            Some(v) if (lo..=hi).contains(&v) => Ok(v as u8),
            Some(v) => Err(format!("`quality` must be {lo}-{hi} for {name}, found {v}")),
        };
        let codec = match name {
            "raw" => Codec::Raw,
            "lz4" => Codec::Lz4,
            "png" => Codec::Png,
            "zstd" => Codec::Zstd {
                level: q(1, 19, DEFAULT_ZSTD_LEVEL)?,
            },
            "jpeg" | "jpg" => Codec::Jpeg {
                quality: q(1, 100, DEFAULT_JPEG_QUALITY)?,
            },
            other => return Err(format!("unknown codec `{other}`")),
        };
        if quality.is_some() && !matches!(codec, Codec::Jpeg { .. } | Codec::Zstd { .. }) {
            return Err(format!(
                "`quality` only applies to jpeg and zstd, not {name}"
            ));
        }
        Ok(codec)
    }
}

/// What happens when a link cannot keep up or goes away.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reliability {
    /// Newest wins: a congested link drops the oldest; every loss is counted.
    Latest,
    /// No loss while linked: back-pressure reaches the producer across the link.
    Reliable,
}

/// Per-input settings that apply only when the input's writer runs on another machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct RemoteOpts {
    /// How the stream is packed on the wire.
    pub codec: Codec,
    /// Explicit reliability; `None` follows the input's queue policy (block = reliable).
    #[serde(default)]
    pub reliability: Option<Reliability>,
}

/// Certificate files of one machine (PEM), absolute once the graph is loaded.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TlsFiles {
    /// The CA that signed every machine's certificate: only its holders may connect.
    pub ca: PathBuf,
    /// This machine's certificate.
    pub cert: PathBuf,
    /// This machine's private key.
    pub key: PathBuf,
}

/// Link protocols gazeflow builds zenoh with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Protocol {
    /// Plain TCP.
    Tcp,
    /// TLS over TCP, mutual authentication.
    Tls,
}

/// A parsed zenoh endpoint such as `tcp/10.0.0.1:7447`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    /// Link protocol.
    pub protocol: Protocol,
    /// Host name or address.
    pub host: String,
    /// TCP port.
    pub port: u16,
}

impl Endpoint {
    /// `host:port`, for TCP probes.
    pub fn address(&self) -> String {
        if self.host.contains(':') {
            format!("[{}]:{}", self.host, self.port)
        } else {
            format!("{}:{}", self.host, self.port)
        }
    }
}

/// Parses `tcp/HOST:PORT` or `tls/HOST:PORT`; the error says what to write instead.
pub fn parse_endpoint(text: &str) -> Result<Endpoint, String> {
    let (proto, rest) = text.split_once('/').ok_or_else(|| {
        format!("endpoint `{text}` has no protocol; write tcp/HOST:PORT or tls/HOST:PORT")
    })?;
    let protocol = match proto {
        "tcp" => Protocol::Tcp,
        "tls" => Protocol::Tls,
        other => {
            return Err(format!(
                "endpoint `{text}`: gazeflow links zenoh with tcp and tls only, not `{other}`"
            ))
        }
    };
    let rest = rest.split('#').next().unwrap_or(rest);
    let (host, port) = rest
        .rsplit_once(':')
        .ok_or_else(|| format!("endpoint `{text}` has no port; write {proto}/HOST:PORT"))?;
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let port: u16 = port
        .parse()
        .map_err(|_| format!("endpoint `{text}`: `{port}` is not a port number"))?;
    if host.is_empty() {
        return Err(format!("endpoint `{text}` has no host"));
    }
    Ok(Endpoint {
        protocol,
        host: host.to_string(),
        port,
    })
}

/// Key expression a stream crosses machines under: `gazeflow/<graph>/<node>/<output>/<codec>`.
/// Documented in `docs/remote.md`, so other zenoh programs can subscribe to it.
pub fn key_expr(graph: &str, node: &str, output: &str, codec: &str) -> String {
    format!("gazeflow/{graph}/{node}/{output}/{codec}")
}

/// Liveliness token a machine's bridge holds while it runs: how the others see it is there.
pub fn presence_key(graph: &str, machine: &str) -> String {
    format!("gazeflow/{graph}/_machines/{machine}")
}

/// One stream this machine sends: a local output read by nodes on other machines.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EgressEdge {
    /// The bridge input it is read from (`node.output`).
    pub input: String,
    /// Key expression it is put under.
    pub key: String,
    /// Wire codec.
    pub codec: Codec,
    /// Reliability on the link.
    pub reliability: Reliability,
    /// Message type name.
    pub kind: String,
    /// Machines whose nodes read it.
    pub to: Vec<String>,
}

/// One stream this machine receives: an output of a node on another machine, read here.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct IngressEdge {
    /// The bridge output it is published on (`node.output`), under the writer's own service
    /// name, so the local readers cannot tell it from a local writer.
    pub output: String,
    /// Key expression it arrives under.
    pub key: String,
    /// Wire codec.
    pub codec: Codec,
    /// Reliability on the link.
    pub reliability: Reliability,
    /// Machine of the writer.
    pub from: String,
}

/// Everything a machine's bridge process needs beyond its ports (its `params`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BridgeParams {
    /// Graph name as written (keys use it; the local instance name adds the machine).
    pub graph: String,
    /// This machine.
    pub machine: String,
    /// The zenoh session's configuration (JSON of zenoh's config keys).
    pub zenoh: serde_json::Value,
    /// Streams sent from here.
    pub egress: Vec<EgressEdge>,
    /// Streams received here.
    pub ingress: Vec<IngressEdge>,
    /// Machines this one shares edges with, with the endpoints it dials to reach them (empty
    /// when they dial this one).
    pub peers: std::collections::BTreeMap<String, Vec<String>>,
    /// Seconds to wait at start for every peer before letting the graph start anyway.
    pub start_wait_s: f64,
}

/// Seconds without traffic after which zenoh declares a link dead (then it redials).
pub const LEASE_MS: u64 = 3000;

/// The zenoh configuration of `machine`'s bridge: peer mode, explicit endpoints only (no
/// multicast scouting, no gossip), a short lease so a dead link is noticed within seconds,
/// redialling every 0.2-1 s, no message size cap below a whole frame, and mutual TLS with the
/// graph's CA when the machine names certificates.
pub fn zenoh_config(graph: &crate::spec::Graph, machine: &str) -> serde_json::Value {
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
                "rx": { "max_message_size": 268_435_456u64 }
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
