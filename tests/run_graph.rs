//! End-to-end runs of real graphs through `gazeflow run`: content, restarts, stops and
//! shared-memory hygiene.

mod common;

use common::*;
use std::time::Duration;

#[test]
fn two_nodes_pass_1000_frames_intact() {
    let dir = TestDir::new("thousand");
    let report = dir.path.join("report.json");
    let graph = format!(
        "name: e2e_thousand\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {{frames: 1000, fps: 0, width: 320, height: 240}}\n  - id: check\n    path: frame-check\n    inputs:\n      frame: {{source: cam/frame, queue_size: 4, policy: block}}\n    params: {{expect_frames: 1000, width: 320, height: 240, report: \"{}\"}}\n",
        report.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let r = read_report(&report);
    assert_eq!(r["frames"], 1000);
    assert_eq!(r["corrupt"], 0);
    assert_eq!(r["gaps"], 0);
    assert_eq!(r["last_sequence"], 999);
    let t = text(&out);
    assert!(t.contains("check            finished"), "{t}");
    assert!(
        shm_files("e2e_thousand").is_empty(),
        "{:?}",
        shm_files("e2e_thousand")
    );
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_thousand/check.log"))
        .expect("per-node log");
    assert!(log.contains("\"frames\":1000"), "{log}");
}

#[test]
fn kill_9_of_a_node_restarts_it_and_the_graph_goes_on() {
    let dir = TestDir::new("restart");
    let report = dir.path.join("report.json");
    let graph = format!(
        "name: e2e_restart\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {{fps: 50, width: 160, height: 120}}\n    restart: {{policy: on-failure, max_restarts: 3, backoff_ms: 100}}\n  - id: check\n    path: frame-check\n    inputs:\n      frame: cam/frame\n    params: {{report: \"{}\"}}\n",
        report.display()
    );
    let file = dir.write("g.yaml", &graph);
    let launcher = spawn_graph(&dir.path, &file, &["--for", "10"]);
    let view = wait_for_input(&dir.path, "e2e_restart", "check", "frame", 20);
    let cam_pid = node_pid(&view, "cam").expect("cam pid");
    let check_pid = node_pid(&view, "check").expect("check pid");
    // SAFETY: killing a child process of the launcher we started.
    unsafe { libc::kill(cam_pid as i32, libc::SIGKILL) };
    let after = wait_for_view(&dir.path, "e2e_restart", Duration::from_secs(30), |v| {
        node(v, "cam").restarts == 1 && node(v, "cam").status == NodeStatus::Running
    });
    assert_ne!(node_pid(&after, "cam"), Some(cam_pid));
    assert_eq!(
        node_pid(&after, "check"),
        Some(check_pid),
        "the reader must keep running"
    );
    let out = wait_output(launcher, Duration::from_secs(60));
    assert!(out.status.success(), "{}", text(&out));
    let r = read_report(&report);
    assert!(r["restarts_seen"].as_u64() >= Some(1), "{r}");
    assert_eq!(r["corrupt"], 0, "{r}");
    assert!(r["frames"].as_u64() > Some(100), "{r}");
    assert!(
        shm_files("e2e_restart").is_empty(),
        "{:?}",
        shm_files("e2e_restart")
    );
}

#[test]
fn sigint_stops_everything_and_leaves_no_shared_memory() {
    let dir = TestDir::new("sigint");
    let file = dir.write("g.yaml", "name: e2e_sigint\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {fps: 30, width: 64, height: 48}\n  - id: check\n    path: frame-check\n    inputs: {frame: cam/frame}\n");
    let launcher = spawn_graph(&dir.path, &file, &[]);
    let view = wait_for_input(&dir.path, "e2e_sigint", "check", "frame", 5);
    let pids: Vec<u32> = ["cam", "check"]
        .iter()
        .filter_map(|n| node_pid(&view, n))
        .collect();
    assert_eq!(pids.len(), 2);
    assert!(
        !shm_files("e2e_sigint").is_empty(),
        "a running graph has shared memory"
    );
    // SAFETY: signalling the launcher we started.
    unsafe { libc::kill(launcher.id() as i32, libc::SIGINT) };
    let out = wait_output(launcher, Duration::from_secs(30));
    assert!(out.status.success(), "{}", text(&out));
    for pid in pids {
        assert!(!alive(pid), "node process {pid} survived the stop");
    }
    assert!(
        shm_files("e2e_sigint").is_empty(),
        "{:?}",
        shm_files("e2e_sigint")
    );
}

#[test]
fn kill_9_of_the_launcher_takes_nodes_down_and_the_next_start_cleans_up() {
    let dir = TestDir::new("launcher-kill");
    let file = dir.write("g.yaml", "name: e2e_lkill\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {fps: 30, width: 64, height: 48}\n  - id: check\n    path: frame-check\n    inputs: {frame: cam/frame}\n");
    let mut launcher = spawn_graph(&dir.path, &file, &[]);
    let view = wait_for_input(&dir.path, "e2e_lkill", "check", "frame", 5);
    let pids: Vec<u32> = ["cam", "check"]
        .iter()
        .filter_map(|n| node_pid(&view, n))
        .collect();
    launcher.kill().expect("kill -9 launcher");
    let _ = launcher.wait();
    let start = std::time::Instant::now();
    while pids.iter().any(|p| alive(*p)) && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(50));
    }
    for pid in &pids {
        assert!(!alive(*pid), "node {pid} outlived its launcher");
    }
    // The last node out removed what iceoryx2 keeps (its node counter), with no launcher left.
    assert!(
        shm_files("e2e_lkill").is_empty(),
        "after kill -9 of the launcher: {:?}",
        shm_files("e2e_lkill")
    );
    // The next run of the same graph starts, cleans up and leaves nothing behind.
    let out = run_for(&dir.path, &file, 2);
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        shm_files("e2e_lkill").is_empty(),
        "{:?}",
        shm_files("e2e_lkill")
    );
}

