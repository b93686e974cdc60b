//! A Python node (public `iceoryx2` package) between two Rust nodes: frames cross the language
//! boundary both ways, intact and in order.

mod common;

use common::*;
use std::process::Command;
use std::time::Duration;

fn python_has_iceoryx2() -> bool {
    Command::new("python3")
        .args(["-c", "import iceoryx2"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

#[test]
#[ignore = "needs python3 with iceoryx2==0.10.0; run with --include-ignored (CI does)"]
fn python_relay_between_rust_nodes_keeps_every_byte() {
    require(
        python_has_iceoryx2(),
        "python3 that can import iceoryx2 (pip install iceoryx2==0.10.0)",
    );
    let dir = TestDir::new("python");
    let relay = workspace().join("examples/python/pattern_relay.py");
    let report = dir.path.join("report.json");
    let graph = format!(
        "name: e2e_python\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {{frames: 200, fps: 0, width: 320, height: 240}}\n  - id: relay\n    path: {}\n    inputs:\n      frame: {{source: cam/frame, queue_size: 4, policy: block}}\n  - id: check\n    path: frame-check\n    inputs:\n      frame: {{source: relay/frame, queue_size: 4, policy: block}}\n    params: {{expect_frames: 200, report: \"{}\"}}\n",
        relay.display(),
        report.display()
    );
    let file = dir.write("g.yaml", &graph);
    let check = run_with_timeout(
        gazeflow(&dir.path, &["check", file.to_str().expect("utf8")]),
        Duration::from_secs(60),
    );
    assert!(
        check.status.success(),
        "the checker reads the Python node's manifest: {}",
        text(&check)
    );
    let out = run_with_timeout(
        gazeflow(&dir.path, &["run", file.to_str().expect("utf8")]),
        Duration::from_secs(300),
    );
    assert!(out.status.success(), "{}", text(&out));
    let r = read_report(&report);
    assert_eq!(r["frames"], 200, "{r}");
    assert_eq!(r["corrupt"], 0, "{r}");
    assert!(
        text(&out).contains("relay            finished"),
        "{}",
        text(&out)
    );
    assert!(
        shm_files("e2e_python").is_empty(),
        "{:?}",
        shm_files("e2e_python")
    );
}
