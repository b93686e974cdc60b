//! The breakdown of `gazeflow bench remote`'s raw rows by stage: the bridges' stamps
//! (`GAZEFLOW_BRIDGE_STAMPS`, `nodes/remote-bridge/src/stamps.rs`) and frame-check's arrivals,
//! joined per message on the writer's send time, which both machines keep. Both namespaces
//! share one clock, so a stage on the car and the next on the workstation subtract.

use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::HashMap;
use std::path::Path;

/// One stage's share of the end-to-end time, over the messages every stamp saw.
#[derive(Debug, Serialize)]
pub struct StageRow {
    /// The case it breaks down.
    pub case: String,
    /// What happens in the stage.
    pub stage: &'static str,
    /// Messages with every stamp.
    pub frames: usize,
    /// Median and 99th percentile of the stage's time.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// Mean, so the stages add up to the total's mean.
    pub mean_us: f64,
}

/// The stages as (name, from stamp, to stamp); stamp 0 is the writer's send, 1-7 the bridges'
/// (see the bridge's `Stage`), 8 frame-check's arrival. All but the put sum to the total.
const STAGES: [(&str, usize, usize); 10] = [
    ("shared memory: source to car bridge", 0, 1),
    ("pack on the car (reliable: after waiting for room)", 1, 2),
    ("hand-off to the sender thread", 2, 3),
    ("wire: put start to zenoh's callback", 3, 5),
    ("  of which zenoh's put call", 3, 4),
    ("hand-off to the bridge's main thread", 5, 6),
    ("unpack into the loan", 6, 7),
    ("shared memory: publish to frame-check", 7, 8),
    ("total (source send to frame-check)", 0, 8),
    ("  all but the wire (total minus the wire)", 0, 8),
];

/// Reads `dir/a.stamps.json`, `dir/b.stamps.json` and the arrivals in frame-check's `report`,
/// and sums the stages of case `case`.
pub fn breakdown(case: &str, dir: &Path, report: &Path) -> Result<Vec<StageRow>> {
    let mut times: HashMap<u64, [Option<u64>; 9]> = HashMap::new();
    for machine in ["a", "b"] {
        let path = dir.join(format!("{machine}.stamps.json"));
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("no stage stamps in {}", path.display()))?;
        let rows: Vec<[u64; 3]> = serde_json::from_str(&text)
            .with_context(|| format!("stage stamps in {}", path.display()))?;
        for [sent, stage, ns] in rows {
            if let Some(slot) = times.entry(sent).or_default().get_mut(stage as usize) {
                *slot = Some(ns);
            }
        }
    }
    let text = std::fs::read_to_string(report)
        .with_context(|| format!("no report in {}", report.display()))?;
    let r: serde_json::Value = serde_json::from_str(&text)?;
    let arrivals: Vec<[u64; 2]> = serde_json::from_value(r["arrivals"].clone())
        .context("frame-check's report has no arrivals")?;
    for [sent, arrived] in arrivals {
        let t = times.entry(sent).or_default();
        t[0] = Some(sent);
        t[8] = Some(arrived);
    }
    let complete: Vec<[u64; 9]> = times
        .values()
        .filter_map(|t| {
            let mut out = [0; 9];
            for (o, v) in out.iter_mut().zip(t) {
                *o = (*v)?;
            }
            Some(out)
        })
        .collect();
    Ok(STAGES
        .iter()
        .enumerate()
        .map(|(i, &(stage, from, to))| {
            let mut us: Vec<f64> = complete
                .iter()
                .map(|t| {
                    let wire = if i == STAGES.len() - 1 {
                        t[5].saturating_sub(t[3])
                    } else {
                        0
                    };
                    t[to].saturating_sub(t[from]).saturating_sub(wire) as f64 / 1e3
                })
                .collect();
            us.sort_by(f64::total_cmp);
            let mean_us = us.iter().sum::<f64>() / us.len().max(1) as f64;
            StageRow {
                case: case.to_string(),
                stage,
                frames: us.len(),
                p50_us: gazeflow_stats::quantile_sorted(&us, 0.5),
                p99_us: gazeflow_stats::quantile_sorted(&us, 0.99),
                mean_us,
            }
        })
        .collect())
}

/// Prints the breakdowns as one table.
pub fn print(rows: &[StageRow]) {
    let mut case = "";
    for r in rows {
        if r.case != case {
            case = &r.case;
            println!("\nwhere the time goes: {case} ({} frames)", r.frames);
            println!(
                "{:<46} {:>9} {:>9} {:>9}",
                "stage", "p50 us", "p99 us", "mean us"
            );
        }
        println!(
            "{:<46} {:>9.0} {:>9.0} {:>9.0}",
            r.stage, r.p50_us, r.p99_us, r.mean_us
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_join_both_machines_and_frame_check_on_the_send_time() -> Result<()> {
        let dir = std::env::temp_dir().join(format!("gf-stages-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        // Two messages; a third the workstation never saw is left out.
        let a = "[[100,1,110],[100,2,130],[100,3,140],[100,4,150],\
                  [200,1,205],[200,2,220],[200,3,221],[200,4,230],[300,1,301]]";
        let b = "[[100,5,400],[100,6,420],[100,7,500],[200,5,300],[200,6,310],[200,7,350]]";
        std::fs::write(dir.join("a.stamps.json"), a)?;
        std::fs::write(dir.join("b.stamps.json"), b)?;
        let report = dir.join("report.json");
        std::fs::write(&report, r#"{"arrivals":[[100,600],[200,400],[300,900]]}"#)?;
        let rows = breakdown("x", &dir, &report)?;
        let get = |name: &str| -> Result<&StageRow> {
            rows.iter()
                .find(|r| r.stage.starts_with(name))
                .with_context(|| format!("no stage {name}"))
        };
        assert_eq!(get("total")?.frames, 2);
        assert_eq!(get("total")?.mean_us, (500.0 + 200.0) / 2.0 / 1e3);
        assert_eq!(get("wire")?.mean_us, (260.0 + 79.0) / 2.0 / 1e3);
        let parts: f64 = rows
            .iter()
            .filter(|r| !r.stage.starts_with(' ') && !r.stage.starts_with("total"))
            .map(|r| r.mean_us)
            .sum();
        assert!((parts - get("total")?.mean_us).abs() < 1e-9);
        let rest = get("total")?.mean_us - get("wire")?.mean_us;
        assert!((get("  all but")?.mean_us - rest).abs() < 1e-9);
        std::fs::remove_dir_all(&dir)?;
        Ok(())
    }
}
