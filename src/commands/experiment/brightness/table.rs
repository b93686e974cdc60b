//! `results.md` and the figures: per regime, the arms' scores with 95 % intervals, per class,
//! the paired differences to the baseline, the kept shares, the unperturbed-map scores, the
//! attention model's maps at each brightness, and the curve the epochs came from.

use super::attention::AttentionScores;
use super::curve::Curve;
use super::results::{find, Diff, Measure, Row};
use super::scale::{Regime, Scale, BRIGHTNESS};
use anyhow::Result;
use gazeflow_plot::{save_grouped_png, Grouped, GroupedSeries};
use std::path::Path;

fn header(first: &str) -> String {
    let mut t = format!("| {first} |");
    for b in BRIGHTNESS {
        t += &format!(" {:.0}% |", b * 100.0);
    }
    t + "\n|---|" + &"---|".repeat(BRIGHTNESS.len()) + "\n"
}

fn cell_text(s: Option<&gazeflow_stats::Summary>) -> String {
    match s {
        Some(s) if s.ci95.is_some() => format!("{} n={}", s.text(3), s.n),
        Some(s) => s.text(3),
        None => "–".into(),
    }
}

/// The arms' `m` over the seeds.
fn measure_table(scale: &Scale, rows: &[Row], regime: Regime, m: Measure) -> String {
    let mut t = header("model");
    for v in &scale.variants {
        let line: Vec<String> = BRIGHTNESS
            .iter()
            .map(|&b| cell_text(find(rows, regime.name(), v, m, b).map(|r| &r.value)))
            .collect();
        if line.iter().all(|c| c == "–") {
            continue;
        }
        t += &format!("| {} | {} |\n", v.name, line.join(" | "));
    }
    t
}

/// Each 4-channel arm minus its baseline; `*` marks an interval that excludes zero.
fn diff_table(scale: &Scale, diffs: &[Diff], regime: Regime) -> String {
    let mut t = header("arm − baseline (measure)");
    for v in scale.variants.iter().filter(|v| v.baseline.is_some()) {
        let measures = Measure::COMPARED.iter().chain(&[Measure::UnperturbedMap]);
        for &m in measures {
            let line: Vec<String> = BRIGHTNESS
                .iter()
                .map(|&b| {
                    diffs
                        .iter()
                        .find(|d| {
                            d.regime == regime.name()
                                && d.arm == v.id
                                && d.measure == m
                                && d.brightness == b
                        })
                        .map_or("–".into(), |d| {
                            let star = if d.diff.sign() != 0 { " *" } else { "" };
                            format!("{}{star}", cell_text(Some(&d.diff)))
                        })
                })
                .collect();
            if line.iter().all(|c| c == "–") {
                continue;
            }
            let what = if m == Measure::UnperturbedMap {
                format!(
                    "{}: map of the frame as recorded − map of the perturbed frame",
                    v.name
                )
            } else {
                let base = scale
                    .variant(v.baseline.unwrap_or_default())
                    .map_or("?", |b| b.name);
                format!("{} − {base} ({})", v.name, m.label())
            };
            t += &format!("| {what} | {} |\n", line.join(" | "));
        }
    }
    t
}

fn attention_table(a: &AttentionScores) -> String {
    let mut t = format!(
        "The attention model's maps on the test drives ({} frames; mean over the drives [95 % interval]):\n\n| brightness | CC with the recorded gaze's map | NSS at the fixations | CC with the map of the frame as recorded |\n|---|---|---|---|\n",
        a.frames
    );
    for r in &a.rows {
        t += &format!(
            "| {:.0}% | {} | {} | {} |\n",
            r.brightness * 100.0,
            r.cc.text(3),
            r.nss.text(2),
            r.cc_to_unperturbed.text(3)
        );
    }
    t
}

fn curve_text(c: &Curve) -> String {
    let vals: Vec<String> = c.map50_95.iter().map(|v| format!("{v:.3}")).collect();
    format!(
        "Epochs: {} a cell, chosen from a {}-epoch run of YOLOv7 w/o Mosaic (seed {}) by {}. Its validation mAP@.5:.95 by epoch: {}.\n",
        c.chosen, c.max_epochs, c.seed, c.rule, vals.join(", ")
    )
}

/// What one regime's section says.
pub struct Section<'a> {
    /// The regime.
    pub regime: Regime,
    /// Its curve, when the scale chooses its epochs from one.
    pub curve: Option<&'a Curve>,
    /// The attention model's maps on its test drives.
    pub attention: Option<&'a AttentionScores>,
}

