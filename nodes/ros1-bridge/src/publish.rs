//! The node's loop: commands in, paced, out to ROS.

use crate::pacer::{Action, Cmd, Pacer};
use crate::Params;
use anyhow::Result;
use gazeflow_msg::time::now_ns;
use gazeflow_msg::DriveCommand;
use gazeflow_node::{Event, Node};
use gazeflow_ros1::msgs::{AckermannDrive, AckermannDriveStamped, Header};
use gazeflow_roslink::{Config, PublisherLink};
use std::time::{Duration, Instant};

/// Longest wait between two looks at the clock (the node's note is refreshed as often).
const NOTE_EVERY: Duration = Duration::from_secs(1);

/// Publishes until the input closes or the node is stopped; then one last stop.
pub fn run(node: &mut Node, p: &Params, mut pacer: Pacer) -> Result<()> {
    let name = if p.ros_node_name.is_empty() {
        format!("gazeflow_{}", node.id())
    } else {
        p.ros_node_name.clone()
    };
    let cfg = Config::new(&p.master_uri, &name, &p.topic)?;
    tracing::info!(
        "publishing drive commands on {} ({}) through the ROS master {}",
        cfg.topic,
        AckermannDriveStamped::TYPE,
        cfg.master_uri
    );
    let link = PublisherLink::start(
        cfg,
        AckermannDriveStamped::TYPE,
        AckermannDriveStamped::DEFINITION,
    )?;
    let mut out = Out {
        link,
        frame_id: p.frame_id.clone(),
        seq: 0,
    };
    let (mut rejected, mut stops) = (0u64, 0u64);
    let mut noted = Instant::now();
    loop {
        let now = Instant::now();
        let wait = pacer
            .next_deadline()
            .map_or(NOTE_EVERY, |d| d.saturating_duration_since(now))
            .min(NOTE_EVERY);
        match node.recv_timeout(wait)? {
            Some(Event::Input(msg)) => match DriveCommand::decode(msg.payload()) {
                Ok(c) if c.steering_rad.is_finite() && c.speed_mps.is_finite() => {
                    let cmd = Cmd {
                        steering_rad: c.steering_rad,
                        speed_mps: c.speed_mps,
                        stamp_ns: msg.header.capture_ns,
                    };
                    pacer.input(cmd, Instant::now());
                }
                _ => rejected += 1,
            },
            Some(_) => {}
            None if node.is_finished() => break,
            None => {}
        }
        while let Some(action) = pacer.poll(Instant::now(), now_ns()) {
            match action {
                Action::Send(cmd) => out.send(cmd),
                Action::Stop(cmd) => {
                    stops += 1;
                    tracing::warn!("no command for {} ms: sent a zero-speed stop", p.stale_ms);
                    out.send(cmd);
                }
            }
        }
        if noted.elapsed() >= NOTE_EVERY {
            noted = Instant::now();
            node.set_note(Some(format!(
                "{}; {stops} stale stops, {rejected} rejected",
                out.link.summary()
            )));
        }
    }
    if let Some(cmd) = pacer.closing(now_ns()) {
        tracing::info!("commands ended: sending a zero-speed stop");
        out.send(cmd);
    }
    let summary = out.link.summary();
    out.link.close();
    tracing::info!("{summary}; {stops} stale stops, {rejected} commands rejected (not finite)");
    Ok(())
}

/// The link and what every message shares.
struct Out {
    link: PublisherLink,
    frame_id: String,
    seq: u32,
}

impl Out {
    fn send(&mut self, cmd: Cmd) {
        let msg = AckermannDriveStamped {
            header: Header {
                seq: self.seq,
                stamp_ns: cmd.stamp_ns,
                frame_id: self.frame_id.clone(),
            },
            drive: AckermannDrive {
                steering_angle: cmd.steering_rad,
                speed: cmd.speed_mps,
                ..Default::default()
            },
        };
        self.seq = self.seq.wrapping_add(1);
        self.link.publish(msg.encode());
    }
}