#[test]
fn a_node_that_keeps_crashing_is_given_up_and_the_run_fails() {
    let dir = TestDir::new("crashloop");
    let file = dir.write("g.yaml", "name: e2e_crash\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {width: 0}\n    restart: {policy: on-failure, max_restarts: 2, backoff_ms: 50}\n  - id: check\n    path: frame-check\n    inputs: {frame: cam/frame}\n");
    let out = run_with_timeout(
        gazeflow(&dir.path, &["run", file.to_str().expect("utf8")]),
        Duration::from_secs(120),
    );
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1), "{t}");
    assert!(t.contains("gave up after 2 restarts"), "{t}");
    assert!(
        t.contains("check            finished"),
        "the reader ends cleanly once its source is gone: {t}"
    );
}

#[test]
fn a_finishing_source_loses_nothing_still_queued() {
    // A source that sends 3 frames and exits at once: the reader connects to a writer on its
    // first wake-up, and iceoryx2 discards the samples of a writer that is already gone by then;
    // the drain protocol keeps the writer until the reader has them.
    let dir = TestDir::new("drain");
    let report = dir.path.join("report.json");
    let graph = format!(
        "name: e2e_drain\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {{frames: 3, fps: 0, width: 64, height: 48}}\n  - id: check\n    path: frame-check\n    inputs:\n      frame: {{source: cam/frame, queue_size: 8, policy: block}}\n    params: {{expect_frames: 3, report: \"{}\"}}\n",
        report.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let r = read_report(&report);
    assert_eq!(r["frames"], 3, "{r}");
    assert_eq!(r["corrupt"], 0, "{r}");
}

#[test]
fn restart_replaces_one_node_and_logs_show_its_output() {
    let dir = TestDir::new("swap");
    let file = dir.write("g.yaml", "name: e2e_swap\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {fps: 30, width: 64, height: 48}\n  - id: check\n    path: frame-check\n    inputs: {frame: cam/frame}\n");
    let launcher = spawn_graph(&dir.path, &file, &["--for", "10"]);
    let view = wait_for_input(&dir.path, "e2e_swap", "check", "frame", 5);
    let cam_pid = node_pid(&view, "cam").expect("cam");
    let check_pid = node_pid(&view, "check").expect("check");
    // Swap `check` for the same program given by path: a new process, the source untouched.
    let path = workspace().join("target/debug/frame-check");
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "restart",
                "check",
                "--graph",
                "e2e_swap",
                "--path",
                path.to_str().expect("utf8"),
            ],
        ),
        Duration::from_secs(120),
    );
    assert!(out.status.success(), "{}", text(&out));
    let after = wait_for_view(&dir.path, "e2e_swap", Duration::from_secs(30), |v| {
        node_pid(v, "check").is_some_and(|p| p != check_pid)
            && node(v, "check").status == NodeStatus::Running
    });
    assert_eq!(
        node_pid(&after, "cam"),
        Some(cam_pid),
        "the other nodes are not touched"
    );
    assert_eq!(
        node(&after, "check").restarts,
        0,
        "a requested replacement is not a crash restart"
    );
    let bad = run_with_timeout(
        gazeflow(&dir.path, &["restart", "nosuch", "--graph", "e2e_swap"]),
        Duration::from_secs(30),
    );
    assert_eq!(bad.status.code(), Some(1));
    assert!(text(&bad).contains("no node `nosuch`"), "{}", text(&bad));
    let out = wait_output(launcher, Duration::from_secs(60));
    assert!(out.status.success(), "{}", text(&out));
    let logs = run_with_timeout(
        gazeflow(&dir.path, &["logs", "check", "--graph", "e2e_swap"]),
        Duration::from_secs(30),
    );
    let t = String::from_utf8_lossy(&logs.stdout);
    assert!(
        t.contains("--- gazeflow: start ---") && t.contains("--- gazeflow: restart 0 ---"),
        "{t}"
    );
    assert!(t.contains("frame-check: {"), "{t}");
}

