//! `gazeflow import run DIR [OUT]`: a run folder in the paper's layout as gazeflow recordings,
//! one per section. The car clock is the bag's: the car video's frames are placed on it from
//! where the camera started (or `--video-start-ns`), the glasses' video and gaze through the
//! run's `sync` pair. Everything that cannot be used is named in the summary (file, line or
//! offset) and the rest is imported.

mod bag_data;
mod plan;
mod section;
mod sources;
mod write;

use crate::cli::ImportRunArgs;
use anyhow::{bail, Context, Result};
use gazeflow_gaze::run_file::RunFile;
use gazeflow_msg::DriveCommand;
use gazeflow_record::ImageCodec;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Where the car frames come from.
#[derive(Debug, Clone)]
pub enum CarSource {
    /// The car camera's video file.
    Video(PathBuf),
    /// An image topic of the bag.
    Bag {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
    },
}

/// Everything a section needs, worked out once per run.
pub struct Plan {
    car: CarSource,
    /// Every car frame's source time (ns), in order.
    car_times: Vec<u64>,
    /// The first car frame's source time.
    car_t0_ns: u64,
    /// Capture time (bag clock) of the first car frame.
    epoch_ns: u64,
    scene: Option<PathBuf>,
    /// Scene-video time plus this is car time relative to the first car frame.
    scene_to_car_ns: i64,
    /// Gaze: (car time relative to the first car frame, scene x, scene y), in time order.
    gaze: Vec<(i64, f32, f32)>,
    commands: Vec<(u64, DriveCommand)>,
    max_age_ns: u64,
    codec: ImageCodec,
    no_scene: bool,
    sigma_px: f32,
}

/// Problems that leave the rest importable, for the summary.
#[derive(Default)]
struct Notes(Vec<String>);

impl Notes {
    fn add(&mut self, s: impl Into<String>) {
        let s = s.into();
        tracing::warn!("{s}");
        self.0.push(s);
    }
}

fn run_yaml(dir: &Path) -> PathBuf {
    if dir.is_dir() {
        dir.join("run.yaml")
    } else {
        dir.to_path_buf()
    }
}

/// The sections that lie in the car frames, clipped; the others are noted.
fn sections(run: &RunFile, yaml: &Path, frames: usize, notes: &mut Notes) -> Vec<Range<usize>> {
    if run.sections.is_empty() {
        return std::iter::once(0..frames).collect();
    }
    let mut out = Vec::new();
    for (k, s) in run.sections.iter().enumerate() {
        let clipped = s.start..s.end.min(frames);
        if s.is_empty() {
            notes.add(format!(
                "{}: section {} (frames {}..{}) is empty (stop must be after start): skipped",
                yaml.display(),
                k + 1,
                s.start,
                s.end
            ));
        } else if clipped.is_empty() {
            notes.add(format!(
                "{}: section {} (frames {}..{}) is outside the car frames (0..{frames}): skipped",
                yaml.display(),
                k + 1,
                s.start,
                s.end
            ));
        } else {
            if clipped.end < s.end {
                notes.add(format!(
                    "{}: section {} ends at frame {} past the car frames' end ({frames}): clipped",
                    yaml.display(),
                    k + 1,
                    s.end
                ));
            }
            out.push(clipped);
        }
    }
    out
}

fn output_path(args: &ImportRunArgs, yaml: &Path, k: usize, n: usize) -> PathBuf {
    let dir = yaml.parent().unwrap_or(Path::new("."));
    let name = dir
        .file_name()
        .and_then(|s| s.to_str())
        .filter(|s| !s.is_empty())
        .unwrap_or("run")
        .to_string();
    let base = args
        .out
        .clone()
        .unwrap_or_else(|| dir.join("gazeflow").join(format!("{name}.mcap")));
    if n == 1 {
        return base;
    }
    let stem = base.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
    base.with_file_name(format!("{stem}-s{}.mcap", k + 1))
}

/// Runs `gazeflow import run`.
pub fn run(args: &ImportRunArgs) -> Result<i32> {
    let yaml = run_yaml(&args.dir);
    let run = RunFile::open(&yaml)?;
    let mut notes = Notes::default();
    let plan = plan::make(args, &run, &mut notes)?;
    let secs = sections(&run, &yaml, plan.car_times.len(), &mut notes);
    if secs.is_empty() {
        bail!("{}: no section lies in the car frames", yaml.display());
    }
    let total: usize = secs.iter().map(|s| s.len()).sum();
    let bar = indicatif::ProgressBar::new(total as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "importing [{bar:30}] {pos}/{len} frames  {per_sec}  ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let mut lines = Vec::new();
    for (k, s) in secs.iter().enumerate() {
        let out = output_path(args, &yaml, k, secs.len());
        let mut facts = BTreeMap::new();
        facts.insert("run".into(), yaml.display().to_string());
        facts.insert("section".into(), format!("{}..{}", s.start, s.end));
        let r = section::import(&plan, s.clone(), &out, &bar, facts)
            .with_context(|| format!("section {} ({}..{})", k + 1, s.start, s.end))?;
        let st = r.stats;
        lines.push(format!(
            "section {} (car frames {}..{}) -> {}\n  {} frames, {} with gaze, {} with a command; scene frames {} registered, {} failed; gaze {} inside, {} outside the frame, {} without a registration",
            k + 1, s.start, s.end, out.display(), r.frames, r.frames_with_gaze, r.frames_with_command,
            st.registered, st.failed, st.inside, st.outside, st.unregistered
        ));
    }
    bar.finish_and_clear();
    for l in &lines {
        println!("{l}");
    }
    if !notes.0.is_empty() {
        println!("not imported:");
        for n in &notes.0 {
            println!("  {n}");
        }
    }
    Ok(0)
}
