//! Reading recordings back: which topics a file holds, and its samples in file order.

use crate::codec::{self, CodecError, Sample};
use crate::schema::KIND_KEY;
use gazeflow_msg::{kinds::ALL_KINDS, MessageKind};
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

/// Why a recording cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file cannot be opened or mapped.
    #[error("cannot read recording {path}")]
    Io {
        /// The recording.
        path: PathBuf,
        /// The OS error.
        #[source]
        error: std::io::Error,
    },
    /// The file is not valid MCAP (or is cut off: see `gazeflow mcap recover`).
    #[error("{path} is not a readable MCAP file")]
    Mcap {
        /// The recording.
        path: PathBuf,
        /// What the library said.
        #[source]
        error: mcap::McapError,
    },
    /// A message on a gazeflow channel cannot be decoded.
    #[error("{path}: topic {topic}, message {sequence}")]
    Codec {
        /// The recording.
        path: PathBuf,
        /// Its topic.
        topic: String,
        /// Its MCAP sequence number.
        sequence: u32,
        /// Why.
        #[source]
        error: CodecError,
    },
}

/// A channel of a recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// Topic name (`node/output`).
    pub name: String,
    /// The gazeflow message kind, if the channel was written by gazeflow.
    pub kind: Option<MessageKind>,
    /// Schema name.
    pub schema: String,
    /// Messages on it, from the summary (None when the file has no summary).
    pub messages: Option<u64>,
}

/// A sample read back with where and when it was recorded.
#[derive(Debug, Clone)]
pub struct Recorded {
    /// Topic name.
    pub topic: String,
    /// When the recorder received it (ns).
    pub log_time_ns: u64,
    /// The exact sample.
    pub sample: Sample,
}

/// A recording opened for reading, memory-mapped so files larger than RAM read fine.
pub struct Recording {
    map: memmap2::Mmap,
    path: PathBuf,
}

fn kind_of(channel: &mcap::Channel<'_>) -> Option<MessageKind> {
    let name = channel.metadata.get(KIND_KEY)?;
    ALL_KINDS.iter().copied().find(|k| k.name() == name)
}

impl Recording {
    /// Opens and maps the file.
    pub fn open(path: &Path) -> Result<Self, ReadError> {
        let io = |error| ReadError::Io {
            path: path.to_owned(),
            error,
        };
        let file = File::open(path).map_err(io)?;
        // SAFETY: the map is read-only; a recording being appended to by another process only
        // grows, and the reader never trusts lengths without bounds checks (mcap validates).
        let map = unsafe { memmap2::Mmap::map(&file) }.map_err(io)?;
        if !map.starts_with(mcap::MAGIC) {
            return Err(ReadError::Io {
                path: path.to_owned(),
                error: std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    "not an MCAP file (it does not start with the MCAP magic bytes)",
                ),
            });
        }
        Ok(Self {
            map,
            path: path.to_owned(),
        })
    }

    /// The raw file bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.map
    }

    /// Where the file is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn mcap_err(&self, error: mcap::McapError) -> ReadError {
        ReadError::Mcap {
            path: self.path.clone(),
            error,
        }
    }

    /// Every message in file order. A file cut off by a crash reads up to its last complete
    /// chunk and then yields one error.
    pub fn stream(&self) -> Result<mcap::MessageStream<'_>, ReadError> {
        mcap::MessageStream::new_with_options(&self.map, mcap::read::Options::IgnoreEndMagic.into())
            .map_err(|e| self.mcap_err(e))
    }

    /// The summary section, if the file was finished properly.
    pub fn summary(&self) -> Result<Option<mcap::Summary>, ReadError> {
        mcap::Summary::read(&self.map).map_err(|e| self.mcap_err(e))
    }

    /// The topics, with message counts from the summary (or found by a scan if there is none).
    pub fn topics(&self) -> Result<Vec<TopicInfo>, ReadError> {
        let mut topics = BTreeMap::new();
        if let Some(summary) = self.summary()? {
            let counts = summary.stats.as_ref().map(|s| &s.channel_message_counts);
            for (id, ch) in &summary.channels {
                let info = TopicInfo {
                    name: ch.topic.clone(),
                    kind: kind_of(ch),
                    schema: ch
                        .schema
                        .as_ref()
                        .map(|s| s.name.clone())
                        .unwrap_or_default(),
                    messages: counts.map(|c| c.get(id).copied().unwrap_or(0)),
                };
                topics.insert(ch.topic.clone(), info);
            }
        } else {
            for m in self.stream()? {
                let m = m.map_err(|e| self.mcap_err(e))?;
                let entry = topics
                    .entry(m.channel.topic.clone())
                    .or_insert_with(|| TopicInfo {
                        name: m.channel.topic.clone(),
                        kind: kind_of(&m.channel),
                        schema: m
                            .channel
                            .schema
                            .as_ref()
                            .map(|s| s.name.clone())
                            .unwrap_or_default(),
                        messages: Some(0),
                    });
                entry.messages = entry.messages.map(|n| n + 1);
            }
        }
        Ok(topics.into_values().collect())
    }

    /// Samples of the topics `wanted` accepts, in file order (time order for our recorder),
    /// decoded back to exactly what was sent. Channels not written by gazeflow are skipped.
    pub fn samples<'a>(
        &'a self,
        wanted: impl Fn(&str) -> bool + 'a,
    ) -> Result<impl Iterator<Item = Result<Recorded, ReadError>> + 'a, ReadError> {
        let stream = self.stream()?;
        Ok(stream.filter_map(move |m| {
            let m = match m {
                Ok(m) => m,
                Err(e) => return Some(Err(self.mcap_err(e))),
            };
            if !wanted(&m.channel.topic) {
                return None;
            }
            let kind = kind_of(&m.channel)?;
            Some(
                codec::decode(kind, &m.data)
                    .map(|sample| Recorded {
                        topic: m.channel.topic.clone(),
                        log_time_ns: m.log_time,
                        sample,
                    })
                    .map_err(|error| ReadError::Codec {
                        path: self.path.clone(),
                        topic: m.channel.topic.clone(),
                        sequence: m.sequence,
                        error,
                    }),
            )
        }))
    }
}