#[test]
fn a_builtin_timer_drives_a_node() {
    let dir = TestDir::new("timer");
    let report = dir.path.join("report.json");
    let graph = format!(
        "name: e2e_timer\nnodes:\n  - id: cam\n    path: test-pattern\n    inputs:\n      tick: gazeflow/timer/hz/50\n    params: {{frames: 25, width: 32, height: 24}}\n  - id: check\n    path: frame-check\n    inputs:\n      frame: {{source: cam/frame, policy: block}}\n    params: {{expect_frames: 25, report: \"{}\"}}\n",
        report.display()
    );
    let file = dir.write("g.yaml", &graph);
    let started = std::time::Instant::now();
    let out = run_with_timeout(
        gazeflow(&dir.path, &["run", file.to_str().expect("utf8")]),
        Duration::from_secs(300),
    );
    assert!(out.status.success(), "{}", text(&out));
    let r = read_report(&report);
    assert_eq!(r["frames"], 25, "{r}");
    // 25 ticks at 50 Hz take at least 0.5 s: the timer paces, it does not flood.
    assert!(started.elapsed() >= Duration::from_millis(500));
}

#[test]
fn env_prints_the_settings_to_start_a_node_by_hand() {
    let dir = TestDir::new("env");
    let file = dir.write("g.yaml", "name: e2e_env\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {fps: 5}\n  - id: check\n    path: frame-check\n    inputs: {frame: {source: cam/frame, queue_size: 7}}\n");
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &["env", file.to_str().expect("utf8"), "--node", "check"],
        ),
        Duration::from_secs(60),
    );
    assert!(out.status.success(), "{}", text(&out));
    let cfg: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(cfg["node_id"], "check");
    assert_eq!(cfg["inputs"]["frame"]["service"], "gazeflow/cam/frame");
    assert_eq!(cfg["inputs"]["frame"]["queue_size"], 7);
    assert_eq!(
        cfg["params"]["check_content"], true,
        "manifest defaults are filled in"
    );
    assert!(cfg["control"].is_null());
}

#[test]
fn cpus_pins_a_node_to_the_listed_cpus() {
    let dir = TestDir::new("cpus");
    let file = dir.write("g.yaml", "name: e2e_cpus\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {fps: 30, width: 32, height: 24}\n    cpus: [0]\n  - id: check\n    path: frame-check\n    inputs: {frame: cam/frame}\n");
    let launcher = spawn_graph(&dir.path, &file, &["--for", "10"]);
    let view = wait_for_input(&dir.path, "e2e_cpus", "check", "frame", 3);
    let status = |id: &str| {
        let pid = node_pid(&view, id).expect("pid");
        let text = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("status");
        text.lines()
            .find(|l| l.starts_with("Cpus_allowed_list:"))
            .map(|l| l.split_whitespace().last().unwrap_or("").to_string())
            .expect("cpus line")
    };
    assert_eq!(status("cam"), "0");
    let all = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    if all > 1 {
        assert_ne!(status("check"), "0", "nodes without `cpus` are not pinned");
    }
    // SAFETY: signalling the launcher we started.
    unsafe { libc::kill(launcher.id() as i32, libc::SIGINT) };
    let out = wait_output(launcher, Duration::from_secs(30));
    assert!(out.status.success(), "{}", text(&out));
}

#[test]
fn a_skipped_node_started_by_hand_joins_the_running_graph() {
    let dir = TestDir::new("by-hand");
    let report = dir.path.join("report.json");
    let graph = format!(
        "name: e2e_hand\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {{fps: 30, width: 32, height: 24}}\n  - id: check\n    path: frame-check\n    inputs: {{frame: cam/frame}}\n    params: {{report: \"{}\"}}\n",
        report.display()
    );
    let file = dir.write("g.yaml", &graph);
    let env = run_with_timeout(
        gazeflow(
            &dir.path,
            &["env", file.to_str().expect("utf8"), "--node", "check"],
        ),
        Duration::from_secs(60),
    );
    assert!(env.status.success(), "{}", text(&env));
    let launcher = spawn_graph(&dir.path, &file, &["--skip", "check", "--for", "20"]);
    let sent = |v: &GraphView| port(&node(v, "cam").outputs, "frame").count;
    let view = wait_for_view(&dir.path, "e2e_hand", Duration::from_secs(120), |v| {
        sent(v) > 3
    });
    let by_hand = std::process::Command::new(workspace().join("target/debug/frame-check"))
        .env(
            "GAZEFLOW_NODE_CONFIG",
            String::from_utf8_lossy(&env.stdout).trim(),
        )
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start frame-check by hand");
    // The camera has sent 60 more frames (2 s) with the hand-started node reading (a node
    // started by hand has no control channel, so the launcher's view does not count its input).
    let before = sent(&view);
    wait_for_view(&dir.path, "e2e_hand", Duration::from_secs(120), |v| {
        sent(v) >= before + 60
    });
    // SAFETY: signalling processes this test started.
    unsafe {
        libc::kill(by_hand.id() as i32, libc::SIGINT);
        libc::kill(launcher.id() as i32, libc::SIGINT);
    }
    let hand = wait_output(by_hand, Duration::from_secs(30));
    assert!(hand.status.success(), "{}", text(&hand));
    let r = read_report(&report);
    assert!(r["frames"].as_u64() > Some(20), "{r}");
    assert_eq!(r["corrupt"], 0, "{r}");
    let out = wait_output(launcher, Duration::from_secs(30));
    assert!(out.status.success(), "{}", text(&out));
}

