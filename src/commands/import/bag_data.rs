//! What the importer takes from a run's ROS 1 bag: the driver's commands (the policy's labels)
//! and when the car camera started (the car video's place on the bag clock).

use super::sources::stamp_or;
use anyhow::{bail, Result};
use gazeflow_msg::DriveCommand;
use gazeflow_ros1::bag::{Bag, Connection, Damage};
use gazeflow_ros1::msgs::{AckermannDrive, AckermannDriveStamped, CompressedImage, Header, Image};

/// Where F1TENTH stacks put the command that reaches the motor, most final first (the mux
/// output, then its teleop and navigation inputs, then the usual stand-alone topics).
pub const COMMAND_TOPICS: [&str; 6] = [
    "/vesc/low_level/ackermann_cmd_mux/output",
    "/vesc/high_level/ackermann_cmd_mux/output",
    "/vesc/low_level/ackermann_cmd_mux/input/teleop",
    "/vesc/high_level/ackermann_cmd_mux/input/nav_0",
    "/drive",
    "/nav",
];

/// What was read.
#[derive(Debug, Default)]
pub struct BagFacts {
    /// (bag time ns, command), in time order.
    pub commands: Vec<(u64, DriveCommand)>,
    /// The topic they came from.
    pub command_topic: Option<String>,
    /// Command messages that did not decode.
    pub bad_commands: u64,
    /// The camera topic and its first message's capture time.
    pub camera_start: Option<(String, u64)>,
    /// Chunks that could not be read.
    pub damage: Vec<Damage>,
    /// Topics nothing was taken from: (topic, type).
    pub unused: Vec<(String, String)>,
}

fn is_ackermann(c: &Connection) -> bool {
    c.kind == AckermannDriveStamped::TYPE || c.kind == AckermannDrive::TYPE
}

fn is_image(c: &Connection) -> bool {
    c.kind == Image::TYPE || c.kind == CompressedImage::TYPE
}

fn list(conns: &[Connection]) -> String {
    let all: Vec<String> = conns
        .iter()
        .map(|c| format!("{} ({})", c.topic, c.kind))
        .collect();
    if all.is_empty() {
        "none".into()
    } else {
        all.join(", ")
    }
}

/// The command topic: the one asked for, else the first of [`COMMAND_TOPICS`] present, else the
/// bag's only Ackermann topic; `None` when the bag has no Ackermann topic at all.
pub fn command_topic(bag: &Bag, asked: Option<&str>) -> Result<Option<String>> {
    let conns = bag.connections();
    if let Some(t) = asked {
        return match conns.iter().find(|c| c.topic == t) {
            Some(c) if is_ackermann(c) => Ok(Some(t.to_string())),
            Some(c) => bail!(
                "{}: {t} carries {}, not AckermannDriveStamped or AckermannDrive",
                bag.path().display(),
                c.kind
            ),
            None => bail!(
                "{}: no topic {t} (topics: {})",
                bag.path().display(),
                list(conns)
            ),
        };
    }
    for t in COMMAND_TOPICS {
        if conns.iter().any(|c| c.topic == t && is_ackermann(c)) {
            return Ok(Some(t.to_string()));
        }
    }
    let mut ack: Vec<&str> = conns
        .iter()
        .filter(|c| is_ackermann(c))
        .map(|c| c.topic.as_str())
        .collect();
    ack.dedup();
    match ack.as_slice() {
        [] => Ok(None),
        [one] => Ok(Some(one.to_string())),
        many => bail!(
            "{}: several Ackermann topics ({}): choose one with --command-topic",
            bag.path().display(),
            many.join(", ")
        ),
    }
}

fn decode_command(kind: &str, bytes: &[u8]) -> Option<DriveCommand> {
    let drive = if kind == AckermannDriveStamped::TYPE {
        AckermannDriveStamped::decode(bytes).ok()?.drive
    } else {
        AckermannDrive::decode(bytes).ok()?
    };
    (drive.steering_angle.is_finite() && drive.speed.is_finite()).then_some(DriveCommand {
        steering_rad: drive.steering_angle,
        speed_mps: drive.speed,
    })
}

/// Reads the commands and the camera topic's first stamp in one pass over the bag.
pub fn read(bag: &Bag, asked_command: Option<&str>) -> Result<BagFacts> {
    let command = command_topic(bag, asked_command)?;
    let mut images: Vec<&Connection> = bag.connections().iter().filter(|c| is_image(c)).collect();
    // A colour camera before a depth or infrared one, when a RealSense publishes several.
    images.sort_by_key(|c| {
        (
            !c.topic.contains("color"),
            !c.topic.contains("camera"),
            &c.topic,
        )
    });
    let camera = images.first().map(|c| c.topic.clone());
    let mut facts = BagFacts {
        command_topic: command.clone(),
        ..BagFacts::default()
    };
    facts.damage = bag.read(
        |c| Some(&c.topic) == command.as_ref() || Some(&c.topic) == camera.as_ref(),
        |c, t, bytes| {
            if Some(&c.topic) == command.as_ref() {
                match decode_command(&c.kind, bytes) {
                    Some(cmd) => facts.commands.push((t, cmd)),
                    None => facts.bad_commands += 1,
                }
            } else if facts.camera_start.is_none() {
                let stamp = Header::decode_prefix(bytes).map_or(0, |h| h.stamp_ns);
                facts.camera_start = Some((c.topic.clone(), stamp_or(stamp, t)));
            }
            true
        },
    );
    facts.commands.sort_by_key(|(t, _)| *t);
    for c in bag.connections() {
        let used = Some(&c.topic) == command.as_ref() || Some(&c.topic) == camera.as_ref();
        if !used && !facts.unused.iter().any(|(t, _)| *t == c.topic) {
            facts.unused.push((c.topic.clone(), c.kind.clone()));
        }
    }
    Ok(facts)
}

/// The command in force at `t_ns`: the last one at or before it, if not older than `max_age_ns`.
pub fn command_at(
    commands: &[(u64, DriveCommand)],
    t_ns: u64,
    max_age_ns: u64,
) -> Option<DriveCommand> {
    let i = commands
        .partition_point(|(t, _)| *t <= t_ns)
        .checked_sub(1)?;
    let (t, c) = commands[i];
    (t_ns - t <= max_age_ns).then_some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_in_force_is_the_last_one_not_too_old() {
        let c = |s: f32| DriveCommand {
            steering_rad: s,
            speed_mps: 1.0,
        };
        let cmds = vec![(100, c(0.1)), (200, c(0.2)), (1_000, c(0.3))];
        assert_eq!(command_at(&cmds, 50, 500), None);
        assert_eq!(command_at(&cmds, 100, 500), Some(c(0.1)));
        assert_eq!(command_at(&cmds, 699, 500), Some(c(0.2)));
        assert_eq!(command_at(&cmds, 701, 500), None);
        assert_eq!(command_at(&cmds, 5_000, 10_000), Some(c(0.3)));
    }
}
