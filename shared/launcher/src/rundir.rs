//! Where a running graph keeps its control socket and state, and where node logs go.
//!
//! Control: `$XDG_RUNTIME_DIR/gazeflow/<graph>/` (or `/tmp/gazeflow-<uid>/<graph>/`) holds
//! `control.sock` and `launcher.pid`; one graph name runs once per machine, since the name also
//! namespaces its shared memory. Logs: `<workdir>/.gazeflow/logs/<graph>/<node>.log`, kept after
//! the run.

use std::path::{Path, PathBuf};

/// Base folder of all running graphs' control folders.
pub fn runtime_base() -> PathBuf {
    match std::env::var_os("XDG_RUNTIME_DIR") {
        Some(d) if Path::new(&d).is_dir() => PathBuf::from(d).join("gazeflow"),
        // SAFETY: getuid has no preconditions and cannot fail.
        _ => std::env::temp_dir().join(format!("gazeflow-{}", unsafe { libc::getuid() })),
    }
}

/// Control folder of graph `graph`.
pub fn control_dir(graph: &str) -> PathBuf {
    runtime_base().join(graph)
}

/// Control socket of graph `graph`.
pub fn control_socket(graph: &str) -> PathBuf {
    control_dir(graph).join("control.sock")
}

/// Log folder of graph `graph` under `workdir`.
pub fn log_dir(workdir: &Path, graph: &str) -> PathBuf {
    workdir.join(".gazeflow").join("logs").join(graph)
}

/// Names of graphs with a control folder (running, or left by a crashed launcher).
pub fn known_graphs() -> Vec<String> {
    let Ok(dir) = std::fs::read_dir(runtime_base()) else {
        return Vec::new();
    };
    let mut names: Vec<String> = dir
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("launcher.pid").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The pid of graph `graph`'s launcher if it is still alive.
pub fn live_launcher(graph: &str) -> Option<u32> {
    let pid: u32 = std::fs::read_to_string(control_dir(graph).join("launcher.pid"))
        .ok()?
        .trim()
        .parse()
        .ok()?;
    // SAFETY: kill with signal 0 only checks that the process exists.
    let alive = unsafe { libc::kill(pid as libc::pid_t, 0) } == 0;
    alive.then_some(pid)
}
