//! One helper for every end-to-end test: a fresh folder, the real `gazeflow` binary, a
//! watchdog, and checks that nothing of a graph stays behind (processes, shared memory).
#![allow(dead_code)]

#[allow(unused_imports)] // each test file uses some of them
pub use gazeflow_node::view::{GraphView, NodeStatus, NodeView, PortView};
pub mod remote;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The workspace root (where `nodes/` lives).
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh temporary folder for one test, removed when dropped.
pub struct TestDir {
    pub path: PathBuf,
}

impl TestDir {
    pub fn new(name: &str) -> Self {
        let path =
            std::env::temp_dir().join(format!("gazeflow-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).expect("create test dir");
        Self { path }
    }

    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path.join(name);
        std::fs::write(&p, text).expect("write test file");
        p
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// The launcher's extra features (`GAZEFLOW_FEATURES`, shared/launcher/src/build.rs): `tests/run`
/// builds the tests with them, so the node binaries must share them.
fn features() -> Vec<String> {
    match std::env::var("GAZEFLOW_FEATURES") {
        Ok(f) if !f.trim().is_empty() => vec!["--features".into(), f.trim().to_string()],
        _ => Vec::new(),
    }
}

/// Builds every node binary once per test process, without a watchdog, the way the launcher
/// does: a cold build of burn takes longer than any graph test's time limit.
fn nodes_built() {
    static BUILT: std::sync::Once = std::sync::Once::new();
    BUILT.call_once(|| {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut cmd = Command::new(cargo);
        // As the launcher's `cargo_command` (shared/launcher/src/build.rs): the variables `cargo test`
        // set for this package would reach ring's build script, which tracks
        // CARGO_MANIFEST_DIR, and rebuild zenoh's TLS stack on every switch between this build
        // and a plain one.
        for (name, _) in std::env::vars_os() {
            let n = name.to_string_lossy();
            if n == "CARGO_MANIFEST_DIR"
                || n == "CARGO_MANIFEST_PATH"
                || n == "CARGO_CRATE_NAME"
                || n == "CARGO_PRIMARY_PACKAGE"
                || n == "CARGO_TARGET_TMPDIR"
                || n.starts_with("CARGO_PKG_")
                || n.starts_with("CARGO_BIN_EXE_")
            {
                cmd.env_remove(&name);
            }
        }
        let status = cmd
            .current_dir(workspace())
            // Every binary, with the features the launcher's `--bin` build resolves too (over
            // every package: tests/build_once.rs), so its build finds these binaries fresh;
            // the dev-dependency check keeps them sharing every dependency with the test build.
            .args(["build", "--workspace", "--bins", "--quiet"])
            .args(features())
            .status()
            .expect("run cargo");
        assert!(status.success(), "building the node binaries failed");
    });
}

/// `gazeflow ARGS` in `dir`, with a scrubbed environment pointing at this workspace.
pub fn gazeflow(dir: &Path, args: &[&str]) -> Command {
    nodes_built();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_gazeflow"));
    cmd.current_dir(dir)
        .args(args)
        .env("GAZEFLOW_WORKSPACE", workspace())
        .env_remove("GAZEFLOW_NODE_CONFIG")
        .stdin(Stdio::null());
    cmd
}

/// Like [`gazeflow`], inside network namespace `ns` when given (`ip netns exec NS gazeflow`).
pub fn gazeflow_in(ns: Option<&str>, dir: &Path, args: &[&str]) -> Command {
    let Some(ns) = ns else {
        return gazeflow(dir, args);
    };
    nodes_built();
    let mut cmd = Command::new("ip");
    cmd.args(["netns", "exec", ns])
        .arg(env!("CARGO_BIN_EXE_gazeflow"))
        .current_dir(dir)
        .args(args)
        .env("GAZEFLOW_WORKSPACE", workspace())
        .env_remove("GAZEFLOW_NODE_CONFIG")
        .stdin(Stdio::null());
    cmd
}

/// A free TCP port on loopback (for zenoh endpoints in tests).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

/// Runs to completion with a watchdog; panics with the output if it takes longer.
pub fn run_with_timeout(mut cmd: Command, limit: Duration) -> Output {
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    let child = cmd.spawn().expect("spawn gazeflow");
    wait_output(child, limit)
}

/// Waits for `child` with a watchdog, reading its piped streams all the while: a child that
/// writes more than a pipe holds (64 KiB) would otherwise block until the watchdog fired.
pub fn wait_output(mut child: Child, limit: Duration) -> Output {
    let reader = |stream: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(mut s) = stream {
                let _ = s.read_to_end(&mut bytes);
            }
            bytes
        })
    };
    let stdout = reader(
        child
            .stdout
            .take()
            .map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
    );
    let stderr = reader(
        child
            .stderr
            .take()
            .map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
    );
    let start = Instant::now();
    let (status, timed_out) = loop {
        match child.try_wait().expect("wait") {
            Some(status) => break (status, false),
            None if start.elapsed() > limit => {
                let _ = child.kill();
                break (child.wait().expect("wait"), true);
            }
            None => std::thread::sleep(Duration::from_millis(50)),
        }
    };
    // A grandchild that kept the pipes open is not waited for past the watchdog.
    let join = |h: std::thread::JoinHandle<Vec<u8>>| {
        let until = Instant::now() + Duration::from_secs(10);
        while !h.is_finished() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(20));
        }
        if h.is_finished() {
            h.join().unwrap_or_default()
        } else {
            b"(the stream stayed open: a process the child started still holds it)".to_vec()
        }
    };
    let out = Output {
        status,
        stdout: join(stdout),
        stderr: join(stderr),
    };
    if timed_out {
        panic!(
            "timed out after {limit:?}\nstdout:\n{}\nstderr:\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    out
}

/// Text of both streams, for assertions and failure messages.
pub fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Shared-memory files of graph `name`.
pub fn shm_files(name: &str) -> Vec<String> {
    gazeflow_transport::shm_files(name)
        .iter()
        .map(|p| p.display().to_string())
        .collect()
}

/// Whether process `pid` exists.
pub fn alive(pid: u32) -> bool {
    // SAFETY: signal 0 only checks for existence.
    unsafe { libc::kill(pid as i32, 0) == 0 }
}

/// Polls `gazeflow list --json` until `pred` holds for graph `name`; returns that view.
pub fn wait_for_view(
    dir: &Path,
    name: &str,
    limit: Duration,
    pred: impl Fn(&GraphView) -> bool,
) -> GraphView {
    let start = Instant::now();
    loop {
        let out = gazeflow(dir, &["list", "--json"]).output().expect("list");
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            if let Ok(v) = serde_json::from_str::<GraphView>(line) {
                if v.graph == name && pred(&v) {
                    return v;
                }
            }
        }
        assert!(
            start.elapsed() < limit,
            "graph `{name}` never reached the expected state"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The pid of node `id` in a `gazeflow list --json` view.
pub fn node_pid(view: &GraphView, id: &str) -> Option<u32> {
    view.nodes.iter().find(|n| n.id == id)?.pid
}

/// Nodes of a view by id.
pub fn node<'a>(view: &'a GraphView, id: &str) -> &'a NodeView {
    view.nodes
        .iter()
        .find(|n| n.id == id)
        .unwrap_or_else(|| panic!("no node {id} in {view:?}"))
}

/// Messages through all of a node's ports so far (they carry across restarts): it grows while
/// the node works.
pub fn activity(n: &NodeView) -> u64 {
    n.outputs
        .values()
        .chain(n.inputs.values())
        .map(|p| p.count)
        .sum()
}

/// Waits until `path` holds at least `bytes` (a writer has flushed that much), for at most
/// `limit`.
pub fn wait_for_file(path: &Path, bytes: u64, limit: Duration) {
    let start = Instant::now();
    while std::fs::metadata(path).map_or(0, |m| m.len()) < bytes {
        assert!(
            start.elapsed() < limit,
            "{} never reached {bytes} bytes",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Port `name` of a node's inputs or outputs (zero counters when it has none yet).
pub fn port(ports: &std::collections::BTreeMap<String, PortView>, name: &str) -> PortView {
    ports.get(name).cloned().unwrap_or_default()
}

/// Writes `graph` to `g.yaml` in `dir` and runs it to completion (5-minute watchdog).
pub fn run_graph(dir: &TestDir, graph: &str) -> Output {
    let file = dir.write("g.yaml", graph);
    run_with_timeout(
        gazeflow(&dir.path, &["run", file.to_str().expect("utf8")]),
        Duration::from_secs(300),
    )
}

/// The JSON report a `frame-check` node wrote.
pub fn read_report(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
        // The logs of the run say why the check wrote none.
        let logs = path.parent().map(|d| d.join(".gazeflow/logs"));
        let mut said = String::new();
        for dir in logs
            .iter()
            .filter_map(|d| std::fs::read_dir(d).ok())
            .flatten()
            .flatten()
        {
            for f in std::fs::read_dir(dir.path())
                .into_iter()
                .flatten()
                .flatten()
            {
                let name = f.file_name().to_string_lossy().into_owned();
                if name.starts_with("check") || name.starts_with("launcher") {
                    let text = std::fs::read_to_string(f.path()).unwrap_or_default();
                    let tail: Vec<&str> = text.lines().rev().take(15).collect();
                    said += &format!(
                        "--- {name}\n{}\n",
                        tail.into_iter().rev().collect::<Vec<_>>().join("\n")
                    );
                }
            }
        }
        panic!("no report at {}: {e}\n{said}", path.display())
    });
    serde_json::from_str(&text).expect("report is JSON")
}

/// Starts `gazeflow run FILE ARGS` in the background (output captured for failure messages).
pub fn spawn_graph(dir: &Path, file: &Path, args: &[&str]) -> Child {
    let mut all = vec!["run", file.to_str().expect("utf8 path")];
    all.extend_from_slice(args);
    gazeflow(dir, &all)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start gazeflow run")
}

/// Waits until input `input` of node `id` in graph `name` has received more than `n` messages.
pub fn wait_for_input(dir: &Path, name: &str, id: &str, input: &str, n: u64) -> GraphView {
    wait_for_view(dir, name, Duration::from_secs(120), |v| {
        port(&node(v, id).inputs, input).count > n
    })
}

/// Fails the test, naming what is missing, when a prerequisite is absent. Tests that need one
/// are `#[ignore = "needs ..."]`, so a plain `cargo test` reports them as ignored instead of
/// passing them unrun; `--include-ignored` (CI) runs them, and there a missing one fails.
pub fn require(ok: bool, what: &str) {
    assert!(ok, "this test needs {what}");
}

/// `gazeflow run FILE --for SECS` to completion (2-minute watchdog).
pub fn run_for(dir: &Path, file: &Path, secs: u32) -> Output {
    let secs = secs.to_string();
    run_with_timeout(
        gazeflow(
            dir,
            &["run", file.to_str().expect("utf8 path"), "--for", &secs],
        ),
        Duration::from_secs(120),
    )
}

/// The words of node `id`'s row in a run's closing summary (`id status restarts ...`), empty
/// when there is none.
pub fn summary_row<'a>(text: &'a str, id: &str) -> Vec<&'a str> {
    text.lines()
        .filter(|l| !l.starts_with(char::is_whitespace)) // node output lines are indented
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .find(|w| w.first() == Some(&id))
        .unwrap_or_default()
}

/// `gazeflow sim record DIR/NAME --frames FRAMES --no-scene --seed SEED`: a labelled drive for
/// the training tests; its path.
pub fn sim_drive(dir: &TestDir, name: &str, seed: &str, frames: &str) -> String {
    let file = dir.path.join(name);
    let f = file.to_str().expect("utf8").to_string();
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "sim",
                "record",
                &f,
                "--frames",
                frames,
                "--no-scene",
                "--seed",
                seed,
            ],
        ),
        Duration::from_secs(120),
    );
    assert!(out.status.success(), "{}", text(&out));
    f
}

/// `(source_sequence, capture_ns)` and payload of every sample on `topic` of a recording.
pub fn samples(r: &gazeflow_record::Recording, topic: &str) -> Vec<(u64, u64, Vec<u8>)> {
    r.samples(|t| t == topic)
        .expect("read")
        .map(|s| s.expect("decode"))
        .map(|s| {
            let h = s.sample.header;
            (h.source_sequence, h.capture_ns, s.sample.payload)
        })
        .collect()
}
