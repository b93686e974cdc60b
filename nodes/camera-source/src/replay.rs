//! The `mcap` backend: replays a recording made by the logger or `gazeflow sim record`, byte for
//! byte, with the recorded lineage, each stream to the output of the same name.

use crate::pacing::Pacer;
use crate::Params;
use anyhow::{bail, Context, Result};
use gazeflow_node::{Lineage, Node, Output};
use gazeflow_record::Recording;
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
    let mut outputs: Vec<(String, Output)> = Vec::new();
    for name in OUTPUTS {
        let topic = format!("{prefix}/{name}");
        let Some(info) = recorded.iter().find(|t| t.name == topic) else {
            continue;
        };
        let out = node.take_output(name)?;
        if info.kind != Some(out.kind()) {
            bail!(
                "topic {topic} holds {} messages, output `{name}` sends {}",
                info.kind.map_or("foreign", |k| k.name()),
                out.kind().name()
            );
        }
        outputs.push((topic, out));
    }
    if !outputs.iter().any(|(t, _)| t.ends_with("/frame")) {
        bail!("{} has no topic {prefix}/frame", p.path);
    }
    let pacer = Pacer::new(realtime);
    let mut first_log: Option<u64> = None;
    let (mut frames, mut messages) = (0u64, 0u64);
    let wanted: Vec<String> = outputs.iter().map(|(t, _)| t.clone()).collect();
    let samples = rec.samples(move |t| wanted.iter().any(|name| name == t))?;
    for item in samples {
        let item = item.with_context(|| format!("replaying {}", p.path))?;
        let t0 = *first_log.get_or_insert(item.log_time_ns);
        pacer.wait_until(item.log_time_ns.saturating_sub(t0));
        if node.should_stop() {
            break;
        }
        let Some((topic, out)) = outputs.iter_mut().find(|(name, _)| *name == item.topic) else {
            continue;
        };
        let is_frame = topic.ends_with("/frame");
        if is_frame && p.frames > 0 && frames >= p.frames {
            break;
        }
        let h = item.sample.header;
        let lineage = Lineage {
            capture_ns: h.capture_ns,
            source_sequence: h.source_sequence,
        };
        out.send(&item.sample.payload, lineage)?;
        messages += 1;
        frames += u64::from(is_frame);
    }
    eprintln!(
        "camera-source: replayed {frames} frames ({messages} messages on {} topics of {prefix}) from {}",
        outputs.len(),
        p.path
    );
    Ok(())
}
