//! The two-launcher harness of the cross-machine tests (`tests/remote.rs`,
//! `tests/remote_flap.rs`): a launcher per machine, output captured, killed if a test fails
//! first, one such test at a time, and the veth pair between two namespaces.
#![allow(dead_code)]

use super::{gazeflow_in, text, wait_output};
use gazeflow_bench::netns;
use std::path::Path;
use std::process::{Child, Output, Stdio};
use std::time::Duration;

/// A running launcher; killed (with its nodes) if a test fails before waiting for it, so a
/// failed test leaves no launcher behind to block the next run of the same graph.
pub struct Launcher(pub Option<Child>);

impl Drop for Launcher {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// The tests of this file run one at a time: each drives two launchers and a bridge per machine
/// at camera rate, and on a 2-core machine two of them at once starve each other's links (a
/// workstation then redials for seconds and the link-drop test's timing no longer holds).
pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    static ONE: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Starts `gazeflow run FILE --machine M` (in namespace `ns`), output captured.
pub fn start(dir: &Path, file: &Path, machine: &str, ns: Option<&str>, extra: &[&str]) -> Launcher {
    let mut args = vec![
        "run",
        file.to_str().expect("utf8"),
        "--machine",
        machine,
        "--no-build",
    ];
    args.extend_from_slice(extra);
    Launcher(Some(
        gazeflow_in(ns, dir, &args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start gazeflow run --machine"),
    ))
}

pub fn finish(mut launcher: Launcher, what: &str) -> Output {
    let child = launcher.0.take().expect("a started launcher");
    let out = wait_output(child, Duration::from_secs(180));
    eprintln!("--- {what}:\n{}", text(&out));
    out
}

pub fn net_pair(tag: u32) -> netns::NetPair {
    match netns::NetPair::create(tag) {
        Ok(p) => p,
        Err(why) => panic!("this test needs two network namespaces (root, iproute2): {why}"),
    }
}
