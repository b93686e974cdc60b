//! `gazeflow mcap info` and `gazeflow mcap recover`: look into a recording, and rescue one whose
//! writer was killed.

use anyhow::{bail, Context, Result};
use gazeflow_msg::kinds::ALL_KINDS;
use gazeflow_msg::MessageKind;
use gazeflow_record::codec::header_only;
use gazeflow_record::schema::KIND_KEY;
use gazeflow_record::Recording;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

#[derive(Default)]
struct TopicStats {
    schema: String,
    kind: Option<MessageKind>,
    count: u64,
    bytes: u64,
    first_ns: u64,
    last_ns: u64,
    /// log time − publish time: the last edge, into the recorder (µs).
    edge_us: Vec<f64>,
    /// publish time − capture time of the source frame: the pipeline up to this message (ms).
    pipeline_ms: Vec<f64>,
    bad_headers: u64,
}

fn kind_of(channel: &mcap::Channel<'_>) -> Option<MessageKind> {
    let name = channel.metadata.get(KIND_KEY)?;
    ALL_KINDS.iter().copied().find(|k| k.name() == name)
}

fn pct(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn metadata_records(bytes: &[u8]) -> Vec<(String, BTreeMap<String, String>)> {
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

/// `gazeflow mcap info FILE [--json]`.
pub fn info(file: &Path, json: bool) -> Result<i32> {
    let rec = Recording::open(file)?;
    let has_summary = rec.summary().ok().flatten().is_some();
    let mut topics: BTreeMap<String, TopicStats> = BTreeMap::new();
    let mut stopped = None;
    for m in rec.stream()? {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                stopped = Some(e.to_string());
                break;
            }
        };
        let t = topics.entry(m.channel.topic.clone()).or_default();
        if t.count == 0 {
            t.schema = m
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default();
            t.kind = kind_of(&m.channel);
            t.first_ns = m.log_time;
        }
        t.count += 1;
        t.bytes += m.data.len() as u64;
        t.last_ns = t.last_ns.max(m.log_time);
        if let Some(kind) = t.kind {
            match header_only(kind, &m.data) {
                Ok(h) => {
                    t.edge_us
                        .push(m.log_time.saturating_sub(h.publish_ns) as f64 / 1e3);
                    t.pipeline_ms
                        .push(h.publish_ns.saturating_sub(h.capture_ns) as f64 / 1e6);
                }
                Err(_) => t.bad_headers += 1,
            }
        }
    }
    let meta = metadata_records(rec.bytes());
    let drops: BTreeMap<String, String> = meta
        .iter()
        .filter(|(name, _)| name == "gazeflow.logger")
        .flat_map(|(_, m)| m.clone())
        .collect();
    let start = topics.values().map(|t| t.first_ns).min().unwrap_or(0);
    let end = topics.values().map(|t| t.last_ns).max().unwrap_or(0);
    let duration_s = end.saturating_sub(start) as f64 / 1e9;
    let size = std::fs::metadata(file).map(|m| m.len()).unwrap_or(0);
    if json {
        let mut out = serde_json::Map::new();
        out.insert("file".into(), file.display().to_string().into());
        out.insert("size_bytes".into(), size.into());
        out.insert("duration_s".into(), duration_s.into());
        out.insert("summary".into(), has_summary.into());
        out.insert("truncated".into(), stopped.clone().into());
        let mut list = Vec::new();
        for (name, t) in &mut topics {
            let span = t.last_ns.saturating_sub(t.first_ns) as f64 / 1e9;
            list.push(serde_json::json!({
                "topic": name,
                "schema": t.schema,
                "kind": t.kind.map(|k| k.name()),
                "messages": t.count,
                "size_bytes": t.bytes,
                "hz": if span > 0.0 { (t.count - 1) as f64 / span } else { 0.0 },
                "edge_p50_us": pct(&mut t.edge_us, 0.5),
                "edge_p99_us": pct(&mut t.edge_us, 0.99),
                "pipeline_p50_ms": pct(&mut t.pipeline_ms, 0.5),
                "pipeline_p99_ms": pct(&mut t.pipeline_ms, 0.99),
                "queue_dropped": drops.get(&format!("{name}.queue_dropped")).and_then(|v| v.parse::<u64>().ok()),
                "transport_lost": drops.get(&format!("{name}.transport_lost")).and_then(|v| v.parse::<u64>().ok()),
            }));
        }
        out.insert("topics".into(), list.into());
        out.insert(
            "metadata".into(),
            serde_json::to_value(&meta).unwrap_or_default(),
        );
        println!("{}", serde_json::Value::Object(out));
        return Ok(0);
    }
    println!(
        "{}: {:.1} MB, {:.2} s, {} topics{}",
        file.display(),
        size as f64 / 1e6,
        duration_s,
        topics.len(),
        if has_summary {
            ""
        } else {
            ", no summary (writer did not finish: `gazeflow mcap recover` rewrites it)"
        }
    );
    if let Some(why) = &stopped {
        println!("read up to the last complete chunk; then: {why}");
    }
    println!(
        "{:<26} {:<26} {:>8} {:>7} {:>10} {:>11} {:>11} {:>12} {:>12} {:>8} {:>8}",
        "topic",
        "schema",
        "messages",
        "hz",
        "MB",
        "edge_p50_us",
        "edge_p99_us",
        "pipe_p50_ms",
        "pipe_p99_ms",
        "dropped",
        "lost"
    );
    for (name, t) in &mut topics {
        let span = t.last_ns.saturating_sub(t.first_ns) as f64 / 1e9;
        let hz = if span > 0.0 {
            (t.count - 1) as f64 / span
        } else {
            0.0
        };
        let get = |k: &str| {
            drops
                .get(&format!("{name}.{k}"))
                .cloned()
                .unwrap_or_else(|| "-".into())
        };
        println!(
            "{:<26} {:<26} {:>8} {:>7.1} {:>10.1} {:>11.1} {:>11.1} {:>12.2} {:>12.2} {:>8} {:>8}",
            name,
            t.schema,
            t.count,
            hz,
            t.bytes as f64 / 1e6,
            pct(&mut t.edge_us, 0.5),
            pct(&mut t.edge_us, 0.99),
            pct(&mut t.pipeline_ms, 0.5),
            pct(&mut t.pipeline_ms, 0.99),
            get("queue_dropped"),
            get("transport_lost"),
        );
        if t.bad_headers > 0 {
            println!(
                "  {} messages without a readable gazeflow header",
                t.bad_headers
            );
        }
    }
    println!("edge = log time - publish time (into the recorder); pipe = publish time - capture time of the source frame");
    for (name, values) in &meta {
        if name != "gazeflow.logger" {
            let text: Vec<String> = values.iter().map(|(k, v)| format!("{k}={v}")).collect();
            println!("metadata {name}: {}", text.join(" "));
        }
    }
    Ok(0)
}

