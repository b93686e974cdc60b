//! A link between two machines that drops: during a stream (it resumes, and the loss is
//! counted), and at its end, during the flush, or for good (no graph ever waits for an end
//! the link lost). Two network namespaces on a veth pair (root only; `#[ignore]`d with a
//! message elsewhere).

mod common;

use common::remote::*;
use common::*;
use gazeflow_bench::netns;
use std::path::Path;
use std::process::Output;
use std::time::Duration;

#[test]
#[ignore = "needs root for network namespaces; run with --include-ignored (CI does)"]
fn link_that_drops_resumes_and_counts_the_loss() {
    let _one = serial();
    let pair = net_pair(1);
    // zenoh 1.10.2 can wedge the relink (docs/remote.md, "Known limits"): the bridge that
    // sees its stream silent after the link came back opens a new session, and the stream
    // resumes all the same.
    let (car, ws, r) = flap_once(&pair);
    assert!(car.status.success() && ws.status.success());
    let t = text(&ws);
    assert!(t.contains("link to machine car lost"), "{t}");
    assert!(t.contains("link to machine car back after"), "{t}");
    assert_eq!(r["corrupt"], 0, "{r}");
    assert_eq!(r["restarts_seen"], 0, "{r}");
    assert_eq!(
        r["last_sequence"], 449,
        "the stream resumed to its end: {r}"
    );
    let gaps = r["gaps"].as_u64().unwrap_or(0);
    assert!(gaps >= 30, "5 s without a link lose frames: {r}");
    assert_eq!(r["frames"].as_u64().unwrap_or(0) + gaps, 450, "{r}");
    // Both launchers said how the run went, and no node was restarted.
    for out in [&car, &ws] {
        let summary = text(out);
        assert!(!summary.contains("restart 1/"), "{summary}");
    }
}

#[test]
#[ignore = "needs root for network namespaces; run with --include-ignored (CI does)"]
fn a_link_that_flaps_again_and_again_resumes_or_ends_never_hangs() {
    let _one = serial();
    let pair = net_pair(4);
    let dir = TestDir::new("remote-flaps");
    let report = dir.path.join("report.json");
    let (name, frames) = ("rm_flaps", 1500);
    let file = dir.write("g.yaml", &flap_graph(name, frames, &report));
    let give_up = ["--remote-give-up", "8"];
    let car = start(&dir.path, &file, "car", Some(&pair.a), &give_up);
    let ws = start(&dir.path, &file, "ws", Some(&pair.b), &give_up);
    let ws_graph = format!("{name}-ws");
    let received = |v: &GraphView| port(&node(v, "check").inputs, "frame").count;
    let mut seen = received(&wait_for_input(&dir.path, &ws_graph, "check", "frame", 30));
    // Three outages of different lengths, each once frames flow again after the last one.
    // The first relink must carry the stream again (a wedged one is mended by a new
    // session); a later one that zenoh leaves without a transport for good (docs/remote.md,
    // "Known limits": seen in about 1 run of 12) must end the stream by the give-up, never
    // hold the graph.
    let mut resumed = 0;
    for (k, secs) in [4.0, 2.5, 5.0].into_iter().enumerate() {
        pair.link_down();
        std::thread::sleep(Duration::from_secs_f64(secs));
        pair.link_up();
        let back = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            wait_for_view(&dir.path, &ws_graph, Duration::from_secs(20), |v| {
                received(v) > seen + 30
            })
        }));
        let Ok(view) = back else {
            eprintln!("flap {k} ({secs} s): the stream did not resume within 20 s");
            break;
        };
        eprintln!("flap {k}: {seen} -> {} frames", received(&view));
        seen = received(&view);
        resumed += 1;
    }
    let started = std::time::Instant::now();
    let (car, ws) = (finish(car, "car"), finish(ws, "ws"));
    assert!(car.status.success() && ws.status.success());
    assert!(
        started.elapsed() < Duration::from_secs(90),
        "the graphs took {:?} to end",
        started.elapsed()
    );
    let t = text(&ws);
    assert!(resumed >= 1, "the first relink carried nothing: {t}");
    if resumed < 3 {
        assert!(t.contains("unlinked for 8 s"), "no give-up: {t}");
    }
    // 2.5 s is inside zenoh's 3 s lease: that outage may pass without a relink.
    assert!(
        t.matches("link to machine car lost").count() >= resumed.min(2),
        "{t}"
    );
    let r = read_report(&report);
    assert_eq!(r["corrupt"], 0, "{r}");
    let last = r["last_sequence"].as_u64().unwrap_or(0);
    if resumed == 3 {
        assert_eq!(
            last,
            u64::from(frames) - 1,
            "the stream ran to its end: {r}"
        );
    }
    let gaps = r["gaps"].as_u64().unwrap_or(0);
    assert_eq!(r["frames"].as_u64().unwrap_or(0) + gaps, last + 1, "{r}");
}

