//! What a recording holds, read once from end to end: per topic its counts, rate, bytes and
//! the latencies its gazeflow headers carry, the metadata records and the logger's drop
//! counts. `gazeflow mcap info` prints it and `gazeflow bench graph` scores a run by it, so both
//! read a file the same way, also one cut off by a crash (up to its last complete chunk).

use crate::codec::header_only;
use crate::schema::KIND_KEY;
use crate::{ReadError, Recording};
use gazeflow_msg::kinds::ALL_KINDS;
use gazeflow_msg::MessageKind;
use std::collections::BTreeMap;
use std::path::Path;

/// One topic's counts and latencies in a recording.
#[derive(Default)]
pub struct TopicStats {
    /// The channel's schema name.
    pub schema: String,
    /// The gazeflow kind its channel names, if any.
    pub kind: Option<MessageKind>,
    /// Messages.
    pub count: u64,
    /// Payload bytes.
    pub bytes: u64,
    /// Log time of the first message.
    pub first_ns: u64,
    /// Log time of the last message.
    pub last_ns: u64,
    /// log time − publish time: the last edge, into the recorder (µs).
    pub edge_us: Vec<f64>,
    /// publish time − capture time of the source frame: the pipeline up to this message (ms).
    pub pipeline_ms: Vec<f64>,
    /// Messages whose gazeflow header does not read.
    pub bad_headers: u64,
}

fn kind_of(channel: &mcap::Channel<'_>) -> Option<MessageKind> {
    let name = channel.metadata.get(KIND_KEY)?;
    ALL_KINDS.iter().copied().find(|k| k.name() == name)
}

/// The `q` quantile of `v` (sorted in place), NaN when empty.
pub fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Every metadata record of an MCAP file's bytes, also of one cut off before its end.
pub fn metadata_records(bytes: &[u8]) -> Vec<(String, BTreeMap<String, String>)> {
    let reader = mcap::read::LinearReader::new_with_options(
        bytes,
        mcap::read::Options::IgnoreEndMagic.into(),
    );
    let Ok(reader) = reader else {
        return Vec::new();
    };
    reader
        .map_while(Result::ok)
        .filter_map(|r| match r {
            mcap::records::Record::Metadata(m) => Some((m.name, m.metadata)),
            _ => None,
        })
        .collect()
}

impl TopicStats {
    /// Counts one message of the topic.
    fn add(&mut self, m: &mcap::Message<'_>) {
        if self.count == 0 {
            self.schema = m
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default();
            self.kind = kind_of(&m.channel);
            self.first_ns = m.log_time;
        }
        self.count += 1;
        self.bytes += m.data.len() as u64;
        self.last_ns = self.last_ns.max(m.log_time);
        if let Some(kind) = self.kind {
            match header_only(kind, &m.data) {
                Ok(h) => {
                    self.edge_us
                        .push(m.log_time.saturating_sub(h.publish_ns) as f64 / 1e3);
                    self.pipeline_ms
                        .push(h.publish_ns.saturating_sub(h.capture_ns) as f64 / 1e6);
                }
                Err(_) => self.bad_headers += 1,
            }
        }
    }

    /// Mean message rate over the topic's span.
    pub fn hz(&self) -> f64 {
        let span = self.last_ns.saturating_sub(self.first_ns) as f64 / 1e9;
        if span > 0.0 {
            (self.count - 1) as f64 / span
        } else {
            0.0
        }
    }
}

/// What `mcap info` found in a file.
pub struct Info {
    /// File size.
    pub size: u64,
    /// From the first message's log time to the last's.
    pub duration_s: f64,
    /// Whether the writer finished (a summary section).
    pub has_summary: bool,
    /// Per topic.
    pub topics: BTreeMap<String, TopicStats>,
    /// Why reading stopped before the end (a file cut off by a crash).
    pub stopped: Option<String>,
    /// Metadata records, by name.
    pub meta: Vec<(String, BTreeMap<String, String>)>,
    /// The logger's drop counts, `TOPIC.queue_dropped` and `TOPIC.transport_lost`.
    pub drops: BTreeMap<String, String>,
}

/// Reads every message of `file` (up to the last complete chunk of a cut-off one).
pub fn scan(file: &Path) -> Result<Info, ReadError> {
    let rec = Recording::open(file)?;
    let has_summary = rec.summary().ok().flatten().is_some();
    let mut topics: BTreeMap<String, TopicStats> = BTreeMap::new();
    let mut stopped = None;
    for m in rec.stream()? {
        match m {
            Ok(m) => topics.entry(m.channel.topic.clone()).or_default().add(&m),
            Err(e) => {
                stopped = Some(e.to_string());
                break;
            }
        }
    }
    let meta = metadata_records(rec.bytes());
    let drops = meta
        .iter()
        .filter(|(name, _)| name == "gazeflow.logger")
        .flat_map(|(_, m)| m.clone())
        .collect();
    let start = topics.values().map(|t| t.first_ns).min().unwrap_or(0);
    let end = topics.values().map(|t| t.last_ns).max().unwrap_or(0);
    Ok(Info {
        size: std::fs::metadata(file).map(|m| m.len()).unwrap_or(0),
        duration_s: end.saturating_sub(start) as f64 / 1e9,
        has_summary,
        topics,
        stopped,
        meta,
        drops,
    })
}
