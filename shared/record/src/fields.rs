//! What the codecs share: the protobuf fields gazeflow keeps its bytes in, and the error of
//! encoding or decoding a stored message (its own module, so the raw and the compressed image
//! codecs need nothing of each other).

use crate::proto;
use gazeflow_msg::{HeaderError, PayloadError};

/// Protobuf field holding the gazeflow header.
pub const HEADER_FIELD: u32 = 1000;
/// Protobuf field holding the gazeflow payload bytes not otherwise in the message.
pub const PAYLOAD_FIELD: u32 = 1001;

/// Why a sample cannot be stored or a stored message cannot be read back.
#[derive(Debug, thiserror::Error)]
pub enum CodecError {
    /// The sample's header is invalid.
    #[error(transparent)]
    Header(#[from] HeaderError),
    /// The payload does not match its kind's layout.
    #[error(transparent)]
    Payload(#[from] PayloadError),
    /// The header names a kind this build does not know.
    #[error("unknown message kind {0}")]
    UnknownKind(u16),
    /// Protobuf bytes are malformed.
    #[error(transparent)]
    Wire(#[from] proto::WireError),
    /// JSON message is malformed.
    #[error("bad JSON message: {0}")]
    Json(#[from] serde_json::Error),
    /// A JSON message's base64 field does not decode.
    #[error("bad JSON message: base64: {0}")]
    Base64(#[from] base64::DecodeError),
    /// A JSON message lacks a field, or it has another type.
    #[error("bad JSON message: `{field}` {what}")]
    JsonField {
        /// The field.
        field: String,
        /// What is wrong with it.
        what: &'static str,
    },
    /// An image's pixels do not fit its geometry.
    #[error(transparent)]
    Frame(#[from] gazeflow_msg::ViewError),
    /// An image cannot be compressed.
    #[error("image codec: {0}")]
    Encode(#[from] gazeflow_imgcodec::EncodeError),
    /// A compressed image does not decode (boxed: the image crate's error is large).
    #[error("image codec: {0}")]
    Decode(#[source] Box<image::ImageError>),
    /// A compressed image does not match its info block.
    #[error("image codec: {0}")]
    Image(String),
    /// A stored message lacks the gazeflow header (not written by gazeflow).
    #[error("message has no gazeflow header")]
    NoHeader,
}
