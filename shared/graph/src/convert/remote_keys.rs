//! The graph-file keys of edges between machines: an input's `codec`, `quality` and
//! `reliability`, a machine's endpoints and `tls` files.

use super::{loc, Converter};
use crate::diag::Diagnostic;
use crate::remote::{parse_endpoint, Codec, Protocol, Reliability, RemoteOpts, TlsFiles};
use marked_yaml::types::MarkedMappingNode;
use marked_yaml::Node;
use std::path::PathBuf;

const TLS_KEYS: &[&str] = &["ca", "cert", "key"];
const CODEC_HELP: &str =
    "raw, lz4, zstd (any message), jpeg (camera frames), png (frames and attention maps)";

impl Converter {
    /// An input's remote settings; only used when its writer runs on another machine.
    pub(super) fn remote_opts(&mut self, m: &MarkedMappingNode) -> RemoteOpts {
        let mut opts = RemoteOpts::default();
        let quality = m
            .get_node("quality")
            .and_then(|q| self.uint(q, "`quality`"));
        match m.get_node("codec") {
            Some(c) => {
                if let Some(s) = self.scalar(c, "`codec`") {
                    match Codec::parse(s.as_str(), quality) {
                        Ok(codec) => opts.codec = codec,
                        Err(e) => {
                            self.err(Diagnostic::error(loc(c), e.to_string()).help(CODEC_HELP))
                        }
                    }
                }
            }
            None => {
                if let (Some(q), Some(_)) = (m.get_node("quality"), quality) {
                    self.err(
                        Diagnostic::error(loc(q), "`quality` needs a `codec` (jpeg or zstd)")
                            .help("e.g. `codec: jpeg` with `quality: 80`"),
                    );
                }
            }
        }
        if let Some(r) = m.get_node("reliability") {
            if let Some(s) = self.scalar(r, "`reliability`") {
                opts.reliability = match s.as_str() {
                    "latest" => Some(Reliability::Latest),
                    "reliable" => Some(Reliability::Reliable),
                    other => {
                        self.err(
                            Diagnostic::error(loc(r), format!("unknown reliability `{other}`"))
                                .help("latest (newest wins, losses counted) or reliable (no loss while linked, back-pressure across the link)"),
                        );
                        None
                    }
                };
            }
        }
        opts
    }

    /// A machine's `listen` or `connect` endpoints, each checked.
    pub(super) fn endpoints(&mut self, v: &Node, field: &str, machine: &str) -> Vec<String> {
        let list = match v {
            Node::Scalar(s) => vec![(s.as_str().to_string(), loc(v))],
            _ => self.string_list(v, &format!("`{field}`")),
        };
        let mut out = Vec::new();
        for (text, at) in list {
            match parse_endpoint(&text) {
                Ok(_) => out.push(text),
                Err(e) => self.err(
                    Diagnostic::error(at, format!("`{field}` of machine `{machine}`: {e}"))
                        .help("e.g. `listen: tcp/0.0.0.0:7447` or `connect: tcp/10.0.0.1:7447`"),
                ),
            }
        }
        out
    }

    /// A machine's `tls: {ca, cert, key}` (paths relative to the graph file's folder).
    pub(super) fn tls(&mut self, v: &Node, machine: &str) -> Option<TlsFiles> {
        let what = format!("`tls` of machine `{machine}`");
        let m = self.mapping(v, &what)?;
        self.check_keys(m, TLS_KEYS, &what);
        let mut file = |key: &str| -> Option<PathBuf> {
            match m.get_node(key) {
                Some(n) => self
                    .scalar(n, &format!("`tls.{key}`"))
                    .map(|s| PathBuf::from(s.as_str())),
                None => {
                    self.err(
                        Diagnostic::error(loc(v), format!("{what} has no `{key}`"))
                            .help("write `tls: {ca: ca.pem, cert: this.pem, key: this.key}`"),
                    );
                    None
                }
            }
        };
        let (ca, cert, key) = (file("ca"), file("cert"), file("key"));
        Some(TlsFiles {
            ca: ca?,
            cert: cert?,
            key: key?,
        })
    }

    /// A machine with `tls/` endpoints must name its certificates.
    pub(super) fn check_machine_tls(&mut self, m: &crate::spec::Machine, name: &str) {
        let uses_tls = m
            .listen
            .iter()
            .chain(&m.connect)
            .filter_map(|e| parse_endpoint(e).ok())
            .any(|e| e.protocol == Protocol::Tls);
        if uses_tls && m.tls.is_none() {
            self.err(
                Diagnostic::error(
                    m.loc,
                    format!(
                        "machine `{name}` uses a tls/ endpoint but has no `tls: {{ca, cert, key}}`"
                    ),
                )
                .help(
                    "name the CA and this machine's certificate and key (PEM files), or use tcp/",
                ),
            );
        }
    }
}
