//! The live view against the Foxglove WebSocket protocol's own client (`@foxglove/ws-protocol`,
//! run by Node.js from tests/foxglove/client.cjs): what it decodes with the advertised schemas
//! is what the logger recorded of the same run; clients that come and go, or misbehave, cost
//! the graph nothing.

mod common;

use base64::Engine;
use common::*;
use gazeflow_msg::Header;
use gazeflow_record::Recording;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn client_dir() -> std::path::PathBuf {
    workspace().join("tests/foxglove")
}

fn require_client() {
    let node = Command::new("node").arg("--version").output();
    require(
        node.is_ok_and(|o| o.status.success()),
        "Node.js (`node` on PATH)",
    );
    require(
        client_dir()
            .join("node_modules/@foxglove/ws-protocol")
            .is_dir(),
        "tests/foxglove/node_modules (`npm ci --prefix tests/foxglove`)",
    );
}

/// Runs the protocol client in `mode`; its JSON lines.
fn client(args: &[&str], limit: Duration) -> Vec<serde_json::Value> {
    let mut cmd = Command::new("node");
    cmd.arg(client_dir().join("client.cjs"))
        .args(args)
        .stdin(Stdio::null());
    let out = run_with_timeout(cmd, limit);
    assert!(out.status.success(), "client {args:?}:\n{}", text(&out));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("client prints JSON lines"))
        .collect()
}

fn graph(name: &str, port: u16, frames: u32, rec: &Path) -> String {
    format!(
        r#"name: {name}
nodes:
  - id: cam
    path: camera-source
    params: {{frames: {frames}, width: 320, height: 240, scene_width: 320, scene_height: 180}}
  - id: log
    path: logger
    params: {{path: "{rec}"}}
  - id: live
    path: foxglove-bridge
    params: {{address: "127.0.0.1:{port}"}}
"#,
        rec = rec.display()
    )
}

fn wait_live(dir: &Path, name: &str) {
    wait_for_view(dir, name, Duration::from_secs(120), |v| {
        node(v, "live").status == NodeStatus::Running
            && node(v, "cam").status == NodeStatus::Running
    });
}

fn header_of(v: &serde_json::Value) -> Header {
    let b64 = v["gazeflow_header"]
        .as_str()
        .expect("the message has the gazeflow header");
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(b64)
        .expect("base64");
    assert_eq!(bytes.len(), gazeflow_msg::HEADER_LEN);
    // The payload is not beside it: validate with a zero length, then put the length back.
    let mut probe = bytes.clone();
    probe[40..44].fill(0);
    let mut h = Header::read_from(&probe).expect("a valid header");
    h.payload_len = u32::from_le_bytes([bytes[40], bytes[41], bytes[42], bytes[43]]);
    h
}

fn finish(child: std::process::Child) -> String {
    let out = wait_output(child, Duration::from_secs(180));
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert_eq!(
        summary_row(&t, "live").get(2),
        Some(&"0"),
        "no restart: {t}"
    );
    t
}

#[test]
#[ignore = "needs Node.js and tests/foxglove/node_modules (tests/run installs them); run with --include-ignored (CI does)"]
fn foxgloves_client_decodes_what_the_logger_recorded() {
    require_client();
    let dir = TestDir::new("foxglove-watch");
    let (port, rec) = (free_port(), dir.path.join("rec.mcap"));
    let file = dir.write("g.yaml", &graph("fx_watch", port, 240, &rec));
    let run = spawn_graph(&dir.path, &file, &[]);
    wait_live(&dir.path, "fx_watch");
    let url = format!("ws://127.0.0.1:{port}");
    let lines = client(
        &[
            "watch",
            &url,
            "15",
            "cam/frame",
            "cam/gaze_truth",
            "/gazeflow/health@3",
        ],
        Duration::from_secs(60),
    );
    let t = finish(run);
    assert!(t.contains(&format!("on ws://127.0.0.1:{port}")), "{t}");

    let channels = lines[0]["channels"].as_array().expect("channel list");
    let schema = |topic: &str| {
        channels
            .iter()
            .find(|c| c["topic"] == topic)
            .map(|c| c["schema"].as_str().unwrap_or_default().to_string())
    };
    for (topic, name) in [
        ("cam/frame", "foxglove.RawImage"),
        ("cam/scene", "foxglove.RawImage"),
        ("cam/gaze", "foxglove.ImageAnnotations"),
        ("cam/gaze_truth", "foxglove.ImageAnnotations"),
        ("cam/labels", "foxglove.ImageAnnotations"),
        ("cam/expert", "gazeflow.DriveCommand"),
        ("/gazeflow/health", "gazeflow.Health"),
    ] {
        assert_eq!(schema(topic).as_deref(), Some(name), "{channels:?}");
    }

    let recording = Recording::open(&rec).expect("the logger's recording");
    let recorded = |topic: &str| -> Vec<(Header, Vec<u8>)> {
        recording
            .samples(|t| t == topic)
            .expect("read")
            .map(|s| s.expect("decode"))
            .map(|s| (s.sample.header, s.sample.payload))
            .collect()
    };
    let (frames, gaze) = (recorded("cam/frame"), recorded("cam/gaze_truth"));
    assert_eq!(frames.len(), 240, "the logger lost nothing");
    let mut seen = [0usize; 3];
    for v in &lines[1..] {
        let topic = v["topic"].as_str().unwrap_or_default();
        if topic == "/gazeflow/health" {
            let h = &v["json"];
            assert_eq!(h["graph"], "fx_watch", "{h}");
            let view: GraphView = serde_json::from_value(h.clone()).expect("the launcher's view");
            assert_eq!(node(&view, "cam").status, NodeStatus::Running, "{h}");
            assert!(
                h["bridge"]["channels"]["cam/frame"]["sent"].as_u64() > Some(0),
                "{h}"
            );
            seen[2] += 1;
            continue;
        }
        let live = header_of(v);
        let list = if topic == "cam/frame" { &frames } else { &gaze };
        let (header, payload) = list
            .iter()
            .find(|(h, _)| h.sequence == live.sequence)
            .unwrap_or_else(|| panic!("{topic} #{} is in the recording", live.sequence));
        assert_eq!(*header, live, "same lineage, capture and publish times");
        assert_eq!(v["stamp_ns"], header.capture_ns.to_string(), "{v}");
        if topic == "cam/frame" {
            assert_eq!(
                (&v["width"], &v["height"]),
                (&320.into(), &240.into()),
                "{v}"
            );
            assert_eq!(v["encoding"], "rgb8");
            assert_eq!(v["data_len"], 320 * 240 * 3);
            seen[0] += 1;
        } else {
            let points = gazeflow_msg::GazePoint::decode_list(payload).expect("points");
            assert_eq!(v["circles"], points.len(), "{v}");
            for (p, xy) in points
                .iter()
                .zip(v["positions"].as_array().expect("positions"))
            {
                assert!((xy[0].as_f64().unwrap_or(f64::NAN) - p.x_px as f64).abs() < 1e-3);
                assert!((xy[1].as_f64().unwrap_or(f64::NAN) - p.y_px as f64).abs() < 1e-3);
            }
            seen[1] += 1;
        }
    }
    assert_eq!(seen, [15, 15, 3]);
}

