//! Which MCAP schema each gazeflow message kind is stored under, so Foxglove shows every stream
//! without plugins.

use gazeflow_msg::MessageKind;

/// `foxglove.RawImage` (camera frames, attention maps).
pub const RAW_IMAGE: &str = "foxglove.RawImage";
/// `foxglove.CompressedImage` (frames and maps when a codec is chosen).
pub const COMPRESSED_IMAGE: &str = "foxglove.CompressedImage";
/// `foxglove.ImageAnnotations` (gaze points, detections).
pub const IMAGE_ANNOTATIONS: &str = "foxglove.ImageAnnotations";
/// JSON: drive commands.
pub const DRIVE_COMMAND: &str = "gazeflow.DriveCommand";
/// JSON: timer ticks.
pub const TICK: &str = "gazeflow.Tick";
/// JSON: opaque bytes (base64).
pub const BYTES: &str = "gazeflow.Bytes";

/// Channel metadata key naming the gazeflow message kind of a channel.
pub const KIND_KEY: &str = "gazeflow.kind";
/// Channel metadata key naming the gazeflow output (`node/output`) a channel records.
pub const SOURCE_KEY: &str = "gazeflow.source";

/// A schema record's contents.
#[derive(Debug, Clone, Copy)]
pub struct SchemaSpec {
    /// Schema name, e.g. `foxglove.RawImage`.
    pub name: &'static str,
    /// `protobuf` or `jsonschema`.
    pub encoding: &'static str,
    /// The FileDescriptorSet or the JSON Schema text.
    pub data: &'static [u8],
    /// The channel's message encoding: `protobuf` or `json`.
    pub message_encoding: &'static str,
}

const RAW_IMAGE_FDS: &[u8] = include_bytes!("../schemas/RawImage.bin");
const COMPRESSED_IMAGE_FDS: &[u8] = include_bytes!("../schemas/CompressedImage.bin");
const IMAGE_ANNOTATIONS_FDS: &[u8] = include_bytes!("../schemas/ImageAnnotations.bin");

const HEADER_PROPERTY: &str = r#""gazeflow_header": {"type": "string", "contentEncoding": "base64", "description": "the message's 64-byte gazeflow header (lineage, capture and publish time), see docs/wire.md"}"#;

const TIMESTAMP_PROPERTY: &str = r#""timestamp": {"type": "object", "description": "capture time of the source frame", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}}}"#;

fn json_schema(title: &str, extra: &str) -> String {
    format!(
        r#"{{"title": "{title}", "type": "object", "properties": {{{TIMESTAMP_PROPERTY}, {extra}{HEADER_PROPERTY}}}}}"#
    )
}

/// The schema a message kind is stored under when images use `codec`.
pub fn for_kind_as(kind: MessageKind, codec: crate::ImageCodec) -> SchemaSpec {
    let image = matches!(kind, MessageKind::Frame | MessageKind::AttentionMap);
    if image && codec != crate::ImageCodec::Raw {
        return SchemaSpec {
            name: COMPRESSED_IMAGE,
            encoding: "protobuf",
            data: COMPRESSED_IMAGE_FDS,
            message_encoding: "protobuf",
        };
    }
    for_kind(kind)
}

/// The schema a message kind is stored under.
pub fn for_kind(kind: MessageKind) -> SchemaSpec {
    use std::sync::OnceLock;
    static DRIVE: OnceLock<String> = OnceLock::new();
    static TICKS: OnceLock<String> = OnceLock::new();
    static RAW: OnceLock<String> = OnceLock::new();
    let json = |name: &'static str, text: &'static str| SchemaSpec {
        name,
        encoding: "jsonschema",
        data: text.as_bytes(),
        message_encoding: "json",
    };
    match kind {
        MessageKind::Frame | MessageKind::AttentionMap => SchemaSpec {
            name: RAW_IMAGE,
            encoding: "protobuf",
            data: RAW_IMAGE_FDS,
            message_encoding: "protobuf",
        },
        MessageKind::GazePoints | MessageKind::Detections => SchemaSpec {
            name: IMAGE_ANNOTATIONS,
            encoding: "protobuf",
            data: IMAGE_ANNOTATIONS_FDS,
            message_encoding: "protobuf",
        },
        MessageKind::DriveCommand => json(
            DRIVE_COMMAND,
            DRIVE.get_or_init(|| {
                json_schema(
                    DRIVE_COMMAND,
                    r#""steering_rad": {"type": "number", "description": "front-wheel angle, positive = left"}, "speed_mps": {"type": "number"}, "#,
                )
            }),
        ),
        MessageKind::Tick => json(TICK, TICKS.get_or_init(|| json_schema(TICK, ""))),
        MessageKind::Bytes => json(
            BYTES,
            RAW.get_or_init(|| {
                json_schema(
                    BYTES,
                    r#""payload": {"type": "string", "contentEncoding": "base64"}, "#,
                )
            }),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gazeflow_msg::kinds::ALL_KINDS;

    #[test]
    fn json_schemas_are_valid_json() {
        for kind in ALL_KINDS {
            let s = for_kind(kind);
            if s.encoding == "jsonschema" {
                let v: serde_json::Value = serde_json::from_slice(s.data).expect("valid JSON");
                assert!(v["properties"]["gazeflow_header"].is_object(), "{kind:?}");
            }
        }
    }

    #[test]
    fn descriptor_sets_name_their_message() {
        for (spec, name) in [
            (for_kind(MessageKind::Frame), &b"RawImage"[..]),
            (for_kind(MessageKind::GazePoints), &b"ImageAnnotations"[..]),
        ] {
            assert!(spec.data.windows(name.len()).any(|w| w == name));
        }
    }
}
