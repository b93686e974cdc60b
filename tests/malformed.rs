//! A second writer on an input throws malformed and foreign frames into a running graph at a
//! few hundred per second: none reaches node code, every one is counted, and the counters
//! stay true (no wrapped gap sums, no false gaps from mixed sequence streams).

mod common;

use common::*;
use gazeflow_msg::{FrameInfo, Header, MessageKind, PixelEncoding, FRAME_INFO_LEN, HEADER_LEN};
use gazeflow_transport::{OverflowPolicy, ServiceOptions, Session};
use std::time::{Duration, Instant};

/// One injected sample: (payload, header payload_len override, producer, publish_ns override).
type Injected = (Vec<u8>, Option<u32>, &'static str, Option<u64>);

fn bad_samples() -> Vec<Injected> {
    let good = |w: u32, h: u32| {
        let info = FrameInfo::packed(w, h, PixelEncoding::Rgb8);
        let mut p = vec![0u8; info.payload_len()];
        info.write_to(&mut p);
        p
    };
    let raw = |w: u32, h: u32, stride: u32, enc: u32, len: usize| {
        let mut p = vec![0u8; len];
        for (i, v) in [w, h, stride, enc].into_iter().enumerate() {
            p[i * 4..i * 4 + 4].copy_from_slice(&v.to_le_bytes());
        }
        p
    };
    let frame = good(160, 120);
    vec![
        (vec![0u8; 8], None, "cam", None),       // 8 bytes, layout needs 16
        (frame.clone(), Some(100), "cam", None), // payload_len cuts the sample
        (
            raw(160, 120, 100, 0, FRAME_INFO_LEN + 100 * 120),
            None,
            "cam",
            None,
        ), // stride < row
        (raw(160, u32::MAX, u32::MAX, 0, 4096), None, "cam", None), // overflowing size
        (frame[..frame.len() - 7].to_vec(), None, "cam", None), // truncated frame
        (
            raw(160, 120, 480, 77, FRAME_INFO_LEN + 480 * 120),
            None,
            "cam",
            None,
        ), // unknown encoding
        (frame.clone(), None, "cam", Some(0)),   // publish_ns = 0
        (frame.clone(), None, "intruder", None), // well formed, not the source
    ]
}

#[test]
fn malformed_and_foreign_frames_never_reach_node_code() {
    let dir = TestDir::new("malformed");
    let report = dir.path.join("report.json");
    let graph = format!(
        "name: e2e_malformed\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {{fps: 60, frames: 600, width: 160, height: 120}}\n  - id: relay\n    path: frame-relay\n    inputs:\n      frame: {{source: cam/frame, queue_size: 16}}\n  - id: check\n    path: frame-check\n    inputs:\n      frame: {{source: relay/frame, queue_size: 16}}\n    params: {{pattern_sequence: source, width: 160, height: 120, report: \"{}\"}}\n",
        report.display()
    );
    let file = dir.write("g.yaml", &graph);
    let launcher = spawn_graph(&dir.path, &file, &[]);
    wait_for_input(&dir.path, "e2e_malformed", "relay", "frame", 5);

    // The same service settings the launcher gave the graph: one reader with queue 16.
    let session = Session::open("e2e_malformed", "intruder").expect("session");
    let opts = ServiceOptions {
        max_queue: 16,
        max_readers: 3,
        policy: OverflowPolicy::DropOldest,
    };
    let publisher = session
        .publisher("gazeflow/cam/frame", &opts, 64 * 1024)
        .expect("a second writer");
    let samples = bad_samples();
    let mut sent = 0u64;
    let start = Instant::now();
    let mut sequence = 5_000_000_000u64; // far from the camera's own numbers
    while start.elapsed() < Duration::from_secs(4) {
        for (payload, len, producer, publish) in &samples {
            let mut h = Header::new(MessageKind::Frame, producer);
            h.sequence = sequence;
            sequence += 1;
            h.publish_ns = publish.unwrap_or_else(gazeflow_msg::time::now_ns);
            h.capture_ns = h.publish_ns;
            h.payload_len = len.unwrap_or(payload.len() as u32);
            let mut loan = publisher.loan(HEADER_LEN + payload.len()).expect("loan");
            let bytes = loan.bytes_mut();
            h.write_to(bytes);
            bytes[HEADER_LEN..].copy_from_slice(payload);
            loan.send().expect("send");
            sent += 1;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    drop(publisher);
    drop(session);
    let foreign_sent = sent / samples.len() as u64;
    let view = wait_for_view(&dir.path, "e2e_malformed", Duration::from_secs(20), |v| {
        let f = port(&node(v, "relay").inputs, "frame");
        (f.malformed + f.foreign) * 10 >= sent * 9
    });
    let f = port(&node(&view, "relay").inputs, "frame");
    assert!(f.foreign >= foreign_sent * 9 / 10, "{f:?} of {sent}");
    assert!(
        f.malformed >= (sent - foreign_sent) * 9 / 10,
        "{f:?} of {sent}"
    );
    assert_eq!(f.dropped, 0, "{f:?}");
    let out = wait_output(launcher, Duration::from_secs(120));
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    let r = read_report(&report);
    assert_eq!(r["corrupt"], 0, "{r}");
    assert_eq!(r["wrong_size"], 0, "{r}");
    assert_eq!(r["frames"], 600, "every camera frame got through: {r}");
    assert_eq!(
        r["gaps"], 0,
        "the intruder's numbers must not count as gaps: {r}"
    );
    assert!(
        r["p99_us"].as_f64() < Some(1e7),
        "no implausible latency: {r}"
    );
    assert!(sent >= 10 * samples.len() as u64, "sent only {sent}");
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_malformed/relay.log"))
        .expect("relay log");
    assert!(log.contains("rejected malformed message"), "{log}");
    assert!(
        log.contains("producer `intruder` is not this input's source"),
        "{log}"
    );
    assert!(
        shm_files("e2e_malformed").is_empty(),
        "{:?}",
        shm_files("e2e_malformed")
    );
}
