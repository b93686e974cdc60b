//! Planning one machine's part of a split graph: which nodes run, what the bridge sends and
//! receives under which keys, and the zenoh settings it opens its session with.

use gazeflow_graph::placement::{bridge_id, plan_machine};
use gazeflow_graph::remote::{Codec, Reliability};
use gazeflow_graph::{QueuePolicy, Source};
use std::path::Path;

const GRAPH: &str = r#"name: demo
machines:
  car:
    listen: tls/0.0.0.0:7448
    tls: {ca: certs/ca.pem, cert: certs/car.pem, key: certs/car.key}
  workstation:
    connect: tls/10.0.0.1:7448
    tls: {ca: certs/ca.pem, cert: certs/ws.pem, key: certs/ws.key}
nodes:
  - id: camera
    path: camera-source
  - id: attention
    path: attention-inference
    machine: workstation
    inputs:
      frame: {source: camera/frame, codec: jpeg, quality: 80}
  - id: log
    path: logger
    inputs:
      map: {source: attention/attention, codec: png, policy: block}
      frame: camera/frame
"#;

fn graph() -> gazeflow_graph::Graph {
    let loaded = gazeflow_graph::load_texts(
        Path::new("/cfg/g.yaml"),
        &[("g.yaml".into(), GRAPH.into())],
        &[],
    );
    assert!(!loaded.has_errors(), "{}", loaded.render());
    loaded.graph.expect("graph")
}

#[test]
fn each_machine_runs_its_nodes_and_one_bridge() {
    let g = graph();
    let car = plan_machine(&g, "car", 30.0).expect("car plan");
    let ids: Vec<&str> = car.local.nodes.iter().map(|n| n.id.as_str()).collect();
    assert_eq!(ids, ["remote.car", "camera", "log"]);
    assert_eq!(car.local.name, "demo-car");
    let b = car.bridge.expect("car has a bridge");
    assert_eq!(b.egress.len(), 1);
    assert_eq!(b.egress[0].key, "gazeflow/demo/camera/frame/jpeg");
    assert_eq!(b.egress[0].codec, Codec::Jpeg { quality: 80 });
    assert_eq!(b.egress[0].reliability, Reliability::Latest);
    assert_eq!(b.egress[0].to, ["workstation"]);
    assert_eq!(b.ingress.len(), 1);
    assert_eq!(b.ingress[0].key, "gazeflow/demo/attention/attention/png");
    assert_eq!(
        b.ingress[0].reliability,
        Reliability::Reliable,
        "policy block = reliable"
    );
    assert_eq!(b.ingress[0].output, "attention.attention");
    // The car dials nobody; the workstation dials the car.
    assert_eq!(b.peers["workstation"], Vec::<String>::new());
    let bridge = car.local.node(&bridge_id("car")).expect("bridge node");
    assert_eq!(bridge.outputs, ["attention.attention"]);
    assert_eq!(
        bridge.inputs["camera.frame.jpeg"].source,
        Source::Node {
            node: "camera".into(),
            output: "frame".into()
        }
    );

    let ws = plan_machine(&g, "workstation", 30.0).expect("ws plan");
    let ids: Vec<&str> = ws.local.nodes.iter().map(|n| n.id.as_str()).collect();
    assert_eq!(ids, ["remote.workstation", "attention"]);
    let b = ws.bridge.expect("ws bridge");
    assert_eq!(b.peers["car"], ["tls/10.0.0.1:7448"]);
    assert_eq!(b.ingress[0].key, "gazeflow/demo/camera/frame/jpeg");
    assert_eq!(b.egress[0].key, "gazeflow/demo/attention/attention/png");
}

/// A `reliable` reader on the receiving machine blocks its local writer (the bridge), so its
/// queue never drops the oldest; a `latest` reader there keeps dropping.
#[test]
fn reliable_readers_block_on_the_receiving_machine() {
    let text = GRAPH.replace(
        "frame: {source: camera/frame, codec: jpeg, quality: 80}",
        "frame: {source: camera/frame, codec: jpeg, quality: 80, reliability: reliable}",
    );
    let loaded =
        gazeflow_graph::load_texts(Path::new("/cfg/g.yaml"), &[("g.yaml".into(), text)], &[]);
    assert!(!loaded.has_errors(), "{}", loaded.render());
    let g = loaded.graph.expect("graph");
    let ws = plan_machine(&g, "workstation", 30.0).expect("ws plan");
    let attention = ws.local.node("attention").expect("attention here");
    assert_eq!(attention.inputs["frame"].policy, QueuePolicy::Block);
    let car = plan_machine(&g, "car", 30.0).expect("car plan");
    let log = car.local.node("log").expect("log on the car");
    assert_eq!(
        log.inputs["map"].policy,
        QueuePolicy::Block,
        "explicit block kept"
    );
    assert_eq!(
        log.inputs["frame"].policy,
        QueuePolicy::DropOldest,
        "a local edge keeps its policy"
    );
    let latest = plan_machine(&graph(), "workstation", 30.0).expect("ws plan");
    let attention = latest.local.node("attention").expect("attention here");
    assert_eq!(attention.inputs["frame"].policy, QueuePolicy::DropOldest);
}

#[test]
fn zenoh_settings_are_explicit_and_tls_is_mutual() {
    let g = graph();
    let b = plan_machine(&g, "workstation", 5.0)
        .expect("plan")
        .bridge
        .expect("bridge");
    let z = &b.zenoh;
    assert_eq!(z["mode"], "peer");
    assert_eq!(z["connect"]["endpoints"][0], "tls/10.0.0.1:7448");
    assert_eq!(z["scouting"]["multicast"]["enabled"], false);
    assert_eq!(
        z["transport"]["link"]["rx"]["buffer_size"],
        gazeflow_graph::zenoh_config::RX_BUFFER_BYTES,
        "a flood's receive buffers are reused, not allocated a batch at a time"
    );
    assert_eq!(z["transport"]["link"]["tls"]["enable_mtls"], true);
    assert_eq!(
        z["transport"]["link"]["tls"]["root_ca_certificate"],
        "/cfg/certs/ca.pem"
    );
    assert_eq!(z["transport"]["link"]["protocols"][0], "tls");
    assert_eq!(b.start_wait_s, 5.0);
}

#[test]
fn unknown_machine_is_named() {
    let err = plan_machine(&graph(), "wrkstation", 0.0)
        .expect_err("no such machine")
        .to_string();
    assert!(err.contains("no machine `wrkstation`"), "{err}");
    assert!(err.contains("car, workstation"), "{err}");
}