#[test]
fn a_check_that_fails_while_the_graph_stops_fails_the_run() {
    let dir = TestDir::new("stop-fail");
    let file = dir.write("g.yaml", "name: e2e_stopfail\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {fps: 30, width: 64, height: 48}\n  - id: check\n    path: frame-check\n    inputs: {frame: cam/frame}\n    params: {expect_frames: 1}\n");
    let out = run_for(&dir.path, &file, 2);
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1), "{t}");
    assert!(
        t.contains("node `check` failed while stopping (exit 1)"),
        "{t}"
    );
    let row = summary_row(&t, "check");
    assert_eq!(row.get(1), Some(&"failed"), "{t}");
}

/// Two graphs whose names are prefixes of each other run side by side; stopping and cleaning
/// one leaves the other's shared memory and frames alone. Every file is the user's alone.
#[test]
fn graphs_whose_names_are_prefixes_of_each_other_do_not_touch_each_other() {
    use std::os::unix::fs::PermissionsExt;
    let dir = TestDir::new("prefixes");
    let report = dir.path.join("long.json");
    let long = dir.write("long.yaml", &format!("name: e2e_pfx_b\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {{fps: 30, frames: 600, width: 64, height: 48}}\n  - id: check\n    path: frame-check\n    inputs: {{frame: {{source: cam/frame, queue_size: 8, policy: block}}}}\n    params: {{expect_frames: 600, report: \"{}\"}}\n", report.display()));
    let short = dir.write("short.yaml", "name: e2e_pfx\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {fps: 30, width: 64, height: 48}\n  - id: check\n    path: frame-check\n    inputs: {frame: cam/frame}\n");
    let long_run = spawn_graph(&dir.path, &long, &[]);
    wait_for_input(&dir.path, "e2e_pfx_b", "check", "frame", 5);
    let files = shm_files("e2e_pfx_b");
    assert!(!files.is_empty());
    for f in &files {
        let mode = std::fs::metadata(f).expect("stat").permissions().mode();
        assert_eq!(mode & 0o077, 0, "{f} is open to others: {mode:o}");
    }
    let out = run_for(&dir.path, &short, 2);
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        shm_files("e2e_pfx").is_empty(),
        "{:?}",
        shm_files("e2e_pfx")
    );
    for f in &files {
        assert!(
            std::path::Path::new(f).exists(),
            "stopping e2e_pfx removed {f}"
        );
    }
    let out = wait_output(long_run, Duration::from_secs(60));
    assert!(out.status.success(), "{}", text(&out));
    let r = read_report(&report);
    assert_eq!(r["frames"], 600, "{r}");
    assert!(
        shm_files("e2e_pfx_b").is_empty(),
        "{:?}",
        shm_files("e2e_pfx_b")
    );
}

/// A clean benchmark run leaves nothing of its own in /dev/shm (its graph is `bench_<pid>`).
#[test]
fn bench_transport_leaves_no_shared_memory() {
    let dir = TestDir::new("bench-clean");
    let mut cmd = gazeflow(
        &dir.path,
        &[
            "bench",
            "transport",
            "--json",
            "--count",
            "200",
            "--sizes",
            "1024",
            "--placement",
            "any-core",
        ],
    );
    cmd.stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    let child = cmd.spawn().expect("start the bench");
    let pid = child.id();
    let out = wait_output(child, Duration::from_secs(120));
    assert!(out.status.success(), "{}", text(&out));
    let line = String::from_utf8_lossy(&out.stdout)
        .lines()
        .last()
        .unwrap_or_default()
        .to_string();
    let case: serde_json::Value = serde_json::from_str(&line).expect("one JSON object per case");
    assert!(case["p50_us"].as_f64() > Some(0.0), "{case}");
    let left = shm_files(&format!("bench_{pid}"));
    assert!(left.is_empty(), "{left:?}");
}