/// `gazeflow mcap recover IN OUT`: every message up to the last complete chunk, plus the
/// metadata records, rewritten with indexes and a summary.
pub fn recover(input: &Path, output: &Path) -> Result<i32> {
    if input == output {
        bail!(
            "write the recovered file somewhere else than {}",
            input.display()
        );
    }
    let rec = Recording::open(input)?;
    let file = std::fs::File::create(output)
        .with_context(|| format!("cannot create {}", output.display()))?;
    let mut out = mcap::WriteOptions::new()
        .library(concat!(
            "gazeflow ",
            env!("CARGO_PKG_VERSION"),
            " (recovered)"
        ))
        .create(BufWriter::new(file))?;
    let mut recovered = 0u64;
    let mut stopped = None;
    for m in rec.stream()? {
        match m {
            Ok(m) => {
                out.write(&m)?;
                recovered += 1;
            }
            Err(e) => {
                stopped = Some(e.to_string());
                break;
            }
        }
    }
    for (name, metadata) in metadata_records(rec.bytes()) {
        out.write_metadata(&mcap::records::Metadata { name, metadata })?;
    }
    out.finish()
        .with_context(|| format!("cannot finish {}", output.display()))?;
    println!(
        "recovered {recovered} messages from {} into {}{}",
        input.display(),
        output.display(),
        stopped.map_or(String::new(), |why| format!(" (then: {why})"))
    );
    Ok(0)
}
