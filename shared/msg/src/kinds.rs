//! The message types a port can carry, by the names graph files and manifests use.

use std::fmt;
use std::str::FromStr;

/// What a sample's payload is. The numeric value is on the wire (header `kind`), the name is
/// what node manifests and the graph checker use.
#[repr(u16)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MessageKind {
    /// Opaque bytes; an input of this type accepts any output.
    Bytes = 0,
    /// A timer tick (empty payload).
    Tick = 1,
    /// A camera image: [`crate::FrameInfo`] then pixels.
    Frame = 2,
    /// Gaze points in camera pixels: count then [`crate::GazePoint`]s.
    GazePoints = 3,
    /// A human-attention map: [`crate::FrameInfo`] (mono8 or mono32f) then values.
    AttentionMap = 4,
    /// Detected objects: count then [`crate::Detection`]s.
    Detections = 5,
    /// A steering and speed command: [`crate::DriveCommand`].
    DriveCommand = 6,
}

/// Every kind, for help texts and exhaustive tests.
pub const ALL_KINDS: [MessageKind; 7] = [
    MessageKind::Bytes,
    MessageKind::Tick,
    MessageKind::Frame,
    MessageKind::GazePoints,
    MessageKind::AttentionMap,
    MessageKind::Detections,
    MessageKind::DriveCommand,
];

/// A type name that is not one of [`ALL_KINDS`].
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("unknown message type `{0}` (known: bytes, tick, frame, gaze_points, attention_map, detections, drive_command)")]
pub struct UnknownKind(pub String);

impl MessageKind {
    /// The name used in manifests and graph files.
    pub fn name(self) -> &'static str {
        match self {
            MessageKind::Bytes => "bytes",
            MessageKind::Tick => "tick",
            MessageKind::Frame => "frame",
            MessageKind::GazePoints => "gaze_points",
            MessageKind::AttentionMap => "attention_map",
            MessageKind::Detections => "detections",
            MessageKind::DriveCommand => "drive_command",
        }
    }

    /// The kind for a wire value, if known.
    pub fn from_u16(v: u16) -> Option<Self> {
        ALL_KINDS.iter().copied().find(|k| *k as u16 == v)
    }

    /// Whether an input declared as `self` may be wired to an output of type `output`.
    pub fn accepts(self, output: MessageKind) -> bool {
        self == MessageKind::Bytes || self == output
    }
}

impl fmt::Display for MessageKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for MessageKind {
    type Err = UnknownKind;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ALL_KINDS
            .iter()
            .copied()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownKind(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_wire_values_round_trip() {
        for k in ALL_KINDS {
            assert_eq!(k.name().parse::<MessageKind>(), Ok(k));
            assert_eq!(MessageKind::from_u16(k as u16), Some(k));
        }
        assert!("image".parse::<MessageKind>().is_err());
        assert!(MessageKind::Bytes.accepts(MessageKind::Frame));
        assert!(!MessageKind::Frame.accepts(MessageKind::Bytes));
    }
}
