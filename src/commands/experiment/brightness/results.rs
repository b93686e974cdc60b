//! What the cells add up to, in `results.json`: per regime, arm and brightness the overall
//! mAP, the AP of each class and the kept share (score / score at 100 %), each over the seeds
//! with a 95 % t interval; each 4-channel arm's difference to its 3-channel baseline, paired
//! by seed (same drives, order and augmentation), for the same measures; and for predicted
//! maps the score with the map of the frame as recorded.

use super::cell::Cell;
use super::scale::{Scale, Variant, BRIGHTNESS};
use crate::commands::detector::eval::Scored;
use gazeflow_learn::detection::CLASS_NAMES;
use gazeflow_stats::{paired, Summary};
use serde::{Deserialize, Serialize};

/// A number a cell gives at one brightness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// mAP@.5:.95 over both classes.
    Map50_95,
    /// mAP@.5.
    Map50,
    /// AP@.5:.95 of one class (index into `CLASS_NAMES`).
    Class(usize),
    /// mAP@.5:.95 over the same cell's mAP@.5:.95 at 100 %.
    Kept,
    /// mAP@.5:.95 with the attention map of the frame as recorded.
    UnperturbedMap,
}

impl Measure {
    /// The measures compared between arms.
    pub const COMPARED: [Measure; 4] = [Self::Map50_95, Self::Class(0), Self::Class(1), Self::Kept];

    /// Its name in the tables.
    pub fn label(self) -> String {
        match self {
            Self::Map50_95 => "mAP@.5:.95".into(),
            Self::Map50 => "mAP@.5".into(),
            Self::Class(c) => format!("{} AP@.5:.95", CLASS_NAMES.get(c).unwrap_or(&"?")),
            Self::Kept => "kept share".into(),
            Self::UnperturbedMap => "mAP@.5:.95, map of the frame as recorded".into(),
        }
    }
}

fn at(scores: &[Scored], b: f32) -> Option<&Scored> {
    scores.iter().find(|s| s.brightness == b)
}

/// `m` of `cell` at brightness `b`, if the cell has it.
pub fn value(cell: &Cell, b: f32, m: Measure) -> Option<f64> {
    let s = at(&cell.scores, b)?;
    match m {
        Measure::Map50_95 => Some(s.map.map50_95),
        Measure::Map50 => Some(s.map.map50),
        Measure::Class(c) => s
            .map
            .classes
            .iter()
            .find(|k| k.class == c)
            .map(|k| k.ap50_95),
        Measure::Kept => {
            let base = at(&cell.scores, 1.0)?.map.map50_95;
            (base > 0.0).then(|| s.map.map50_95 / base)
        }
        Measure::UnperturbedMap => at(&cell.scores_unperturbed_map, b).map(|u| u.map.map50_95),
    }
}

/// One measure of one arm at one brightness, over the seeds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// The regime.
    pub regime: String,
    /// The arm's id.
    pub variant: String,
    /// Its name.
    pub model: String,
    /// The factor.
    pub brightness: f32,
    /// What is measured.
    pub measure: Measure,
    /// Over the seeds.
    pub value: Summary,
}

/// A paired difference at one brightness: `arm − baseline` over the seeds both have.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Diff {
    /// The regime.
    pub regime: String,
    /// The 4-channel arm's id.
    pub arm: String,
    /// What it is compared with: its baseline's id, or `itself` for the unperturbed map.
    pub baseline: String,
    /// The factor.
    pub brightness: f32,
    /// What is measured.
    pub measure: Measure,
    /// The seeds' paired differences.
    pub diff: Summary,
}

/// The cells of `regime` and arm `id`, by seed.
fn of<'a>(cells: &'a [Cell], regime: &str, id: &str) -> Vec<&'a Cell> {
    let mut v: Vec<&Cell> = cells
        .iter()
        .filter(|c| c.regime == regime && c.variant == id)
        .collect();
    v.sort_by_key(|c| c.seed);
    v
}

/// Every row of the scale's arms and regimes that some cell has.
pub fn rows(scale: &Scale, cells: &[Cell]) -> Vec<Row> {
    let mut rows = Vec::new();
    let measures = [
        Measure::Map50_95,
        Measure::Map50,
        Measure::Class(0),
        Measure::Class(1),
        Measure::Kept,
        Measure::UnperturbedMap,
    ];
    for regime in &scale.regimes {
        for v in &scale.variants {
            let mine = of(cells, regime.name(), v.id);
            for m in measures {
                for b in BRIGHTNESS {
                    let vals: Vec<f64> = mine.iter().filter_map(|c| value(c, b, m)).collect();
                    if let Some(value) = Summary::of(&vals) {
                        rows.push(Row {
                            regime: regime.name().into(),
                            variant: v.id.into(),
                            model: v.name.into(),
                            brightness: b,
                            measure: m,
                            value,
                        });
                    }
                }
            }
        }
    }
    rows
}

