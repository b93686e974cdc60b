//! `gazeflow train policy --dagger N`: interactive imitation (DAgger, Ross, Gordon and Bagnell
//! 2011) with the simulator's expert. Round 0 is behaviour cloning on the given recordings;
//! every further round drives the policy of the round before in closed loop on training tracks
//! (lockstep, the actuation delay of `eval policy`, a safety driver that puts the car back on
//! the track when it leaves it), the expert taking each frame over with probability β (halved
//! every round), and records every stream of those drives, the expert's command for each frame
//! being its label. The round then trains on the original recordings and every round's drives
//! so far, from the weights of the round before.
//!
//! With `--select-seeds`, each round's policy is chosen by how `best.bpk` and `last.bpk`
//! drive those validation tracks (`select.rs`), and the next round drives the chosen one.
//!
//! Everything is a file, so a stopped run goes on with `--resume` and its data opens in
//! Foxglove: `OUT/round-0/` (a policy run folder), `OUT/round-R/drives/seed-S.mcap` (+
//! `seed-S.json`, how the drive went), `OUT/round-R/` (the round's run folder), and
//! `OUT/dagger.json` (every round: β, its drives, its examples, its held-out error).

use super::select::{self, round_policy, Selection};
use super::train::{print_summary, spec, train_on};
use crate::cli::TrainPolicyArgs;
use anyhow::{bail, Context, Result};
use gazeflow_learn::policy_drive::{DriveResult, PolicyDriver};
use gazeflow_learn::policy_report::Report;
use gazeflow_learn::run::RunFolder;
use gazeflow_policy::Policy;
use gazeflow_simrec::DriveOptions;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Time of the first frame of every drive, so a drive's file is the same for its seed.
const EPOCH_NS: u64 = 1_700_000_000_000_000_000;

/// `OUT/dagger.json`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct DaggerReport {
    /// Every round so far, round 0 (behaviour cloning) first.
    pub rounds: Vec<Round>,
}

/// One round.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Round {
    /// 0: behaviour cloning.
    pub round: usize,
    /// The expert's share of the round's drives (0 in round 0, which has none).
    pub beta: f32,
    /// The round's drives by the policy of the round before.
    pub drives: Vec<DriveResult>,
    /// Training examples of the round (the original ones and every drive's so far).
    pub examples: usize,
    /// Epochs trained.
    pub epochs: usize,
    /// Held-out MSE of the round's best epoch (`best.bpk`).
    pub best_val_mse: Option<f64>,
    /// How the round's policy was chosen on the validation tracks (`--select-seeds`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selection: Option<Selection>,
}

/// The folder of round `r`.
pub fn round_dir(out: &Path, r: usize) -> PathBuf {
    out.join(format!("round-{r}"))
}

/// The tracks of round `r` (from 1): `k` of `pool` in turn, wrapping round, or all of it.
pub fn round_seeds(pool: &[u64], k: Option<usize>, r: usize) -> Vec<u64> {
    match k {
        None => pool.to_vec(),
        Some(k) => (0..k)
            .map(|i| pool[(r.saturating_sub(1) * k + i) % pool.len()])
            .collect(),
    }
}

/// β of round `r` (from 1).
pub fn beta(first: f32, r: usize) -> f32 {
    first * 0.5f32.powi(r.saturating_sub(1) as i32)
}

fn check(args: &TrainPolicyArgs) -> Result<()> {
    let d = &args.dagger;
    if d.drive_seeds.is_empty() || d.drive_frames == 0 || d.delay == 0 || d.round_epochs == 0 {
        bail!(
            "--drive-seeds needs a seed, and --drive-frames, --delay and --round-epochs at least 1"
        );
    }
    if !(0.0..=1.0).contains(&d.beta) {
        bail!("--beta must be in 0..1 (got {})", d.beta);
    }
    if d.tracks_per_round
        .is_some_and(|k| k == 0 || k > d.drive_seeds.len())
    {
        bail!("--tracks-per-round must be 1 to the number of --drive-seeds");
    }
    if d.select_seeds.iter().any(|s| d.drive_seeds.contains(s)) {
        bail!("--select-seeds must be tracks apart from --drive-seeds (validation, not training)");
    }
    if d.round_lr.is_some_and(|lr| !(lr > 0.0 && lr < 1.0)) {
        bail!("--round-lr must be in 0..1");
    }
    let started = RunFolder::new(round_dir(&args.train.out, 0)).can_resume();
    if started && !args.train.resume {
        bail!(
            "{} holds a DAgger run: --resume continues it, or give another --out",
            args.train.out.display()
        );
    }
    if args.train.resume && !started {
        bail!("--resume: no DAgger run in {}", args.train.out.display());
    }
    Ok(())
}

