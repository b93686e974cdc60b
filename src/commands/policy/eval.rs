//! `gazeflow eval policy`: closed-loop drives on held-out tracks, the policy against the
//! expert on the same seeds, per drive and in total.

use crate::cli::EvalPolicyArgs;
use anyhow::{bail, Context, Result};
use gazeflow_learn::policy_drive::{drive_closed_loop, DriveResult};
use gazeflow_policy::Policy;
use gazeflow_stats::{paired, Summary};

/// The drives of `policy` (None: the expert) on every seed, then their total.
pub fn drives(
    args: &EvalPolicyArgs,
    policy: Option<&Policy>,
    predictor: Option<&gazeflow_learn::attention_maps::MapPredictor>,
) -> Result<Vec<DriveResult>> {
    args.seeds
        .iter()
        .map(|&seed| {
            drive_closed_loop(seed, args.frames, args.delay, policy, predictor)
                .with_context(|| format!("drive on seed {seed}"))
        })
        .collect()
}

/// The sum of a driver's drives (errors and lateral offset averaged over frames).
pub fn total(rows: &[DriveResult]) -> DriveResult {
    let frames: u64 = rows.iter().map(|r| r.frames).sum();
    let w = |f: &dyn Fn(&DriveResult) -> f64| {
        rows.iter().map(|r| f(r) * r.frames as f64).sum::<f64>() / frames.max(1) as f64
    };
    DriveResult {
        seed: 0,
        driver: rows
            .first()
            .map_or_else(String::new, |r| format!("{} (total)", r.driver)),
        frames,
        progress_m: rows.iter().map(|r| r.progress_m).sum(),
        progress_before_off_track_m: rows.iter().map(|r| r.progress_before_off_track_m).sum(),
        laps: rows.iter().map(|r| r.laps).sum(),
        off_track_events: rows.iter().map(|r| r.off_track_events).sum(),
        contacts: rows.iter().map(|r| r.contacts).sum(),
        mean_abs_lateral_m: w(&|r| r.mean_abs_lateral_m),
        stale_stops: rows.iter().map(|r| r.stale_stops).sum(),
        steering_mse: w(&|r| r.steering_mse),
        speed_mse: w(&|r| r.speed_mse),
        expert_frames: rows.iter().map(|r| r.expert_frames).sum(),
    }
}

fn table(rows: &[DriveResult]) -> String {
    let mut t = String::from(
        "driver           seed  frames  along (m)  before off-track (m)  laps  off-track  contacts  |lateral| (m)  stale  steering MSE  speed MSE\n",
    );
    for r in rows {
        let (steer, speed) = if r.driver.starts_with("expert") {
            ("-".to_string(), "-".to_string())
        } else {
            (
                format!("{:.5}", r.steering_mse),
                format!("{:.4}", r.speed_mse),
            )
        };
        t += &format!(
            "{:<16} {:>4}  {:>6}  {:>9.2}  {:>20.2}  {:>4}  {:>9}  {:>8}  {:>13.3}  {:>5}  {:>12}  {:>9}\n",
            r.driver,
            if r.seed == 0 { "all".to_string() } else { r.seed.to_string() },
            r.frames,
            r.progress_m,
            r.progress_before_off_track_m,
            r.laps,
            r.off_track_events,
            r.contacts,
            r.mean_abs_lateral_m,
            r.stale_stops,
            steer,
            speed
        );
    }
    t
}

/// The closed-loop headline: per driver, the mean over tracks with its 95 % interval, the
/// tracks driven without leaving the track, and the policy's distance against the expert's on
/// the same tracks (paired by track).
pub fn summary(mine: &[DriveResult], expert: &[DriveResult]) -> String {
    let col = |rows: &[DriveResult], f: &dyn Fn(&DriveResult) -> f64| -> Vec<f64> {
        rows.iter().map(f).collect()
    };
    let text = |v: &[f64], d: usize| Summary::of(v).map_or("-".into(), |s| s.text(d));
    let mut t = format!(
        "over {} tracks, mean [95 % interval]:\n{:<8} {:>22}  {:>22}  {:>18}  {:>13}\n",
        mine.len(),
        "driver",
        "along (m)",
        "before off-track (m)",
        "off-track events",
        "clean tracks"
    );
    for (name, rows) in [("policy", mine), ("expert", expert)] {
        let clean = rows.iter().filter(|r| r.off_track_events == 0).count();
        t += &format!(
            "{name:<8} {:>22}  {:>22}  {:>18}  {:>13}\n",
            text(&col(rows, &|r| r.progress_m), 1),
            text(&col(rows, &|r| r.progress_before_off_track_m), 1),
            text(&col(rows, &|r| f64::from(r.off_track_events)), 2),
            format!("{clean} of {}", rows.len())
        );
    }
    let (a, b) = (col(mine, &|r| r.progress_m), col(expert, &|r| r.progress_m));
    if let Some(d) = paired(&a, &b) {
        let total: f64 = b.iter().sum();
        t += &format!(
            "policy - expert along the centre line, paired by track: {} m ({:+.1} % of the expert's distance)\n",
            d.text(1),
            100.0 * (a.iter().sum::<f64>() - total) / total.abs().max(1e-9)
        );
    }
    t
}

/// Runs the command.
pub fn main(args: &EvalPolicyArgs) -> Result<i32> {
    if args.seeds.is_empty() || args.frames == 0 || args.delay == 0 {
        bail!("give at least one seed, and --frames and --delay of at least 1");
    }
    let device = gazeflow_nn::backend::device(args.backend.name())?;
    let policy = Policy::load(&args.model, &device)
        .with_context(|| format!("policy model {}", args.model.display()))?;
    let predictor = super::data::predictor(policy.config(), &args.attention_model, &device)?;
    if !args.json {
        tracing::info!(
            "{} (marks {}) on seeds {:?}, {} frames each, {} frames of actuation delay, lockstep",
            args.model.display(),
            policy.config().marks.name(),
            args.seeds,
            args.frames,
            args.delay
        );
    }
    let mine = drives(args, Some(&policy), predictor.as_ref())?;
    let expert = drives(args, None, None)?;
    let mut rows = mine.clone();
    rows.push(total(&mine));
    rows.extend(expert.iter().cloned());
    rows.push(total(&expert));
    if args.json {
        for r in &rows {
            println!("{}", serde_json::to_string(r)?);
        }
    } else {
        print!("{}", table(&rows));
        print!("{}", summary(&mine, &expert));
    }
    Ok(0)
}
