//! Message types and the wire header that every gazeflow node shares.
//!
//! This crate depends on no other workspace crate and on no transport: it only says how bytes in
//! a sample are laid out. Every sample is `[Header (64 bytes)][payload]`; see [`header`] for the
//! compatibility rule and `docs/wire.md` for the full contract.

pub mod header;
pub mod kinds;
pub mod payload;
pub mod time;
pub mod validate;
pub mod view;

pub use header::{Header, HeaderError, HEADER_LEN, WIRE_VERSION};
pub use kinds::{MessageKind, UnknownKind};
pub use payload::{
    Detection, DriveCommand, FrameInfo, GazePoint, PayloadError, PixelEncoding, FRAME_INFO_LEN,
};
pub use validate::{check_sample, Malformed};
pub use view::{ImageView, ViewError};
