//! Replay: recorded streams sent again through a node's outputs, byte for byte with their
//! recorded lineage, paced by their recorded log times (scaled) or as fast as readers accept.
//!
//! One loop for the camera source's `mcap` backend and for `gazeflow replay`, which stands a
//! replaying process in for any recorded node. It lives above both the SDK and the recording
//! crate so neither has to know the other.

use gazeflow_node::{Lineage, Node, NodeError, Output};
use gazeflow_record::{ReadError, Recording};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// How to pace and when to stop.
#[derive(Debug, Clone, Default)]
pub struct ReplayOptions {
    /// Playback speed: 1.0 = as recorded, 2.0 = twice as fast; 0 = as fast as readers accept.
    pub speed: f64,
    /// Stop after this many messages of this topic (a camera source's `frames` param).
    pub limit: Option<(String, u64)>,
}

/// What went out.
#[derive(Debug, Clone, Default)]
pub struct ReplayStats {
    /// Messages sent per topic.
    pub sent: BTreeMap<String, u64>,
    /// Whether the replay ended early (stop requested or limit reached).
    pub stopped_early: bool,
}

impl ReplayStats {
    /// All messages sent.
    pub fn total(&self) -> u64 {
        self.sent.values().sum()
    }
}

/// Why a recording cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The recording cannot be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A stream to replay is not in the recording.
    #[error("{path} has no topic {topic}")]
    NoTopic {
        /// The recording.
        path: String,
        /// The topic asked for.
        topic: String,
    },
    /// A topic's messages are not of the kind its output sends.
    #[error("topic {topic} holds {recorded} messages, output `{output}` sends {sends}")]
    Kind {
        /// The topic.
        topic: String,
        /// What it holds.
        recorded: String,
        /// The output.
        output: String,
        /// What the output sends.
        sends: String,
    },
    /// The node could not take an output or send.
    #[error(transparent)]
    Node(#[from] NodeError),
}

/// Takes the node's output for each `(topic, output)` pair, checking that the recorded kind is
/// the kind the output sends.
pub fn take_outputs(
    node: &mut Node,
    rec: &Recording,
    streams: &[(String, String)],
) -> Result<Vec<(String, Output)>, ReplayError> {
    let recorded = rec.topics()?;
    let mut outputs = Vec::new();
    for (topic, name) in streams {
        let info =
            recorded
                .iter()
                .find(|t| &t.name == topic)
                .ok_or_else(|| ReplayError::NoTopic {
                    path: rec.path().display().to_string(),
                    topic: topic.clone(),
                })?;
        let out = node.take_output(name)?;
        if info.kind != Some(out.kind()) {
            return Err(ReplayError::Kind {
                topic: topic.clone(),
                recorded: info.kind.map_or("foreign", |k| k.name()).to_string(),
                output: name.clone(),
                sends: out.kind().name().to_string(),
            });
        }
        outputs.push((topic.clone(), out));
    }
    Ok(outputs)
}

/// Sends every recorded message of the outputs' topics, in file order.
pub fn replay(
    node: &mut Node,
    rec: &Recording,
    mut outputs: Vec<(String, Output)>,
    opts: &ReplayOptions,
) -> Result<ReplayStats, ReplayError> {
    let wanted: Vec<String> = outputs.iter().map(|(t, _)| t.clone()).collect();
    let samples = rec.samples(move |t| wanted.iter().any(|w| w == t))?;
    let start = Instant::now();
    let mut first_log: Option<u64> = None;
    let mut stats = ReplayStats::default();
    for item in samples {
        let item = item?;
        if opts.speed > 0.0 {
            let t0 = *first_log.get_or_insert(item.log_time_ns);
            let offset = item.log_time_ns.saturating_sub(t0) as f64 / opts.speed;
            let due = start + Duration::from_nanos(offset as u64);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        if node.should_stop() {
            stats.stopped_early = true;
            break;
        }
        let Some((topic, out)) = outputs.iter_mut().find(|(t, _)| *t == item.topic) else {
            continue;
        };
        let sent = stats.sent.entry(topic.clone()).or_default();
        if let Some((limited, n)) = &opts.limit {
            if limited == topic && *sent >= *n {
                stats.stopped_early = true;
                break;
            }
        }
        let h = item.sample.header;
        let lineage = Lineage {
            capture_ns: h.capture_ns,
            source_sequence: h.source_sequence,
        };
        out.send(&item.sample.payload, lineage)?;
        *sent += 1;
    }
    Ok(stats)
}
