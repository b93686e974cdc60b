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
    pub fn parse(name: &str, quality: Option<u64>) -> Result<Codec, CodecError> {
        let q = |lo: u64, hi: u64, default: u8| match quality {
            None => Ok(default),
            Some(v) if (lo..=hi).contains(&v) => Ok(v as u8),
            Some(v) => Err(CodecError::Quality {
                codec: name.to_string(),
                range: (lo, hi),
                found: v,
            }),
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
            other => return Err(CodecError::Unknown(other.to_string())),
        };
        if quality.is_some() && !matches!(codec, Codec::Jpeg { .. } | Codec::Zstd { .. }) {
            return Err(CodecError::NoQuality(name.to_string()));
        }
        Ok(codec)
    }
}

/// A `codec:` (with `quality:`) the graph file cannot have.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CodecError {
    /// Not a codec name.
    #[error("unknown codec `{0}`")]
    Unknown(String),
    /// A quality out of the codec's range.
    #[error("`quality` must be {}-{} for {codec}, found {found}", range.0, range.1)]
    Quality {
        /// The codec.
        codec: String,
        /// Its range.
        range: (u64, u64),
        /// What the file says.
        found: u64,
    },
    /// A quality for a codec that has none.
    #[error("`quality` only applies to jpeg and zstd, not {0}")]
    NoQuality(String),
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

/// An endpoint the graph file cannot have; the message says what to write instead.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EndpointError {
    /// No `proto/` part.
    #[error("endpoint `{0}` has no protocol; write tcp/HOST:PORT or tls/HOST:PORT")]
    NoProtocol(String),
    /// A protocol zenoh is not linked with here.
    #[error("endpoint `{text}`: gazeflow links zenoh with tcp and tls only, not `{protocol}`")]
    Protocol {
        /// The endpoint.
        text: String,
        /// Its protocol.
        protocol: String,
    },
    /// No `:PORT`.
    #[error("endpoint `{text}` has no port; write {protocol}/HOST:PORT")]
    NoPort {
        /// The endpoint.
        text: String,
        /// Its protocol.
        protocol: String,
    },
    /// A port that is not a number of 0-65535.
    #[error("endpoint `{text}`: `{port}` is not a port number")]
    Port {
        /// The endpoint.
        text: String,
        /// What stands where the port should.
        port: String,
    },
    /// No host before the port.
    #[error("endpoint `{0}` has no host")]
    NoHost(String),
}

/// Parses `tcp/HOST:PORT` or `tls/HOST:PORT`.
pub fn parse_endpoint(text: &str) -> Result<Endpoint, EndpointError> {
    let (proto, rest) = text
        .split_once('/')
        .ok_or_else(|| EndpointError::NoProtocol(text.to_string()))?;
    let protocol = match proto {
        "tcp" => Protocol::Tcp,
        "tls" => Protocol::Tls,
        other => {
            return Err(EndpointError::Protocol {
                text: text.to_string(),
                protocol: other.to_string(),
            })
        }
    };
    let rest = rest.split('#').next().unwrap_or(rest);
    let (host, port) = rest.rsplit_once(':').ok_or_else(|| EndpointError::NoPort {
        text: text.to_string(),
        protocol: proto.to_string(),
    })?;
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let port: u16 = port.parse().map_err(|_| EndpointError::Port {
        text: text.to_string(),
        port: port.to_string(),
    })?;
    if host.is_empty() {
        return Err(EndpointError::NoHost(text.to_string()));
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

/// Liveliness key a machine's bridge declares when its part of the graph has ended: zenoh
/// replays it to a peer that relinks, so an end lost with a dropped link still arrives.
pub fn ended_key(graph: &str, machine: &str) -> String {
    format!("gazeflow/{graph}/_ended/{machine}")
}

/// Seconds a peer machine that was linked may stay unlinked before the streams from it end
/// on the machines that read them (`gazeflow run --remote-give-up`).
pub const DEFAULT_GIVE_UP_S: f64 = 30.0;

fn default_give_up_s() -> f64 {
    DEFAULT_GIVE_UP_S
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
    /// Seconds a peer that was linked may stay unlinked before the streams from it end here,
    /// so a graph never waits forever for an end that a link flap lost.
    #[serde(default = "default_give_up_s")]
    pub give_up_s: f64,
}
