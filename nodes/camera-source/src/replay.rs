//! The `mcap` backend: replays a recording made by the logger or `gazeflow sim record`, byte for
//! byte, with the recorded lineage, each stream to the output of the same name.

use crate::Params;
use anyhow::{bail, Result};
use gazeflow_node::Node;
use gazeflow_record::Recording;
use gazeflow_replay::{replay, take_outputs, ReplayOptions};
use std::path::Path;

/// Output names the camera source can replay into.
const OUTPUTS: [&str; 6] = ["frame", "scene", "gaze", "gaze_truth", "labels", "expert"];

/// The node whose topics to replay: the `topic_prefix` param, else the only recorded node with a
/// `frame` topic.
fn prefix(rec: &Recording, p: &Params) -> Result<String> {
    if !p.topic_prefix.is_empty() {
        return Ok(p.topic_prefix.trim_end_matches('/').to_string());
    }
    let topics = rec.topics()?;
    let candidates: Vec<&str> = topics
        .iter()
        .filter(|t| t.kind == Some(gazeflow_node::msg::MessageKind::Frame))
        .filter_map(|t| t.name.strip_suffix("/frame"))
        .collect();
    match candidates[..] {
        [one] => Ok(one.to_string()),
        [] => bail!(
            "{} has no `NODE/frame` topic to replay; set `topic_prefix`",
            p.path
        ),
        _ => bail!(
            "{} has several camera topics ({}); set `topic_prefix` to one",
            p.path,
            candidates.join(", ")
        ),
    }
}

/// Publishes the recording once, paced by its log times (or as fast as readers accept).
pub fn run(node: &mut Node, p: &Params, realtime: bool) -> Result<()> {
    if p.path.is_empty() {
        bail!("backend `mcap` needs the `path` param: a recording (.mcap)");
    }
    let rec = Recording::open(Path::new(&p.path))?;
    let prefix = prefix(&rec, p)?;
    let recorded = rec.topics()?;
    let streams: Vec<(String, String)> = OUTPUTS
        .iter()
        .map(|name| (format!("{prefix}/{name}"), name.to_string()))
        .filter(|(topic, _)| recorded.iter().any(|t| &t.name == topic))
        .collect();
    let frame_topic = format!("{prefix}/frame");
    if !streams.iter().any(|(t, _)| *t == frame_topic) {
        bail!("{} has no topic {frame_topic}", p.path);
    }
    let outputs = take_outputs(node, &rec, &streams)?;
    let opts = ReplayOptions {
        speed: if realtime { 1.0 } else { 0.0 },
        limit: (p.frames > 0).then(|| (frame_topic.clone(), p.frames)),
    };
    let stats = replay(node, &rec, outputs, &opts)?;
    tracing::info!(
        "replayed {} frames ({} messages on {} topics of {prefix}) from {}",
        stats.sent.get(&frame_topic).copied().unwrap_or(0),
        stats.total(),
        streams.len(),
        p.path
    );
    Ok(())
}
