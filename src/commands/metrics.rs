//! `gazeflow metrics`: KLD, CC, NSS and SIM of a predicted map against a recorded one.

use anyhow::{bail, Context, Result};
use gazeflow_saliency::{fixations_of, scores, Map};
use std::path::Path;

fn load(path: &Path, what: &str) -> Result<(usize, usize, Vec<f32>)> {
    let img = image::open(path)
        .with_context(|| format!("cannot read the {what} map {}", path.display()))?
        .to_luma8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    Ok((
        w,
        h,
        img.as_raw().iter().map(|&v| v as f32 / 255.0).collect(),
    ))
}

fn csv_fixations(path: &Path, w: usize, h: usize) -> Result<Vec<(usize, usize)>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read fixations {}", path.display()))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with('x') {
            continue;
        }
        let mut it = line.split([',', ' ', '\t']).filter(|s| !s.is_empty());
        let num = |s: Option<&str>| s.and_then(|v| v.parse::<f64>().ok());
        let (Some(x), Some(y)) = (num(it.next()), num(it.next())) else {
            bail!("{}:{}: expected `x,y`, got `{line}`", path.display(), i + 1);
        };
        if x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < h {
            out.push((x as usize, y as usize));
        }
    }
    Ok(out)
}

/// Prints the metrics; exit code 0.
pub fn metrics(pred: &Path, gt: &Path, fixations: Option<&Path>, json: bool) -> Result<i32> {
    let (pw, ph, p) = load(pred, "predicted")?;
    let (gw, gh, g) = load(gt, "recorded")?;
    let fx = match fixations {
        None => Vec::new(),
        Some(f) if f.extension().is_some_and(|e| e == "csv" || e == "txt") => {
            csv_fixations(f, gw, gh)?
        }
        Some(f) => {
            let (fw, fh, v) = load(f, "fixation")?;
            if (fw, fh) != (gw, gh) {
                bail!(
                    "fixation map {} is {fw}x{fh}, the recorded map {gw}x{gh}",
                    f.display()
                );
            }
            fixations_of(&Map {
                width: fw,
                height: fh,
                values: &v,
            })
        }
    };
    let s = scores(
        &Map {
            width: pw,
            height: ph,
            values: &p,
        },
        &Map {
            width: gw,
            height: gh,
            values: &g,
        },
        &fx,
    )?;
    if json {
        println!("{}", serde_json::to_string(&s)?);
        return Ok(0);
    }
    println!("{:<6} {:>10}", "metric", "value");
    println!("{:<6} {:>10.4}   (lower is better)", "KLD", s.kld);
    println!("{:<6} {:>10.4}", "CC", s.cc);
    match s.nss {
        Some(n) => println!("{:<6} {:>10.4}   ({} fixations)", "NSS", n, fx.len()),
        None => println!("{:<6} {:>10}   (needs --fixations)", "NSS", "-"),
    }
    println!("{:<6} {:>10.4}", "SIM", s.sim);
    Ok(0)
}