#[test]
#[ignore = "needs Node.js and tests/foxglove/node_modules (tests/run installs them); run with --include-ignored (CI does)"]
fn clients_that_come_go_or_misbehave_cost_the_graph_nothing() {
    require_client();
    let dir = TestDir::new("foxglove-churn");
    let (port, rec) = (free_port(), dir.path.join("rec.mcap"));
    let frames = 900;
    let file = dir.write("g.yaml", &graph("fx_churn", port, frames, &rec));
    let run = spawn_graph(&dir.path, &file, &[]);
    wait_live(&dir.path, "fx_churn");
    let url = format!("ws://127.0.0.1:{port}");
    let start = Instant::now();
    let rounds = client(&["churn", &url, "8", "cam/frame"], Duration::from_secs(60));
    let rss: Vec<u64> = rounds
        .iter()
        .map(|r| r["rss_kb"].as_u64().expect("rss in the health message"))
        .collect();
    assert_eq!(rss.len(), 8);
    let growth = rss[7].saturating_sub(rss[1]);
    assert!(
        growth < 16 * 1024,
        "the bridge grew by {growth} KiB: {rss:?}"
    );

    let bad = client(&["bad", &url, "cam/frame"], Duration::from_secs(60));
    let said = |key: &str| bad.iter().find_map(|l| l.get(key).cloned());
    // Refused: a 400, or the connection closed without a word; never left hanging.
    let garbage = said("garbage_handshake").expect("garbage handshake answered");
    assert!(
        garbage
            .as_str()
            .is_some_and(|s| s.is_empty() || s.starts_with("HTTP/1.1 400")),
        "{garbage}"
    );
    let unknown = said("unknown_channel_status").expect("status for the unknown channel");
    assert!(unknown.to_string().contains("Unknown channel"), "{unknown}");
    assert_eq!(
        said("width"),
        Some(320.into()),
        "frames still flow: {bad:?}"
    );
    assert!(
        start.elapsed() < Duration::from_secs(frames as u64 / 30),
        "the clients finished while the graph ran"
    );

    let t = finish(run);
    let recording = Recording::open(&rec).expect("the logger's recording");
    let got: Vec<u64> = recording
        .samples(|t| t == "cam/frame")
        .expect("read")
        .map(|s| s.expect("decode").sample.header.sequence)
        .collect();
    assert_eq!(got.len(), frames as usize, "the logger lost nothing: {t}");
    assert!(got.windows(2).all(|w| w[1] == w[0] + 1));
}

#[test]
fn a_taken_port_is_a_clear_error() {
    let dir = TestDir::new("foxglove-port");
    let taken = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = taken.local_addr().expect("addr").port();
    let file = dir.write(
        "g.yaml",
        &graph("fx_port", port, 30, &dir.path.join("rec.mcap")).replace(
            "    path: foxglove-bridge\n",
            "    path: foxglove-bridge\n    restart: never\n",
        ),
    );
    let out = run_for(&dir.path, &file, 20);
    let t = text(&out);
    assert!(t.contains("the port is taken"), "{t}");
    assert!(t.contains("`address` param"), "{t}");
}