/// Runs the command; exit code 0 when the run finished or stopped where `--stop-after` said.
pub fn main(args: &TrainPolicyArgs) -> Result<i32> {
    check(args)?;
    let out = &args.train.out;
    let (originals, val) =
        crate::commands::recordings::split(&args.train.recordings, &args.train.val)?;
    let report_path = out.join("dagger.json");
    let mut report: DaggerReport =
        crate::commands::experiment::read_json(&report_path)?.unwrap_or_default();
    let mut drives: Vec<PathBuf> = Vec::new();
    for r in 0..=args.dagger.dagger {
        let dir = round_dir(out, r);
        let mut round = Round {
            round: r,
            ..Round::default()
        };
        if r > 0 {
            round.beta = beta(args.dagger.beta, r);
            let policy = round_policy(&round_dir(out, r - 1));
            let seeds = round_seeds(&args.dagger.drive_seeds, args.dagger.tracks_per_round, r);
            let drives_of = RoundDrives {
                round: r,
                beta: round.beta,
                seeds: &seeds,
                frames: args.dagger.drive_frames,
                delay: args.dagger.delay,
                backend: args.train.backend.name(),
                attention_model: &args.attention_model,
            };
            let (paths, results) = drive_round(&drives_of, &policy, &dir.join("drives"))?;
            drives.extend(paths);
            round.drives = results;
        }
        let epochs = if r == 0 {
            args.train.epochs
        } else {
            args.dagger.round_epochs
        };
        let files = RunFolder::new(&dir);
        let resume = files.can_resume();
        let done = resume && files.read_progress()?.epochs_done >= epochs;
        let trained = if done {
            Report::load(&dir).with_context(|| format!("no report in {}", dir.display()))?
        } else {
            let init = (r > 0 && !resume).then(|| round_policy(&round_dir(out, r - 1)));
            let mut spec = spec(args, &dir, epochs, init, resume)?;
            if let (true, Some(lr)) = (r > 0, args.dagger.round_lr) {
                spec.params.lr = lr;
            }
            let recordings: Vec<PathBuf> = originals.iter().chain(&drives).cloned().collect();
            train_on(args, &spec, &recordings, &val)?
        };
        round.examples = trained.setup.examples;
        round.epochs = trained.epochs.len();
        round.best_val_mse = trained.best().map(|b| b.val.mse);
        let finished = trained.epochs.len() >= epochs;
        if finished && !args.dagger.select_seeds.is_empty() {
            let d = select::Drives {
                seeds: &args.dagger.select_seeds,
                frames: args.dagger.drive_frames,
                delay: args.dagger.delay,
                backend: args.train.backend.name(),
                attention_model: &args.attention_model,
            };
            round.selection = Some(select::choose(&dir, &d)?);
        }
        report.rounds.retain(|x| x.round != r);
        report.rounds.push(round);
        report.rounds.sort_by_key(|x| x.round);
        crate::commands::experiment::write_json(&report_path, &report)?;
        if !finished {
            println!(
                "stopped in round {r} after epoch {} of {epochs}: `--resume` goes on",
                trained.epochs.len()
            );
            return Ok(0);
        }
        if r == args.dagger.dagger {
            print_summary(args, &trained, &dir);
        }
    }
    print!("{}", table(&report));
    println!(
        "the policy of the last round: {} (rounds in {})",
        round_policy(&round_dir(out, args.dagger.dagger)).display(),
        report_path.display()
    );
    Ok(0)
}

/// How a round drives.
pub struct RoundDrives<'a> {
    /// The round (from 1).
    pub round: usize,
    /// The expert's share of its frames.
    pub beta: f32,
    /// Its tracks.
    pub seeds: &'a [u64],
    /// Frames per drive.
    pub frames: u64,
    /// Actuation delay, frames.
    pub delay: u64,
    /// Device of the policy.
    pub backend: &'a str,
    /// The attention model, for a policy with predicted marks.
    pub attention_model: &'a Path,
}

