//! The two-phase start-up barrier: `connect` once every node said hello (all ports exist),
//! `go` once every node attached its inputs. A bridge says hello only when its peers are
//! linked, so the barrier waits up to `--remote-wait` for it.

use super::{send, Supervisor, BARRIER_TIMEOUT, CONNECT_TIMEOUT};
use gazeflow_node::view::NodeStatus;
use std::time::{Duration, Instant};

impl Supervisor<'_> {
    /// Two phases: when every node said hello (all ports exist), `connect`; when every node
    /// answered `connected` (all inputs attached), `go`.
    pub(super) fn check_barrier(&mut self) {
        if self.barrier_open {
            return;
        }
        if let Some(since) = self.connect_sent {
            let waiting: Vec<&String> = self
                .procs
                .iter()
                .filter(|(_, p)| p.child.is_some() && p.writer.is_some() && !p.connected)
                .map(|(id, _)| id)
                .collect();
            if !waiting.is_empty() && since.elapsed() < CONNECT_TIMEOUT {
                return;
            }
            if !waiting.is_empty() {
                tracing::warn!(
                    "starting although {} did not confirm its inputs within {}s",
                    waiting
                        .iter()
                        .map(|s| s.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                    CONNECT_TIMEOUT.as_secs()
                );
            }
            self.barrier_open = true;
            for p in self.procs.values_mut() {
                if p.writer.is_some() {
                    p.status = NodeStatus::Running;
                    send(p, r#"{"t":"go"}"#);
                }
            }
            return;
        }
        let waiting: Vec<&String> = self
            .procs
            .iter()
            .filter(|(_, p)| p.child.is_some() && p.writer.is_none())
            .map(|(id, _)| id)
            .collect();
        // A bridge says hello once its peers are linked, or after `--remote-wait`.
        let limit = BARRIER_TIMEOUT.max(Duration::from_secs_f64(
            self.opts.remote_wait.max(0.0) + 15.0,
        ));
        let timed_out = self.started.elapsed() > limit;
        if !waiting.is_empty() && !timed_out {
            return;
        }
        if timed_out && !waiting.is_empty() {
            tracing::warn!(
                "starting without {} (no hello within {}s; not using the gazeflow SDK?)",
                waiting
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                limit.as_secs()
            );
        }
        self.connect_sent = Some(Instant::now());
        for p in self.procs.values_mut() {
            if p.writer.is_some() {
                send(p, r#"{"t":"connect"}"#);
            }
        }
    }
}
