//! Choosing a DAgger round's policy by how it drives (`--select-seeds`). A round's `best.bpk`
//! has the lowest held-out MSE on expert drives, which says little about staying on the track
//! (the first development run's round 2: best.bpk 18.6 m, last.bpk 4.0 m, on the same tracks).
//! So `best.bpk` and `last.bpk` each drive the validation tracks in closed loop (lockstep, the
//! rounds' delay, no safety driver), and the one with more tracks driven without leaving them
//! (then: more distance before the first off-track event; a tie keeps `best.bpk`) becomes
//! `round-R/policy.bpk`, which the next round drives and trains from. Validation tracks are
//! neither training nor evaluation tracks: choose them apart from both.

use anyhow::{Context, Result};
use gazeflow_learn::policy_drive::drive_closed_loop;
use gazeflow_policy::Policy;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How one checkpoint drove the validation tracks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// `best` or `last`.
    pub checkpoint: String,
    /// Tracks driven without an off-track event.
    pub clean_tracks: usize,
    /// Distance along the centre line before the first off-track event, summed.
    pub before_off_track_m: f64,
}

/// A round's choice (`round-R/selection.json`, and in `dagger.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Selection {
    /// The validation tracks.
    pub seeds: Vec<u64>,
    /// Every candidate, `best` first.
    pub candidates: Vec<Candidate>,
    /// The one copied to `policy.bpk`.
    pub chosen: String,
}

/// How the candidates drive.
pub struct Drives<'a> {
    /// The validation tracks.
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

/// The policy of the round in `dir`: its chosen `policy.bpk`, or `best.bpk` when none was
/// chosen.
pub fn round_policy(dir: &Path) -> PathBuf {
    let chosen = dir.join("policy.bpk");
    if chosen.exists() {
        chosen
    } else {
        dir.join("best.bpk")
    }
}

/// Chooses the round's policy in `dir` (once: a finished choice is read back).
pub fn choose(dir: &Path, d: &Drives) -> Result<Selection> {
    let file = dir.join("selection.json");
    if let (Some(done), true) = (
        crate::commands::experiment::read_json::<Selection>(&file)?,
        dir.join("policy.bpk").exists(),
    ) {
        return Ok(done);
    }
    let device = gazeflow_nn::backend::device(d.backend)?;
    let mut candidates = Vec::new();
    for name in ["best", "last"] {
        let path = dir.join(format!("{name}.bpk"));
        let policy = Policy::load(&path, &device)
            .with_context(|| format!("cannot load {}", path.display()))?;
        let maps = super::data::predictor(policy.config(), d.attention_model, &device)?;
        let mut c = Candidate {
            checkpoint: name.into(),
            clean_tracks: 0,
            before_off_track_m: 0.0,
        };
        for &seed in d.seeds {
            let r = drive_closed_loop(seed, d.frames, d.delay, Some(&policy), maps.as_ref())
                .with_context(|| format!("{name}.bpk on validation track {seed}"))?;
            c.clean_tracks += usize::from(r.off_track_events == 0);
            c.before_off_track_m += r.progress_before_off_track_m;
        }
        println!(
            "{}: {name}.bpk drives {} of {} validation tracks without leaving them, {:.1} m before leaving",
            dir.display(),
            c.clean_tracks,
            d.seeds.len(),
            c.before_off_track_m
        );
        candidates.push(c);
    }
    let chosen = best_of(&candidates).to_string();
    for ext in ["bpk", "json"] {
        let from = dir.join(format!("{chosen}.{ext}"));
        let to = dir.join(format!("policy.{ext}"));
        std::fs::copy(&from, &to)
            .with_context(|| format!("cannot copy {} to {}", from.display(), to.display()))?;
    }
    let selection = Selection {
        seeds: d.seeds.to_vec(),
        candidates,
        chosen,
    };
    crate::commands::experiment::write_json(&file, &selection)?;
    Ok(selection)
}

/// More clean tracks, then more distance before leaving; the first on a tie.
fn best_of(candidates: &[Candidate]) -> &str {
    let key = |c: &Candidate| (c.clean_tracks, c.before_off_track_m);
    let mut best = &candidates[0];
    for c in &candidates[1..] {
        if key(c) > key(best) {
            best = c;
        }
    }
    &best.checkpoint
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(name: &str, clean: usize, m: f64) -> Candidate {
        Candidate {
            checkpoint: name.into(),
            clean_tracks: clean,
            before_off_track_m: m,
        }
    }

    #[test]
    fn clean_tracks_come_first_then_distance_and_a_tie_keeps_the_first() {
        assert_eq!(best_of(&[c("best", 1, 90.0), c("last", 2, 10.0)]), "last");
        assert_eq!(best_of(&[c("best", 2, 90.0), c("last", 2, 10.0)]), "best");
        assert_eq!(best_of(&[c("best", 2, 10.0), c("last", 2, 10.0)]), "best");
        assert_eq!(best_of(&[c("best", 0, 5.0), c("last", 0, 6.0)]), "last");
    }
}
