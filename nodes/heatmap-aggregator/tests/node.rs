//! The aggregator as a real process between a gaze writer and a map reader (SDK in this test):
//! one map per gaze message, peaks where the points are, lineage carried, decay between frames.

use gazeflow_graph::runtime::{InputConfig, NodeConfig, OutputConfig, ServiceSettings};
use gazeflow_graph::{QueuePolicy, Source};
use gazeflow_node::msg::{GazePoint, PixelEncoding};
use gazeflow_node::{Event, Lineage, Node};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

const GRAPH: &str = "hm_node_test";

fn settings() -> ServiceSettings {
    ServiceSettings {
        max_queue: 8,
        max_readers: 3,
        block: true,
    }
}

fn input(node: &str, output: &str, kind: &str) -> InputConfig {
    InputConfig {
        source: Source::Node {
            node: node.into(),
            output: output.into(),
        },
        service: Some(format!("gazeflow/{node}/{output}")),
        kind: kind.into(),
        queue_size: 8,
        policy: QueuePolicy::Block,
        service_settings: settings(),
    }
}

fn config(
    id: &str,
    inputs: &[(&str, InputConfig)],
    outputs: &[(&str, &str)],
    params: serde_json::Value,
) -> NodeConfig {
    NodeConfig {
        graph: GRAPH.into(),
        node_id: id.into(),
        params: params.as_object().cloned().unwrap_or_default(),
        inputs: inputs
            .iter()
            .map(|(n, i)| (n.to_string(), i.clone()))
            .collect(),
        outputs: outputs
            .iter()
            .map(|(n, kind)| {
                (
                    n.to_string(),
                    OutputConfig {
                        service: format!("gazeflow/{id}/{n}"),
                        kind: kind.to_string(),
                        service_settings: settings(),
                    },
                )
            })
            .collect::<BTreeMap<_, _>>(),
        control: None,
    }
}

#[test]
fn maps_peak_at_the_gaze_and_decay_between_frames() {
    let mut writer = Node::with_config(
        config(
            "gaze",
            &[],
            &[("points", "gaze_points")],
            serde_json::json!({}),
        ),
        None,
    )
    .expect("writer");
    let mut gaze_out = writer.take_output("points").expect("points");
    let mut reader = Node::with_config(
        config(
            "sink",
            &[("map", input("agg", "attention", "attention_map"))],
            &[],
            serde_json::json!({}),
        ),
        None,
    )
    .expect("reader");
    let agg_cfg = config(
        "agg",
        &[("gaze", input("gaze", "points", "gaze_points"))],
        &[("attention", "attention_map")],
        serde_json::json!({"width": 160, "height": 120, "sigma_px": 6.0, "decay": 0.5}),
    );
    let mut agg = std::process::Command::new(env!("CARGO_BIN_EXE_heatmap-aggregator"))
        .env(
            "GAZEFLOW_NODE_CONFIG",
            serde_json::to_string(&agg_cfg).expect("json"),
        )
        .spawn()
        .expect("start aggregator");
    // Without a launcher there is no barrier: wait until the aggregator has subscribed.
    let start = Instant::now();
    while gaze_out.reader_count() == 0 {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the aggregator never subscribed"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let frames = [
        vec![(40.0, 30.0)],
        vec![],
        vec![(120.0, 90.0), (10.0, 100.0)],
    ];
    for (i, pts) in frames.iter().enumerate() {
        let points: Vec<GazePoint> = pts
            .iter()
            .map(|&(x, y)| GazePoint {
                x_px: x,
                y_px: y,
                stamp_ns: 0,
            })
            .collect();
        let lineage = Lineage {
            capture_ns: 1000 + i as u64,
            source_sequence: 7 + i as u64,
        };
        gaze_out
            .send(&GazePoint::encode_list(&points), lineage)
            .expect("send gaze");
    }
    let mut maps = Vec::new();
    let start = Instant::now();
    while maps.len() < frames.len() && start.elapsed() < Duration::from_secs(20) {
        if let Some(Event::Input(m)) = reader
            .recv_timeout(Duration::from_millis(200))
            .expect("recv")
        {
            let (info, px) = m.image().expect("image");
            assert_eq!(
                (info.width, info.height, info.encoding),
                (160, 120, PixelEncoding::Mono8)
            );
            maps.push((m.header.source_sequence, m.header.capture_ns, px.to_vec()));
        }
    }
    terminate(agg.id());
    let _ = agg.wait();
    assert_eq!(maps.len(), 3, "one map per gaze message");
    let at = |m: &Vec<u8>, x: usize, y: usize| m[y * 160 + x];
    assert_eq!(
        (maps[0].0, maps[0].1),
        (7, 1000),
        "lineage is the gaze message's"
    );
    assert_eq!(at(&maps[0].2, 40, 30), 255, "a fresh point peaks at 255");
    assert_eq!(at(&maps[0].2, 120, 90), 0);
    assert_eq!(
        at(&maps[1].2, 40, 30),
        128,
        "an empty frame halves the map at r = 0.5"
    );
    assert_eq!(at(&maps[2].2, 40, 30), 64);
    assert_eq!(at(&maps[2].2, 120, 90), 255);
    assert_eq!(at(&maps[2].2, 10, 100), 255);
}

/// Asks the aggregator to stop the way the launcher does (SIGTERM).
fn terminate(pid: u32) {
    let _ = std::process::Command::new("kill")
        .arg("-TERM")
        .arg(pid.to_string())
        .status();
}
