//! Recordings: gazeflow streams in MCAP files that Foxglove opens without plugins, that keep every
//! message's gazeflow header, and that read back to the exact bytes that were sent.
//!
//! One crate for every tool that touches a recording (the logger, `gazeflow sim record`, replay,
//! data-set builders), so the file format has one definition. Frames and attention maps are
//! `foxglove.RawImage`, gaze points and detections `foxglove.ImageAnnotations`, everything else
//! JSON with a JSON Schema; see [`codec`] for how the header rides along and `docs/recording.md`
//! for the layout a Python reader sees.

pub mod codec;
pub mod compressed;
mod fields;
pub mod proto;
pub mod reader;
pub mod scan;
pub mod schema;
pub mod writer;

pub use codec::{CodecError, Sample};
pub use compressed::ImageCodec;
pub use reader::{ReadError, Recorded, Recording, TopicInfo};
pub use writer::{Compression, RecordError, RecordOptions, Recorder, TopicId};
