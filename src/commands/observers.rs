//! `gazeflow eval observers`: the ceiling of any attention model on our drives. Recordings of
//! the same frames with other drivers' eyes (`gazeflow sim record --gaze-seed`) are grouped
//! into drives; each driver's map (the heatmap aggregator's, as every score uses) is scored
//! against the mean map of 1, 2, ... other drivers (`gazeflow_saliency::observers`), and the
//! split-half model extends the curve to infinitely many drivers: the CC a perfect predictor of
//! where drivers look would reach against one driver's map.

use crate::commands::attention_eval::{as_f32, fixations};
use anyhow::{Context, Result};
use gazeflow_heatmap::HeatmapParams;
use gazeflow_saliency::observers::{infinite_cc, Observed, OthersCurve};
use std::collections::BTreeMap;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};

/// A driver's map of one frame and the fixations it was made from.
type Seen = (Vec<u8>, Vec<(usize, usize)>);

/// One recording's kept frames: the map and fixations by frame sequence.
struct Driver {
    path: PathBuf,
    /// Identifies the frames: the same for every driver of one drive.
    drive: u64,
    width: usize,
    frames: BTreeMap<u64, Seen>,
}

fn read_driver(path: &Path, every: usize) -> Result<Driver> {
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    let (mut width, mut index) = (0usize, 0usize);
    let mut frames = BTreeMap::new();
    gazeflow_dataset::read_frames(path, Some(HeatmapParams::default()), |f| {
        let keep = index.is_multiple_of(every);
        index += 1;
        if !keep {
            return;
        }
        if frames.is_empty() {
            (f.width, f.height, &f.rgb).hash(&mut hasher);
            width = f.width;
        }
        f.sequence.hash(&mut hasher);
        if !f.attention.is_empty() {
            frames.insert(f.sequence, (f.attention.clone(), fixations(&f)));
        }
    })
    .with_context(|| format!("cannot read {}", path.display()))?;
    anyhow::ensure!(
        !frames.is_empty(),
        "{}: no frame with a recorded gaze map",
        path.display()
    );
    Ok(Driver {
        path: path.to_path_buf(),
        drive: hasher.finish(),
        width,
        frames,
    })
}

/// One drive's curve over the frames every driver has a map of.
fn score(drivers: &[Driver]) -> (OthersCurve, usize) {
    let mut curve = OthersCurve::default();
    let mut scored = 0;
    for (seq, _) in drivers[0].frames.iter() {
        let Some(per): Option<Vec<_>> = drivers.iter().map(|d| d.frames.get(seq)).collect() else {
            continue;
        };
        let maps: Vec<Vec<f32>> = per.iter().map(|(m, _)| as_f32(m)).collect();
        let seen: Vec<Observed> = maps
            .iter()
            .zip(&per)
            .map(|(map, (_, fix))| Observed {
                map,
                fixations: fix,
            })
            .collect();
        curve.add(&seen, drivers[0].width);
        scored += 1;
    }
    (curve, scored)
}

/// A drive's name (its first recording), its drivers and its scored curve.
struct DriveRow {
    name: String,
    drivers: usize,
    frames: usize,
    curve: OthersCurve,
}

impl DriveRow {
    /// CC of infinitely many drivers, from the largest number of others measured.
    fn infinite(&self) -> Option<f64> {
        let k = self.drivers - 1;
        infinite_cc(self.curve.cc_mean(k)?, k)
    }
}

fn group(args: &crate::cli::EvalObserversArgs) -> Result<Vec<DriveRow>> {
    let mut drives: Vec<Vec<Driver>> = Vec::new();
    for path in &args.data {
        let d = read_driver(path, args.every)?;
        match drives.iter_mut().find(|g| g[0].drive == d.drive) {
            Some(g) => g.push(d),
            None => drives.push(vec![d]),
        }
    }
    let mut rows = Vec::new();
    for g in drives {
        let name = g[0].path.display().to_string();
        anyhow::ensure!(
            g.len() >= 2,
            "{name}: no other recording has its frames (one drive, other --gaze-seed)"
        );
        let (curve, frames) = score(&g);
        anyhow::ensure!(frames > 0, "{name}: no frame has a map from every driver");
        rows.push(DriveRow {
            name,
            drivers: g.len(),
            frames,
            curve,
        });
    }
    Ok(rows)
}

