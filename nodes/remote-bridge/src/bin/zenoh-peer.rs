//! zenoh on its own, for `gazeflow bench remote`'s `zenoh-raw` rows: a publisher and a
//! subscriber with the bridge's zenoh version, session configuration and publisher settings
//! (congestion control `block`, priority `data`, not express), putting a plain buffer of the
//! frame's size. What gazeflow adds on top of its engine is then the ratio of two rows measured
//! minutes apart on the same link. Not a node: the benchmark starts one in each namespace.
//!
//! ```text
//! zenoh-peer pub CONFIG.json KEY SIZE COUNT FPS     (FPS 0: as fast as the link takes them)
//! zenoh-peer sub CONFIG.json KEY COUNT REPORT.json
//! ```
//!
//! Each buffer carries its send time (ns since the Unix epoch) and its number in its first 16
//! bytes; both namespaces share the kernel's clock, so arrival − send is the one-way latency.
//! The report has frame-check's keys: `frames`, `gaps`, `p50_us`, `p99_us`, `max_us`,
//! `first_arrival_ns`, `last_arrival_ns`, `bytes`.

use anyhow::{bail, Context, Result};
use gazeflow_msg::time::now_ns;
use gazeflow_remote::zenoh::bytes::ZBytes;
use gazeflow_remote::zenoh::qos::{CongestionControl, Priority};
use gazeflow_remote::zenoh::{Session, Wait};
use std::path::Path;
use std::time::{Duration, Instant};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize| -> Result<&str> {
        args.get(i)
            .map(String::as_str)
            .with_context(|| format!("argument {} missing (see the module doc)", i + 1))
    };
    let num = |i: usize| -> Result<u64> {
        let a = arg(i)?;
        a.parse().with_context(|| format!("`{a}` is not a count"))
    };
    let session = open(Path::new(arg(1)?))?;
    let key = arg(2)?.to_string();
    match arg(0)? {
        "pub" => {
            let fps: f64 = arg(5)?.parse().context("FPS")?;
            publish(&session, &key, num(3)? as usize, num(4)?, fps)
        }
        "sub" => subscribe(&session, &key, num(3)?, Path::new(arg(4)?)),
        other => bail!("`{other}`: pub or sub"),
    }?;
    let _ = session.close().wait();
    Ok(())
}

fn open(config: &Path) -> Result<Session> {
    let text = std::fs::read_to_string(config)
        .with_context(|| format!("cannot read {}", config.display()))?;
    let json: serde_json::Value = serde_json::from_str(&text).context("config")?;
    Ok(gazeflow_remote::session::open(&json)?)
}

fn publish(session: &Session, key: &str, size: usize, count: u64, fps: f64) -> Result<()> {
    let publisher = session
        .declare_publisher(key.to_string())
        .congestion_control(CongestionControl::Block)
        .priority(Priority::Data)
        .express(false)
        .wait()
        .map_err(|e| anyhow::anyhow!("cannot publish {key}: {e}"))?;
    let deadline = Instant::now() + Duration::from_secs(30);
    while !publisher
        .matching_status()
        .wait()
        .is_ok_and(|m| m.matching())
    {
        if Instant::now() > deadline {
            bail!("no subscriber for {key} within 30 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let template: Vec<u8> = (0..size).map(|i| (i % 251) as u8).collect();
    let start = Instant::now();
    for i in 0..count {
        if fps > 0.0 {
            let due = start + Duration::from_secs_f64(i as f64 / fps);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        // One copy into the message, as the bridge packs a frame out of shared memory.
        let mut buf = template.clone();
        buf[..8].copy_from_slice(&now_ns().to_le_bytes());
        buf[8..16].copy_from_slice(&i.to_le_bytes());
        publisher
            .put(ZBytes::from(buf))
            .wait()
            .map_err(|e| anyhow::anyhow!("put: {e}"))?;
    }
    // Let the last ones leave before the session closes.
    std::thread::sleep(Duration::from_secs(1));
    Ok(())
}

fn subscribe(session: &Session, key: &str, count: u64, report: &Path) -> Result<()> {
    let (tx, rx) = std::sync::mpsc::channel::<(u64, u64, u64, usize)>();
    let _sub = session
        .declare_subscriber(key.to_string())
        .callback(move |s| {
            let arrival = now_ns();
            let p = s.payload().to_bytes();
            if p.len() >= 16 {
                let word = |at: usize| {
                    let mut b = [0u8; 8];
                    b.copy_from_slice(&p[at..at + 8]);
                    u64::from_le_bytes(b)
                };
                let _ = tx.send((arrival, word(0), word(8), p.len()));
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("cannot subscribe to {key}: {e}"))?;
    let mut lat_us = Vec::new();
    let (mut first, mut last, mut bytes, mut gaps) = (0u64, 0u64, 0u64, 0u64);
    let mut next = 0u64;
    let mut patience = Duration::from_secs(60);
    while (lat_us.len() as u64) < count {
        let Ok((arrival, sent, seq, len)) = rx.recv_timeout(patience) else {
            break;
        };
        patience = Duration::from_secs(5);
        if first == 0 {
            first = arrival;
        }
        last = arrival;
        bytes += len as u64;
        gaps += seq.saturating_sub(next);
        next = seq + 1;
        lat_us.push(arrival.saturating_sub(sent) as f64 / 1e3);
    }
    lat_us.sort_by(f64::total_cmp);
    let q = |x| gazeflow_stats::quantile_sorted(&lat_us, x);
    let out = serde_json::json!({
        "frames": lat_us.len(),
        "gaps": gaps,
        "p50_us": q(0.5),
        "p99_us": q(0.99),
        "max_us": lat_us.last().copied().unwrap_or(0.0),
        "first_arrival_ns": first,
        "last_arrival_ns": last,
        "bytes": bytes,
    });
    std::fs::write(report, out.to_string())
        .with_context(|| format!("cannot write {}", report.display()))?;
    Ok(())
}
