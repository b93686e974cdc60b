//! Plain TCP probes of zenoh endpoints, to say *why* a machine is not reachable ("connection
//! refused", "no route to host") where zenoh only keeps redialling: `gazeflow check --machine`
//! and the bridge's report of a missing peer both use them. The answers are sentences for the
//! user (`Err` says why), printed as they are.

use crate::remote::{parse_endpoint, Protocol};
use std::net::{TcpListener, TcpStream, ToSocketAddrs};
use std::time::Duration;

/// Tries to open a TCP connection to `endpoint` (`tcp/` or `tls/`); `Ok` names what answered.
pub fn dial(endpoint: &str, timeout: Duration) -> Result<String, String> {
    let ep = parse_endpoint(endpoint).map_err(|e| e.to_string())?;
    let addrs: Vec<_> = ep
        .address()
        .to_socket_addrs()
        .map_err(|e| format!("cannot resolve {}: {e}", ep.host))?
        .collect();
    let mut last = format!("{} resolves to no address", ep.host);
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
            Err(e) => last = describe(&e),
        }
    }
    Err(last)
}

/// Whether this machine can listen on `endpoint`.
pub fn can_listen(endpoint: &str) -> Result<(), String> {
    let ep = parse_endpoint(endpoint).map_err(|e| e.to_string())?;
    match TcpListener::bind(ep.address()) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AddrInUse => {
            Err("address in use (is this machine's graph already running?)".into())
        }
        Err(e) if e.kind() == std::io::ErrorKind::AddrNotAvailable => {
            Err(format!("{} is not an address of this machine", ep.host))
        }
        Err(e) => Err(describe(&e)),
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
        assert_eq!(
            dial(&format!("tcp/127.0.0.1:{port}"), Duration::from_secs(1)).as_deref(),
            Ok("reachable")
        );
        assert_eq!(
            can_listen(&format!("tcp/127.0.0.1:{port}")).map_err(|e| e.contains("in use")),
            Err(true)
        );
        drop(l);
        assert_eq!(
            dial(&format!("tcp/127.0.0.1:{port}"), Duration::from_secs(1)),
            Err("connection refused".into())
        );
        assert!(dial("udp/1.2.3.4:1", Duration::from_secs(1)).is_err());
    }
}