/// 450 frames at 30 fps from the car to the workstation, the link cut for 5 s after 60 of
/// them: both launchers' output and frame-check's report. The workstation gives up on a link
/// that stays down for 8 s (an outage of 5 s is 3 s unlinked, then a redial within 1 s).
fn flap_once(pair: &netns::NetPair) -> (Output, Output, serde_json::Value) {
    let dir = TestDir::new("remote-flap");
    let report = dir.path.join("report.json");
    let name = "rm_flap";
    let file = dir.write("g.yaml", &flap_graph(name, 450, &report));
    let give_up = ["--remote-give-up", "8"];
    let car = start(&dir.path, &file, "car", Some(&pair.a), &give_up);
    let ws = start(&dir.path, &file, "ws", Some(&pair.b), &give_up);
    let view = wait_for_input(&dir.path, &format!("{name}-ws"), "check", "frame", 60);
    let note = node(&view, "remote.ws").note.clone().unwrap_or_default();
    assert!(note.contains("car: linked"), "{view:?}");
    pair.link_down();
    std::thread::sleep(Duration::from_secs(5));
    pair.link_up();
    let (car, ws) = (finish(car, "car"), finish(ws, "ws"));
    let r = read_report(&report);
    (car, ws, r)
}

/// The test pattern on the car, frame-check on the workstation, over the veth pair.
fn flap_graph(name: &str, frames: u32, report: &Path) -> String {
    format!(
        r#"name: {name}
machines:
  car: {{listen: tcp/{a}:7447}}
  ws: {{connect: tcp/{a}:7447}}
nodes:
  - id: cam
    path: test-pattern
    params: {{width: 848, height: 480, fps: 30, frames: {frames}}}
  - id: check
    path: frame-check
    machine: ws
    inputs:
      frame: {{source: cam/frame, reliability: latest}}
    params: {{report: "{report}"}}
"#,
        a = netns::ADDR_A,
        report = report.display()
    )
}

/// Waits until `launcher` has exited (or `limit` passed); whether it has.
fn exited(launcher: &mut Launcher, limit: Duration) -> bool {
    let start = std::time::Instant::now();
    while start.elapsed() < limit {
        match launcher.0.as_mut().map(|c| c.try_wait()) {
            Some(Ok(Some(_))) | None => return true,
            _ => std::thread::sleep(Duration::from_millis(50)),
        }
    }
    false
}

#[test]
#[ignore = "needs root for network namespaces; run with --include-ignored (CI does)"]
fn a_link_that_drops_at_the_end_never_holds_the_graph() {
    let _one = serial();
    let pair = net_pair(3);
    let frames = 150;
    // (frames the car has sent when the link drops, seconds it stays down; `None`:
    // until the car's launcher has ended): before the stream's end, right at it and during
    // the flush, the link returning while the car's bridge still repeats its end (which then
    // arrives late, or the car's end token does) or after the car has gone (the workstation
    // gives up). The views' counts lag, so each drop falls a little later than its count.
    let f = u64::from(frames);
    let cases = [
        (f - 60, Some(4.0)),
        (f - 30, Some(4.0)),
        (f - 10, Some(2.0)),
        (f - 30, None),
    ];
    for (i, (at, back)) in cases.into_iter().enumerate() {
        let dir = TestDir::new(&format!("remote-end-flap-{i}"));
        let report = dir.path.join("report.json");
        let name = format!("rm_endflap{i}");
        let file = dir.write("g.yaml", &flap_graph(&name, frames, &report));
        let give_up = ["--remote-give-up", "3"];
        let mut car = start(&dir.path, &file, "car", Some(&pair.a), &give_up);
        let ws = start(&dir.path, &file, "ws", Some(&pair.b), &give_up);
        // The car's count: under load a `latest` reader may never see the frame `at`.
        wait_for_view(
            &dir.path,
            &format!("{name}-car"),
            Duration::from_secs(120),
            |v| port(&node(v, "cam").outputs, "frame").count > at,
        );
        pair.link_down();
        match back {
            Some(secs) => std::thread::sleep(Duration::from_secs_f64(secs)),
            None => assert!(
                exited(&mut car, Duration::from_secs(60)),
                "case {i}: the car ends alone"
            ),
        }
        pair.link_up();
        let started = std::time::Instant::now();
        let (car, ws) = (finish(car, "car"), finish(ws, "ws"));
        assert!(car.status.success(), "case {i}: {}", text(&car));
        assert!(ws.status.success(), "case {i}: {}", text(&ws));
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "case {i}: the workstation took {:?} to end",
            started.elapsed()
        );
        let t = text(&ws);
        if back.is_none() {
            assert!(
                t.contains("unlinked for") || t.contains("has ended"),
                "case {i}: {t}"
            );
        }
        let r = read_report(&report);
        assert_eq!(r["corrupt"], 0, "case {i}: {r}");
        assert!(r["frames"].as_u64().unwrap_or(0) > 0, "case {i}: {r}");
    }
}
