//! The SDK's reading side against real shared memory: overflow drops and malformed messages are
//! counted, valid messages arrive intact, nothing is busy-waited.

use gazeflow_graph::runtime::{InputConfig, NodeConfig, OutputConfig, ServiceSettings};
use gazeflow_graph::{QueuePolicy, Source};
use gazeflow_node::{Event, Lineage, Node};
use gazeflow_transport::{OverflowPolicy, ServiceOptions, Session};
use std::collections::BTreeMap;
use std::time::Duration;

const SERVICE: &str = "gazeflow/w/out";

fn settings() -> ServiceSettings {
    ServiceSettings {
        max_queue: 4,
        max_readers: 3,
        block: false,
    }
}

fn reader(graph: &str, kind: &str) -> Node {
    let mut inputs = BTreeMap::new();
    inputs.insert(
        "in".to_string(),
        InputConfig {
            source: Source::Node {
                node: "w".into(),
                output: "out".into(),
            },
            service: Some(SERVICE.into()),
            kind: kind.into(),
            queue_size: 4,
            policy: QueuePolicy::DropOldest,
            service_settings: settings(),
        },
    );
    let cfg = NodeConfig {
        graph: graph.into(),
        node_id: "r".into(),
        params: Default::default(),
        inputs,
        outputs: BTreeMap::new(),
        control: None,
    };
    Node::with_config(cfg, None).expect("reader node")
}

fn writer(graph: &str, kind: &str) -> Node {
    let mut outputs = BTreeMap::new();
    outputs.insert(
        "out".to_string(),
        OutputConfig {
            service: SERVICE.into(),
            kind: kind.into(),
            service_settings: settings(),
        },
    );
    let cfg = NodeConfig {
        graph: graph.into(),
        node_id: "w".into(),
        params: Default::default(),
        inputs: BTreeMap::new(),
        outputs,
        control: None,
    };
    Node::with_config(cfg, None).expect("writer node")
}

fn drain(node: &mut Node) -> Vec<(u64, Vec<u8>)> {
    let mut got = Vec::new();
    while let Some(Event::Input(m)) = node.recv_timeout(Duration::from_millis(300)).expect("recv") {
        got.push((m.header.sequence, m.payload().to_vec()));
    }
    got
}

#[test]
fn overflow_drops_oldest_and_counts_every_loss() {
    let mut r = reader("sdk_overflow", "bytes");
    let mut w = writer("sdk_overflow", "bytes");
    let mut out = w.take_output("out").expect("output");
    for i in 0..100u8 {
        out.send(&[i; 32], Lineage::default()).expect("send");
    }
    let got = drain(&mut r);
    assert_eq!(got.len(), 4, "a queue of 4 keeps the newest 4");
    assert_eq!(
        got.iter().map(|g| g.0).collect::<Vec<_>>(),
        vec![96, 97, 98, 99]
    );
    assert_eq!(got[3].1, vec![99u8; 32]);
    let stats = r.input_stats("in").expect("stats");
    assert_eq!(stats.received, 4);
    assert_eq!(
        stats.dropped, 0,
        "losses before the first received message are not visible as a gap"
    );
    for i in 0..10u8 {
        out.send(&[i; 32], Lineage::default()).expect("send");
    }
    let got = drain(&mut r);
    assert_eq!(got.len(), 4);
    assert_eq!(
        r.input_stats("in").expect("stats").dropped,
        6,
        "gap from 99 to 106 = 6 lost"
    );
}

#[test]
fn malformed_messages_are_rejected_and_counted() {
    let mut r = reader("sdk_malformed", "frame");
    let session = Session::open("sdk_malformed", "rogue").expect("session");
    let opts = ServiceOptions {
        max_queue: 4,
        max_readers: 3,
        policy: OverflowPolicy::DropOldest,
    };
    let rogue = session.publisher(SERVICE, &opts, 4096).expect("publisher");
    // Garbage without a header, then a valid header of the wrong type.
    let mut s = rogue.loan(10).expect("loan");
    s.bytes_mut().copy_from_slice(b"not a msg!");
    s.send().expect("send");
    let mut header = gazeflow_msg::Header::new(gazeflow_msg::MessageKind::DriveCommand, "rogue");
    header.payload_len = 8;
    let mut s = rogue.loan(gazeflow_msg::HEADER_LEN + 8).expect("loan");
    header.write_to(s.bytes_mut());
    s.send().expect("send");
    let keep_alive = rogue;
    let mut w = writer("sdk_malformed", "frame");
    let mut out = w.take_output("out").expect("output");
    let info = gazeflow_msg::FrameInfo::packed(2, 2, gazeflow_msg::PixelEncoding::Mono8);
    out.send_image(info, Lineage::default(), |px| {
        px.copy_from_slice(&[1, 2, 3, 4])
    })
    .expect("send");
    let mut frames = Vec::new();
    while let Some(Event::Input(m)) = r.recv_timeout(Duration::from_millis(300)).expect("recv") {
        let (i, px) = m.image().expect("valid frame");
        frames.push((i, px.to_vec()));
    }
    assert_eq!(
        frames,
        vec![(info, vec![1, 2, 3, 4])],
        "only the valid frame reaches the node"
    );
    assert_eq!(r.input_stats("in").expect("stats").malformed, 2);
    drop(keep_alive);
}