/// A round's drives by the policy in `policy`, into `dir` (each kept once finished: a rerun
/// skips it); their recordings and how each went.
pub fn drive_round(
    d: &RoundDrives,
    policy: &Path,
    dir: &Path,
) -> Result<(Vec<PathBuf>, Vec<DriveResult>)> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let device = gazeflow_nn::backend::device(d.backend)?;
    let r = d.round;
    let mut loaded = None;
    let (mut paths, mut results) = (Vec::new(), Vec::new());
    for &seed in d.seeds {
        let path = dir.join(format!("seed-{seed}.mcap"));
        let facts = dir.join(format!("seed-{seed}.json"));
        let result = match crate::commands::experiment::read_json::<DriveResult>(&facts)? {
            Some(done) if path.exists() => done,
            _ => {
                let (p, m) = match loaded.take() {
                    Some(l) => l,
                    None => {
                        let p = Policy::load(policy, &device).with_context(|| {
                            format!("round {r} drives the policy {}", policy.display())
                        })?;
                        let m = super::data::predictor(p.config(), d.attention_model, &device)?;
                        (p, m)
                    }
                };
                let mix = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ r as u64;
                let driver = PolicyDriver::new(Some(&p), m.as_ref(), d.delay).mixed(d.beta, mix);
                let result = record(d.frames, seed, &path, driver)?;
                // Loaded once a round: the next drive takes it back.
                loaded = Some((p, m));
                crate::commands::experiment::write_json(&facts, &result)?;
                result
            }
        };
        println!(
            "round {r}, track {seed}: {} frames, {:.1} m along the centre line, {} off-track events (each put back by the safety driver), {:.0} % of frames the expert's",
            result.frames,
            result.progress_m,
            result.off_track_events,
            100.0 * result.expert_frames as f64 / result.frames.max(1) as f64
        );
        paths.push(path);
        results.push(result);
    }
    Ok((paths, results))
}

/// Records the drive on `seed` that `driver` steers, to `path` (written beside it first, so
/// a file at `path` is a whole drive).
fn record(frames: u64, seed: u64, path: &Path, mut driver: PolicyDriver) -> Result<DriveResult> {
    let partial = path.with_extension("partial.mcap");
    let rec = DriveOptions {
        frames,
        no_scene: true,
        epoch_ns: Some(EPOCH_NS),
        ..DriveOptions::new(&partial, seed)
    };
    let mut cfg = gazeflow_simrec::sim_config(&rec);
    cfg.safety_reset = true;
    let mut sim = gazeflow_sim::Sim::new(cfg).context("cannot set up the simulator")?;
    let (_, counts) = gazeflow_simrec::write_driven(&rec, &mut sim, &mut driver)?;
    let result = driver.result(&sim, counts)?;
    std::fs::rename(&partial, path)
        .with_context(|| format!("cannot move {} to {}", partial.display(), path.display()))?;
    Ok(result)
}

/// The rounds as a table: what each round's drives did and what it trained.
fn table(report: &DaggerReport) -> String {
    let mut t = String::from(
        "round  beta  drives  along (m)  off-track  expert frames  examples  epochs  best held-out MSE\n",
    );
    for r in &report.rounds {
        let frames: u64 = r.drives.iter().map(|d| d.frames).sum();
        let expert: u64 = r.drives.iter().map(|d| d.expert_frames).sum();
        t += &format!(
            "{:>5}  {:>4.2}  {:>6}  {:>9.1}  {:>9}  {:>12.0}%  {:>8}  {:>6}  {:>17}\n",
            r.round,
            r.beta,
            r.drives.len(),
            r.drives.iter().map(|d| d.progress_m).sum::<f64>(),
            r.drives.iter().map(|d| d.off_track_events).sum::<u32>(),
            100.0 * expert as f64 / frames.max(1) as f64,
            r.examples,
            r.epochs,
            r.best_val_mse.map_or("-".into(), |m| format!("{m:.4}"))
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_take_their_tracks_in_turn_and_wrap_round() {
        let pool = [1, 2, 3, 4, 5];
        assert_eq!(round_seeds(&pool, None, 3), pool.to_vec());
        assert_eq!(round_seeds(&pool, Some(2), 1), vec![1, 2]);
        assert_eq!(round_seeds(&pool, Some(2), 2), vec![3, 4]);
        assert_eq!(round_seeds(&pool, Some(2), 3), vec![5, 1]);
    }

    #[test]
    fn beta_halves_every_round_from_the_first() {
        assert_eq!(beta(0.5, 1), 0.5);
        assert_eq!(beta(0.5, 2), 0.25);
        assert_eq!(beta(0.5, 3), 0.125);
    }
}
