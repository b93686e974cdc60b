//! `gazeflow mcap info` and `gazeflow mcap recover`: look into a recording, and rescue one whose
//! writer was killed.

use anyhow::{bail, Context, Result};
use gazeflow_record::scan::{metadata_records, percentile as pct, scan, Info};
use gazeflow_record::Recording;
use std::io::BufWriter;
use std::path::Path;

/// `gazeflow mcap info FILE [--json]`.
pub fn info(file: &Path, json: bool) -> Result<i32> {
    let mut info = scan(file)?;
    if json {
        print_json(file, &mut info);
    } else {
        print_table(file, &mut info);
    }
    Ok(0)
}

fn print_json(file: &Path, info: &mut Info) {
    let mut out = serde_json::Map::new();
    out.insert("file".into(), file.display().to_string().into());
    out.insert("size_bytes".into(), info.size.into());
    out.insert("duration_s".into(), info.duration_s.into());
    out.insert("summary".into(), info.has_summary.into());
    out.insert("truncated".into(), info.stopped.clone().into());
    let drops = &info.drops;
    let count = |name: &str, k: &str| {
        drops
            .get(&format!("{name}.{k}"))
            .and_then(|v| v.parse::<u64>().ok())
    };
    let mut list = Vec::new();
    for (name, t) in &mut info.topics {
        list.push(serde_json::json!({
            "topic": name,
            "schema": t.schema,
            "kind": t.kind.map(|k| k.name()),
            "messages": t.count,
            "size_bytes": t.bytes,
            "hz": t.hz(),
            "edge_p50_us": pct(&mut t.edge_us, 0.5),
            "edge_p99_us": pct(&mut t.edge_us, 0.99),
            "pipeline_p50_ms": pct(&mut t.pipeline_ms, 0.5),
            "pipeline_p99_ms": pct(&mut t.pipeline_ms, 0.99),
            "queue_dropped": count(name, "queue_dropped"),
            "transport_lost": count(name, "transport_lost"),
        }));
    }
    out.insert("topics".into(), list.into());
    out.insert(
        "metadata".into(),
        serde_json::to_value(&info.meta).unwrap_or_default(),
    );
    println!("{}", serde_json::Value::Object(out));
}

fn print_table(file: &Path, info: &mut Info) {
    println!(
        "{}: {:.1} MB, {:.2} s, {} topics{}",
        file.display(),
        info.size as f64 / 1e6,
        info.duration_s,
        info.topics.len(),
        if info.has_summary {
            ""
        } else {
            ", no summary (writer did not finish: `gazeflow mcap recover` rewrites it)"
        }
    );
    if let Some(why) = &info.stopped {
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
    let drops = &info.drops;
    for (name, t) in &mut info.topics {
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
            t.hz(),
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
    for (name, values) in &info.meta {
        if name != "gazeflow.logger" {
            let text: Vec<String> = values.iter().map(|(k, v)| format!("{k}={v}")).collect();
            println!("metadata {name}: {}", text.join(" "));
        }
    }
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