/// The whole of `results.md`.
pub fn markdown(
    scale: &Scale,
    rows: &[Row],
    diffs: &[Diff],
    cells: usize,
    sections: &[Section],
) -> String {
    let mut t = format!(
        "Brightness experiment, scale `{}`: {cells} cells. Every value is the mean over the seeds with its 95 % t interval and n = seeds; differences are paired by seed, `*` where the interval excludes 0. Scored on the test drives {:?} (one frame in {}).\n",
        scale.name, scale.test_seeds, scale.test_every
    );
    for s in sections {
        let r = s.regime;
        t += &format!(
            "\n## Regime `{}`: HSV value gain {}, {}\n\n",
            r.name(),
            r.hsv_value(),
            if r.fixed_lighting() {
                "one lighting for every drive"
            } else {
                "the simulator's per-drive lighting (±15 %)"
            }
        );
        if let Some(c) = s.curve {
            t += &curve_text(c);
            t += "\n";
        }
        for (title, m) in [
            ("mAP@.5:.95", Measure::Map50_95),
            ("AP@.5:.95 of boxes", Measure::Class(0)),
            ("AP@.5:.95 of cars", Measure::Class(1)),
            (
                "Kept share (mAP@.5:.95 / the same cell's at 100 %)",
                Measure::Kept,
            ),
            (
                "mAP@.5:.95 with the attention map of the frame as recorded",
                Measure::UnperturbedMap,
            ),
        ] {
            let table = measure_table(scale, rows, r, m);
            // A header alone: no cell has the measure (cells made before it existed).
            if table.lines().count() > 2 {
                t += &format!("{title}:\n\n{table}\n");
            }
        }
        t += &format!("Paired differences:\n\n{}\n", diff_table(scale, diffs, r));
        if let Some(a) = s.attention {
            t += &attention_table(a);
        }
    }
    t
}

/// The figures' measures and their files' suffixes: overall, then each class.
const FIGURED: [(Measure, &str); 3] = [
    (Measure::Map50_95, ""),
    (Measure::Class(0), "-box"),
    (Measure::Class(1), "-car"),
];

/// `figure.png` (the paper regime; `figure-ood.png` for the other): arms on the x axis,
/// mAP@.5:.95 with 95 % intervals, one series per brightness, and the same per class
/// (`figure-box.png`, `figure-ood-car.png`, ...); `figure-diff.png` (and `-box`, `-car`):
/// each 4-channel arm's paired difference to its baseline.
pub fn figures(out: &Path, scale: &Scale, rows: &[Row], diffs: &[Diff]) -> Result<()> {
    for (measure, suffix) in FIGURED {
        for &regime in &scale.regimes {
            let stem = match regime {
                Regime::Paper => "figure",
                Regime::Ood => "figure-ood",
            };
            let fig = score_figure(scale, rows, regime, measure);
            save_grouped_png(&fig, (1100, 560), &out.join(format!("{stem}{suffix}.png")))?;
        }
        let fig = diff_figure(scale, diffs, measure);
        // Room for each arm's label under its group ("Att-YOLOv7 w/o Mosaic (paper)").
        let width = (fig.categories.len() as u32 * 230).max(1100);
        save_grouped_png(
            &fig,
            (width, 560),
            &out.join(format!("figure-diff{suffix}.png")),
        )?;
    }
    Ok(())
}

fn score_figure(scale: &Scale, rows: &[Row], regime: Regime, measure: Measure) -> Grouped {
    Grouped {
        title: format!(
            "Detection under brightness changes: {} (scale {}, regime {})",
            measure.label(),
            scale.name,
            regime.name()
        ),
        y_label: format!("{} (test drives), 95 % interval", measure.label()),
        categories: scale.variants.iter().map(|v| v.name.to_string()).collect(),
        series: BRIGHTNESS
            .iter()
            .map(|&b| GroupedSeries {
                name: format!("brightness {:.0}%", b * 100.0),
                values: scale
                    .variants
                    .iter()
                    .map(|v| {
                        find(rows, regime.name(), v, measure, b)
                            .map(|r| (r.value.mean, r.value.half_width()))
                    })
                    .collect(),
            })
            .collect(),
    }
}

fn diff_figure(scale: &Scale, diffs: &[Diff], measure: Measure) -> Grouped {
    let pairs: Vec<(Regime, &super::scale::Variant)> = scale
        .regimes
        .iter()
        .flat_map(|&r| {
            scale
                .variants
                .iter()
                .filter(|v| v.baseline.is_some())
                .map(move |v| (r, v))
        })
        .collect();
    Grouped {
        title: format!(
            "4-channel arm − its 3-channel baseline, paired by seed: {} (scale {})",
            measure.label(),
            scale.name
        ),
        y_label: format!("difference in {}, 95 % interval", measure.label()),
        categories: pairs
            .iter()
            .map(|(r, v)| format!("{} ({})", v.name, r.name()))
            .collect(),
        series: BRIGHTNESS
            .iter()
            .map(|&b| GroupedSeries {
                name: format!("brightness {:.0}%", b * 100.0),
                values: pairs
                    .iter()
                    .map(|(r, v)| {
                        diffs
                            .iter()
                            .find(|d| {
                                d.regime == r.name()
                                    && d.arm == v.id
                                    && d.measure == measure
                                    && d.brightness == b
                            })
                            .map(|d| (d.diff.mean, d.diff.half_width()))
                    })
                    .collect(),
            })
            .collect(),
    }
}
