//! Writing recordings: chunked, indexed MCAP with a summary, one channel per gazeflow output.

use crate::codec::{self, CodecError};
use crate::schema::{self, KIND_KEY, SOURCE_KEY};
use crate::ImageCodec;
use gazeflow_msg::{Header, MessageKind, HEADER_LEN};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Chunk compression, as the user picks it for speed or size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compression {
    /// zstd (the default): smaller files, more CPU.
    Zstd,
    /// lz4: faster, larger.
    Lz4,
    /// Stored as is.
    None,
}

impl std::str::FromStr for Compression {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "zstd" => Ok(Self::Zstd),
            "lz4" => Ok(Self::Lz4),
            "none" => Ok(Self::None),
            other => Err(format!(
                "compression must be zstd, lz4 or none, not `{other}`"
            )),
        }
    }
}

/// How a recording is written.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Target uncompressed chunk size; a crash loses at most the chunk being written.
    pub chunk_bytes: u64,
    /// Compression level (0 = the library's default).
    pub level: u32,
    /// zstd worker threads (0 = compress on the writing thread).
    pub threads: u32,
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            compression: Compression::Zstd,
            chunk_bytes: 8 << 20,
            level: 1,
            threads: 0,
        }
    }
}

/// Why writing a recording failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created or written (disk full, permissions).
    #[error("cannot write recording {path}")]
    Io {
        /// The recording.
        path: PathBuf,
        /// The OS error.
        #[source]
        error: std::io::Error,
    },
    /// The MCAP library refused (usually an I/O error underneath).
    #[error("cannot write recording {path}")]
    Mcap {
        /// The recording.
        path: PathBuf,
        /// What the library said.
        #[source]
        error: mcap::McapError,
    },
    /// The sample cannot be encoded.
    #[error("topic {topic}: the sample cannot be recorded")]
    Codec {
        /// The topic.
        topic: String,
        /// Why.
        #[source]
        error: CodecError,
    },
    /// The sample's kind is not the topic's kind.
    #[error("topic {topic} records {expected} messages, got {got}")]
    KindMismatch {
        /// The topic.
        topic: String,
        /// The topic's kind.
        expected: &'static str,
        /// The sample's kind number.
        got: u16,
    },
}

/// Handle of a topic added with [`Recorder::add_topic`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicId(usize);

struct Topic {
    name: String,
    kind: MessageKind,
    codec: ImageCodec,
    channel: u16,
    sequence: u32,
}

/// An MCAP file being written.
pub struct Recorder {
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    topics: Vec<Topic>,
    schemas: HashMap<&'static str, u16>,
    scratch: Vec<u8>,
    bytes_in: u64,
}

impl Recorder {
    /// Creates (or truncates) the file at `path`.
    pub fn create(path: &Path, options: &RecordOptions) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|error| RecordError::Io {
            path: path.to_owned(),
            error,
        })?;
        let compression = match options.compression {
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::None => None,
        };
        let writer = mcap::WriteOptions::new()
            .profile("")
            .library(concat!("gazeflow ", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .compression_level(options.level)
            .compression_threads(options.threads)
            .chunk_size(Some(options.chunk_bytes))
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(|error| RecordError::Mcap {
                path: path.to_owned(),
                error,
            })?;
        Ok(Self {
            writer,
            path: path.to_owned(),
            topics: Vec::new(),
            schemas: HashMap::new(),
            scratch: Vec::new(),
            bytes_in: 0,
        })
    }

    /// Where the recording is written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Sample bytes (headers and payloads) accepted so far.
    pub fn bytes_in(&self) -> u64 {
        self.bytes_in
    }

    fn mcap_err(&self, error: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.path.clone(),
            error,
        }
    }

    /// Adds a channel named `topic` (by convention `node/output`) for messages of `kind`.
    pub fn add_topic(&mut self, topic: &str, kind: MessageKind) -> Result<TopicId, RecordError> {
        self.add_topic_as(topic, kind, ImageCodec::Raw)
    }

    /// [`Recorder::add_topic`] with images stored by `codec` (`foxglove.CompressedImage`).
    /// Images a codec cannot hold (16-bit, float) are stored raw on the same channel.
    pub fn add_topic_as(
        &mut self,
        topic: &str,
        kind: MessageKind,
        codec: ImageCodec,
    ) -> Result<TopicId, RecordError> {
        let spec = schema::for_kind_as(kind, codec);
        let schema_id = match self.schemas.get(spec.name) {
            Some(&id) => id,
            None => {
                let id = self
                    .writer
                    .add_schema(spec.name, spec.encoding, spec.data)
                    .map_err(|e| self.mcap_err(e))?;
                self.schemas.insert(spec.name, id);
                id
            }
        };
        let metadata = BTreeMap::from([
            (KIND_KEY.to_string(), kind.name().to_string()),
            (SOURCE_KEY.to_string(), topic.to_string()),
        ]);
        let channel = self
            .writer
            .add_channel(schema_id, topic, spec.message_encoding, &metadata)
            .map_err(|e| self.mcap_err(e))?;
        self.topics.push(Topic {
            name: topic.to_string(),
            kind,
            codec,
            channel,
            sequence: 0,
        });
        Ok(TopicId(self.topics.len() - 1))
    }

    /// Writes a whole sample (header then payload, as it travels) received at `log_time_ns`.
    pub fn write_sample(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        sample: &[u8],
    ) -> Result<(), RecordError> {
        let header = Header::read_from(sample).map_err(|e| self.codec_err(topic, e.into()))?;
        let end = HEADER_LEN + header.payload_len as usize;
        self.write(topic, log_time_ns, &header, &sample[HEADER_LEN..end])
    }

    fn codec_err(&self, topic: TopicId, error: CodecError) -> RecordError {
        RecordError::Codec {
            topic: self.topics[topic.0].name.clone(),
            error,
        }
    }

    /// Writes one message given its header and payload.
    pub fn write(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        header: &Header,
        payload: &[u8],
    ) -> Result<(), RecordError> {
        let t = &self.topics[topic.0];
        if header.kind != t.kind as u16 {
            return Err(RecordError::KindMismatch {
                topic: t.name.clone(),
                expected: t.kind.name(),
                got: header.kind,
            });
        }
        let image_codec = t.codec;
        let mut scratch = std::mem::take(&mut self.scratch);
        let encoded = codec::encode_as(header, payload, image_codec, &mut scratch);
        if let Err(e) = encoded {
            self.scratch = scratch;
            return Err(self.codec_err(topic, e));
        }
        let t = &mut self.topics[topic.0];
        let msg = mcap::records::MessageHeader {
            channel_id: t.channel,
            sequence: t.sequence,
            log_time: log_time_ns,
            publish_time: header.publish_ns,
        };
        t.sequence = t.sequence.wrapping_add(1);
        let written = self.writer.write_to_known_channel(&msg, &scratch);
        self.scratch = scratch;
        written.map_err(|e| self.mcap_err(e))?;
        self.bytes_in += (HEADER_LEN + payload.len()) as u64;
        Ok(())
    }

    /// Writes a named metadata record (run facts, drop counts), readable with `mcap info`.
    pub fn metadata(
        &mut self,
        name: &str,
        values: BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        let m = mcap::records::Metadata {
            name: name.to_string(),
            metadata: values,
        };
        self.writer.write_metadata(&m).map_err(|e| self.mcap_err(e))
    }

    /// Ends the current chunk and flushes, so everything written so far survives a crash.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.writer.flush().map_err(|e| self.mcap_err(e))
    }

    /// Writes the summary and closes the file.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.writer.finish().map_err(|e| self.mcap_err(e))?;
        Ok(())
    }
}