/// The paired differences of `a` and `b` in `m` at `br`, over the seeds both have.
fn paired_cells(a: &[&Cell], b: &[&Cell], br: f32, m: (Measure, Measure)) -> Option<Summary> {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for c in a {
        let Some(d) = b.iter().find(|d| d.seed == c.seed) else {
            continue;
        };
        if let (Some(p), Some(q)) = (value(c, br, m.0), value(d, br, m.1)) {
            x.push(p);
            y.push(q);
        }
    }
    paired(&x, &y)
}

/// Every 4-channel arm against its baseline, and predicted maps against the map of the frame
/// as recorded.
pub fn diffs(scale: &Scale, cells: &[Cell]) -> Vec<Diff> {
    let mut out = Vec::new();
    for regime in &scale.regimes {
        let r = regime.name();
        for v in scale.variants.iter().filter(|v| v.baseline.is_some()) {
            let arm = of(cells, r, v.id);
            let mut push = |baseline: &str, measure: Measure, b: f32, diff: Option<Summary>| {
                if let Some(diff) = diff {
                    out.push(Diff {
                        regime: r.into(),
                        arm: v.id.into(),
                        baseline: baseline.into(),
                        brightness: b,
                        measure,
                        diff,
                    });
                }
            };
            let base_id = v.baseline.unwrap_or_default();
            let base = of(cells, r, base_id);
            for m in Measure::COMPARED {
                for b in BRIGHTNESS {
                    push(base_id, m, b, paired_cells(&arm, &base, b, (m, m)));
                }
            }
            for b in BRIGHTNESS {
                let m = (Measure::UnperturbedMap, Measure::Map50_95);
                push(
                    "itself",
                    Measure::UnperturbedMap,
                    b,
                    paired_cells(&arm, &arm, b, m),
                );
            }
        }
    }
    out
}

/// The row of `v`'s `m` at `b` in `regime`.
pub fn find<'a>(rows: &'a [Row], regime: &str, v: &Variant, m: Measure, b: f32) -> Option<&'a Row> {
    rows.iter()
        .find(|r| r.regime == regime && r.variant == v.id && r.measure == m && r.brightness == b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gazeflow_detect::map::{ClassAp, MeanAp};

    fn scored(b: f32, map: f64, car: f64) -> Scored {
        Scored {
            brightness: b,
            attention: "none".into(),
            frames: 1,
            objects: 1,
            map: MeanAp {
                map50: map,
                map50_95: map,
                classes: vec![ClassAp {
                    class: 1,
                    objects: 1,
                    ap50: car,
                    ap50_95: car,
                }],
            },
        }
    }

    fn cell(variant: &str, seed: u64, dark: f64) -> Cell {
        Cell {
            variant: variant.into(),
            seed,
            scale: "cpu2".into(),
            regime: "ood".into(),
            epochs: Some(3),
            val_map50_95: None,
            attention_model: None,
            attention_hash: None,
            seconds: 1.0,
            scores: vec![scored(1.0, 0.5, 0.6), scored(0.75, dark, dark + 0.1)],
            scores_unperturbed_map: Vec::new(),
        }
    }

    #[test]
    fn differences_pair_the_seeds_and_kept_shares_divide_by_100_percent() {
        let scale = Scale::named("cpu2").expect("cpu2");
        // The attention arm keeps 0.05 more at 75 % on every seed; seed 2 has no baseline.
        let cells = vec![
            cell("yolov7-no-mosaic", 0, 0.30),
            cell("yolov7-no-mosaic", 1, 0.40),
            cell("att-yolov7-no-mosaic", 0, 0.35),
            cell("att-yolov7-no-mosaic", 1, 0.45),
            cell("att-yolov7-no-mosaic", 2, 0.10),
        ];
        let d = diffs(&scale, &cells);
        let map = d
            .iter()
            .find(|d| d.measure == Measure::Map50_95 && d.brightness == 0.75)
            .expect("diff");
        assert_eq!((map.diff.n, map.arm.as_str()), (2, "att-yolov7-no-mosaic"));
        assert!(
            (map.diff.mean - 0.05).abs() < 1e-9 && map.diff.sign() == 1,
            "{map:?}"
        );
        let car = d
            .iter()
            .find(|d| d.measure == Measure::Class(1) && d.brightness == 0.75);
        assert!(car.is_some_and(|c| (c.diff.mean - 0.05).abs() < 1e-9));
        let rows = rows(&scale, &cells);
        let kept = find(&rows, "ood", &scale.variants[0], Measure::Kept, 0.75).expect("kept");
        assert!((kept.value.mean - 0.7).abs() < 1e-9, "{kept:?}");
        // The box class has no ground truth in these cells: no row, rather than a zero.
        assert!(find(&rows, "ood", &scale.variants[0], Measure::Class(0), 0.75).is_none());
        assert!(rows.iter().all(|r| r.regime == "ood"));
    }
}
