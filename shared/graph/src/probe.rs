//! Plain TCP probes of zenoh endpoints, to say *why* a machine is not reachable ("connection
//! refused", "no route to host") where zenoh only keeps redialling: `gazeflow check --machine`
//! and the bridge's report of a missing peer both use them. The answers are sentences for the
//! user: an `Err` displays as why, and keeps the OS error as its source.

use crate::remote::{parse_endpoint, EndpointError, Protocol};
use std::net::{TcpListener, TcpStream, ToSocketAddrs};
use std::time::Duration;

/// Why an endpoint cannot be dialled or listened on, as a sentence for the user.
#[derive(Debug, thiserror::Error)]
pub enum ProbeError {
    /// The endpoint text is not an endpoint.
    #[error(transparent)]
    Endpoint(#[from] EndpointError),
    /// The host name does not resolve.
    #[error("cannot resolve {host}: {source}")]
    Resolve {
        /// The host.
        host: String,
        /// The resolver's error.
        source: std::io::Error,
    },
    /// The host name resolves to nothing.
    #[error("{host} resolves to no address")]
    NoAddress {
        /// The host.
        host: String,
    },
    /// Something here listens on the address already.
    #[error("address in use (is this machine's graph already running?)")]
    InUse(#[source] std::io::Error),
    /// The address is not one of this machine's.
    #[error("{host} is not an address of this machine")]
    NotHere {
        /// The host.
        host: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// Refused, timed out, unreachable or another OS error.
    #[error("{}", describe(.0))]
    Io(#[source] std::io::Error),
}

/// Tries to open a TCP connection to `endpoint` (`tcp/` or `tls/`); `Ok` names what answered.
pub fn dial(endpoint: &str, timeout: Duration) -> Result<String, ProbeError> {
    let ep = parse_endpoint(endpoint)?;
    let addrs: Vec<_> = ep
        .address()
        .to_socket_addrs()
        .map_err(|source| ProbeError::Resolve {
            host: ep.host.clone(),
            source,
        })?
        .collect();
    let mut last = ProbeError::NoAddress {
        host: ep.host.clone(),
    };
    for a in addrs {
        match TcpStream::connect_timeout(&a, timeout) {
            Ok(_) => {
                return Ok(match ep.protocol {
                    Protocol::Tcp => "reachable".into(),
                    Protocol::Tls => {
                        "reachable (certificates are checked when the bridge connects)".into()
                    }
                })
            }
            Err(e) => last = ProbeError::Io(e),
        }
    }
    Err(last)
}

/// Whether this machine can listen on `endpoint`.
pub fn can_listen(endpoint: &str) -> Result<(), ProbeError> {
    let ep = parse_endpoint(endpoint)?;
    match TcpListener::bind(ep.address()) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AddrInUse => Err(ProbeError::InUse(e)),
        Err(e) if e.kind() == std::io::ErrorKind::AddrNotAvailable => Err(ProbeError::NotHere {
            host: ep.host.clone(),
            source: e,
        }),
        Err(e) => Err(ProbeError::Io(e)),
    }
}

fn describe(e: &std::io::Error) -> String {
    use std::io::ErrorKind::*;
    match e.kind() {
        ConnectionRefused => "connection refused".into(),
        TimedOut | WouldBlock => "timed out".into(),
        HostUnreachable => "no route to host".into(),
        NetworkUnreachable => "network unreachable".into(),
        _ => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_refused_and_reachable() {
        let l = TcpListener::bind("127.0.0.1:0").expect("bind");
        let port = l.local_addr().expect("addr").port();
        let reached = dial(&format!("tcp/127.0.0.1:{port}"), Duration::from_secs(1));
        assert_eq!(reached.ok().as_deref(), Some("reachable"));
        assert!(matches!(
            can_listen(&format!("tcp/127.0.0.1:{port}")),
            Err(ProbeError::InUse(_))
        ));
        drop(l);
        let refused = dial(&format!("tcp/127.0.0.1:{port}"), Duration::from_secs(1));
        assert_eq!(
            refused.as_ref().err().map(|e| e.to_string()).as_deref(),
            Some("connection refused")
        );
        let source = std::error::Error::source(&refused.expect_err("refused"))
            .map(|s| s.to_string())
            .unwrap_or_default();
        assert!(source.contains("refused"), "{source}");
        assert!(dial("udp/1.2.3.4:1", Duration::from_secs(1)).is_err());
    }
}
