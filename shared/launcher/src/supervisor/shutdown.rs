//! The ordered stop of a run: SIGTERM to every node, a grace period (a second Ctrl-C cuts it
//! short), SIGKILL for stragglers, then shared-memory cleanup and the final report.

use super::{Outcome, Supervisor, SIGNALS, TICK};
use crate::spawn::{self, describe_exit};
use crate::Result;
use gazeflow_node::view::NodeStatus;
use std::sync::atomic::Ordering;
use std::time::Instant;

impl Supervisor<'_> {
    pub(super) fn stop_all(&mut self) {
        let signals_before = SIGNALS.load(Ordering::SeqCst);
        // Nodes first, bridges once the nodes are gone: a bridge still carries what the
        // nodes sent last, and then tells the other machines these streams ended.
        for p in self.procs.values_mut() {
            p.restart_at = None;
            if let (Some(child), false) = (&p.child, p.bridge) {
                spawn::signal(child, libc::SIGTERM);
            }
        }
        let mut bridges_signalled = false;
        let deadline = Instant::now() + self.opts.grace;
        loop {
            self.handle_events();
            self.release_drains(true);
            if !bridges_signalled && self.procs.values().all(|p| p.bridge || p.child.is_none()) {
                bridges_signalled = true;
                for p in self.procs.values().filter(|p| p.bridge) {
                    if let Some(child) = &p.child {
                        spawn::signal(child, libc::SIGTERM);
                    }
                }
            }
            let mut running = 0;
            for (id, p) in self.procs.iter_mut() {
                if let Some(child) = p.child.as_mut() {
                    match child.try_wait() {
                        Ok(Some(status)) => {
                            let exit = describe_exit(&status);
                            p.child = None;
                            if failed_while_stopping(&status) {
                                tracing::warn!("node `{id}` failed while stopping ({exit})");
                                p.status = NodeStatus::Failed;
                            } else if matches!(
                                p.status,
                                NodeStatus::Running | NodeStatus::Starting | NodeStatus::Restarting
                            ) {
                                p.status = NodeStatus::Stopped;
                            }
                            p.last_exit = Some(exit);
                        }
                        _ => running += 1,
                    }
                } else if p.status == NodeStatus::Restarting {
                    p.status = NodeStatus::Stopped;
                }
            }
            if running == 0 {
                break;
            }
            let again = SIGNALS.load(Ordering::SeqCst) > signals_before;
            if Instant::now() >= deadline || again {
                for (id, p) in self.procs.iter_mut() {
                    if let Some(child) = p.child.as_mut() {
                        tracing::warn!("node `{id}` did not stop in time; killing it");
                        spawn::signal(child, libc::SIGKILL);
                        let _ = child.wait();
                        p.child = None;
                        p.last_exit = Some("killed at stop".into());
                        p.status = NodeStatus::Stopped;
                    }
                }
                break;
            }
            std::thread::sleep(TICK);
        }
    }

    pub(super) fn finish(self) -> Result<Outcome> {
        let _ = gazeflow_transport::cleanup_stale(&self.graph.name);
        let _ = gazeflow_transport::remove_idle_namespace(&self.graph.name);
        let left = gazeflow_transport::shm_files(&self.graph.name);
        if !left.is_empty() {
            tracing::warn!(
                "{} shared-memory file(s) of `{}` remain in /dev/shm",
                left.len(),
                self.graph.name
            );
        }
        let _ = std::fs::remove_file(self.control_dir.join("control.sock"));
        let _ = std::fs::remove_file(self.control_dir.join("launcher.pid"));
        let _ = std::fs::remove_dir(&self.control_dir);
        let nodes = self
            .view
            .lock()
            .map(|v| v.nodes.clone())
            .unwrap_or_default();
        let failed = nodes.iter().any(|n| n.status == NodeStatus::Failed);
        Ok(Outcome { nodes, failed })
    }
}

/// Whether a node that exited during the stop failed on its own: a non-zero exit status (its
/// own verdict, e.g. a check that did not pass) or a crash. Death by the stop's own signals
/// (SIGTERM, SIGINT from the terminal, SIGKILL after the grace period) is not a failure.
pub(crate) fn failed_while_stopping(status: &std::process::ExitStatus) -> bool {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(code), _) => code != 0,
        (None, Some(sig)) => ![libc::SIGTERM, libc::SIGINT, libc::SIGKILL].contains(&sig),
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::failed_while_stopping;
    use std::os::unix::process::ExitStatusExt;
    use std::process::ExitStatus;

    #[test]
    fn own_failures_count_and_the_stop_does_not() {
        // (wait status as waitpid gives it, failed?)
        let cases = [
            (0, false),             // exit 0 on SIGTERM: a clean stop
            (1 << 8, true),         // exit 1: e.g. frame-check "expected 1 frames, got 89"
            (101 << 8, true),       // exit 101: a Rust panic
            (libc::SIGTERM, false), // killed by the stop's SIGTERM (no handler)
            (libc::SIGINT, false),  // Ctrl-C reached the node too
            (libc::SIGKILL, false), // killed after the grace period
            (libc::SIGSEGV, true),  // crashed while stopping
            (libc::SIGABRT, true),
        ];
        for (raw, failed) in cases {
            let status = ExitStatus::from_raw(raw);
            assert_eq!(failed_while_stopping(&status), failed, "{status:?}");
        }
    }
}
