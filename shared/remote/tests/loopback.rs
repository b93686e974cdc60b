//! Two sessions on loopback, one listening and one dialling: a 1.2 MB frame crosses whole, in
//! order, with its attachment.

use gazeflow_remote::session::open;
use std::sync::mpsc;
use std::time::Duration;
use zenoh::bytes::ZBytes;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

#[test]
fn frames_cross_whole_and_in_order() {
    let port = free_port();
    let config = |listen: Vec<String>, connect: Vec<String>| {
        serde_json::json!({
            "mode": "peer",
            "listen": {"endpoints": listen},
            "connect": {"endpoints": connect, "retry": {"period_init_ms": 200, "period_max_ms": 1000, "period_increase_factor": 2}},
            "scouting": {"multicast": {"enabled": false}, "gossip": {"enabled": false}},
            "transport": {"link": {"tx": {"lease": 3000}}}
        })
    };
    let car =
        open(&config(vec![format!("tcp/127.0.0.1:{port}")], vec![])).expect("listening session");
    let station =
        open(&config(vec![], vec![format!("tcp/127.0.0.1:{port}")])).expect("dialling session");
    let (tx, rx) = mpsc::channel();
    let _sub = station
        .declare_subscriber("gazeflow/test/camera/frame")
        .callback(move |s| {
            let body: Vec<u8> = s.payload().to_bytes().into_owned();
            let tag = s.attachment().map(|a| a.to_bytes().into_owned());
            let _ = tx.send((body, tag));
        })
        .wait()
        .expect("subscriber");
    let publisher = car
        .declare_publisher("gazeflow/test/camera/frame")
        .congestion_control(CongestionControl::Block)
        .wait()
        .expect("publisher");
    // Wait until the subscriber is known to the publisher's side.
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while !publisher
        .matching_status()
        .wait()
        .map(|m| m.matching())
        .unwrap_or(false)
    {
        assert!(
            std::time::Instant::now() < deadline,
            "no matching subscriber"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let size = 848 * 480 * 3;
    for k in 0..5u8 {
        let frame: Vec<u8> = (0..size).map(|i| (i % 251) as u8 ^ k).collect();
        publisher
            .put(ZBytes::from(frame))
            .attachment(ZBytes::from(vec![k]))
            .wait()
            .expect("put");
    }
    for k in 0..5u8 {
        let (body, tag) = rx.recv_timeout(Duration::from_secs(10)).expect("a frame");
        assert_eq!(tag, Some(vec![k]), "order");
        assert_eq!(body.len(), size);
        assert!(body
            .iter()
            .enumerate()
            .all(|(i, &b)| b == (i % 251) as u8 ^ k));
    }
}