/// Mean and interval over the drives of a per-drive figure (drives without it left out).
fn over(
    rows: &[DriveRow],
    f: &dyn Fn(&DriveRow) -> Option<f64>,
) -> Option<gazeflow_stats::Summary> {
    let v: Vec<f64> = rows.iter().filter_map(f).collect();
    gazeflow_stats::Summary::of(&v)
}

/// Runs the command.
pub fn main(args: &crate::cli::EvalObserversArgs) -> Result<i32> {
    anyhow::ensure!(args.every > 0, "--every must be at least 1");
    let rows = group(args)?;
    let most = rows.iter().map(|r| r.drivers - 1).max().unwrap_or(0);
    let fewest = rows.iter().map(|r| r.drivers - 1).min().unwrap_or(0);
    let over = |f: &dyn Fn(&DriveRow) -> Option<f64>| over(&rows, f);
    let infinite = over(&DriveRow::infinite);
    if args.json {
        print_json(&rows, most, infinite)?;
        return Ok(0);
    }
    println!(
        "{:<36} {:>7} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "drive (first recording)",
        "drivers",
        "frames",
        "CC 1",
        "CC all",
        "NSS 1",
        "NSS all",
        "CC inf"
    );
    let f = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.3}"));
    for r in &rows {
        let k = r.drivers - 1;
        println!(
            "{:<36} {:>7} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8}",
            r.name,
            r.drivers,
            r.frames,
            f(r.curve.cc_mean(1)),
            f(r.curve.cc_mean(k)),
            f(r.curve.nss_mean(1)),
            f(r.curve.nss_mean(k)),
            f(r.infinite())
        );
    }
    println!(
        "over {} drives, mean [95 % t], against the mean map of k other drivers:",
        rows.len()
    );
    for k in 1..=fewest {
        let cc = over(&|r| r.curve.cc_mean(k));
        let nss = over(&|r| r.curve.nss_mean(k));
        let t = |s: Option<gazeflow_stats::Summary>| s.map_or("-".into(), |s| s.text(3));
        println!("  k = {k}: CC {}, NSS {}", t(cc), t(nss));
    }
    let t = infinite.map_or("-".into(), |s| s.text(3));
    println!("  infinitely many (split-half model): CC {t}");
    Ok(0)
}

fn print_json(
    rows: &[DriveRow],
    most: usize,
    infinite: Option<gazeflow_stats::Summary>,
) -> Result<()> {
    for r in rows {
        for k in 1..r.drivers {
            let line = serde_json::json!({"drive": r.name, "drivers": r.drivers,
                "frames": r.frames, "others": k, "cc": r.curve.cc_mean(k),
                "nss": r.curve.nss_mean(k)});
            println!("{line}");
        }
        let line = serde_json::json!({"drive": r.name, "drivers": r.drivers,
            "frames": r.frames, "others": "infinite", "cc": r.infinite()});
        println!("{line}");
    }
    for k in 1..=most {
        let cc = over(rows, &|r| r.curve.cc_mean(k));
        let nss = over(rows, &|r| r.curve.nss_mean(k));
        let drives = cc.as_ref().map_or(0, |s| s.n);
        let line = serde_json::json!({"drive": "all", "others": k, "drives": drives,
            "cc": cc, "nss": nss});
        println!("{line}");
    }
    let line = serde_json::json!({"drive": "all", "others": "infinite", "cc": infinite});
    println!("{}", serde_json::to_string(&line)?);
    Ok(())
}
