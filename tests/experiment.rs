//! `gazeflow experiment brightness --scale ci` end to end: it records its drives in both
//! regimes, runs each regime's curve, trains and evaluates the five arms in each (one cell
//! each), scores the attention maps, writes every result file with per-class rows and paired
//! differences, and a second run finds every cell done; a cell made with another attention
//! model is set aside and run again.

mod common;

use common::*;
use std::time::Duration;

#[test]
fn the_ci_scale_writes_its_cells_table_and_figure_and_resumes() {
    let dir = TestDir::new("experiment-brightness");
    let out = dir.path.join("exp");
    let model = workspace().join("models/attention-small.bpk");
    let args = [
        "experiment",
        "brightness",
        "--scale",
        "ci",
        "--out",
        out.to_str().expect("utf8"),
        "--attention-model",
        model.to_str().expect("utf8"),
    ];
    // The paper regime's curve and one cell first (a curve counts as a cell for `--cells`), as
    // an interrupted run would leave them.
    let mut first = args.to_vec();
    first.extend(["--cells", "2"]);
    let o = run_with_timeout(gazeflow(&dir.path, &first), Duration::from_secs(900));
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("1 of 10 cells done"), "{}", text(&o));
    assert!(out.join("curve-paper.json").exists() && !out.join("curve-ood.json").exists());
    let o = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(900));
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(!t.contains("cell 1/10"), "the done cell ran again: {t}");
    assert!(
        !t.contains("== curve (paper"),
        "the paper curve ran again: {t}"
    );
    let cells: Vec<_> = std::fs::read_dir(out.join("cells"))
        .expect("cells")
        .filter_map(|e| e.ok())
        .collect();
    assert_eq!(cells.len(), 10, "{t}");
    for f in [
        "results.json",
        "results.md",
        "figure.png",
        "figure-ood.png",
        "figure-diff.png",
        "figure-box.png",
        "figure-ood-car.png",
        "figure-diff-car.png",
        "curve-ood.json",
        "attention-paper.json",
        "attention-ood.json",
    ] {
        assert!(out.join(f).exists(), "{f} missing: {t}");
    }
    let md = std::fs::read_to_string(out.join("results.md")).expect("md");
    for name in [
        "| YOLOv7 |",
        "| Att-YOLOv7 w/o Mosaic |",
        "| Oracle-Att w/o Mosaic |",
        "185%",
        "## Regime `ood`: HSV value gain 0",
        "Paired differences",
        "CC with the recorded gaze's map",
        "chosen from a 2-epoch run",
    ] {
        assert!(md.contains(name), "{name}: {md}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).expect("json"))
            .expect("json");
    let rows = json["rows"].as_array().expect("rows");
    // Five arms at six brightness levels in two regimes, each a mean over one seed here.
    let overall: Vec<_> = rows.iter().filter(|r| r["measure"] == "map50_95").collect();
    assert_eq!(overall.len(), 60, "{json}");
    assert!(overall.iter().all(|r| r["value"]["mean"]
        .as_f64()
        .is_some_and(|m| (0.0..=1.0).contains(&m))));
    // The predicted arms are also scored with the map of the unperturbed frame.
    let unperturbed = rows
        .iter()
        .filter(|r| r["measure"] == "unperturbed_map")
        .count();
    assert_eq!(unperturbed, 2 * 2 * 6, "{json}");
    // One seed: differences have a mean but no interval.
    let diffs = json["diffs"].as_array().expect("diffs");
    assert!(
        diffs.iter().any(|d| d["arm"] == "oracle-yolov7-no-mosaic"),
        "{json}"
    );
    assert!(diffs.iter().all(|d| d["diff"]["ci95"].is_null()), "{json}");
    let curve: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("curve-ood.json")).expect("curve"))
            .expect("json");
    assert_eq!(
        curve["map50_95"].as_array().map(Vec::len),
        Some(2),
        "{curve}"
    );
    assert!(md.contains("Predicted maps by `"), "{md}");

    // An Att cell from another attention model: set aside with its own table, run again.
    let cell = out.join("cells/att-yolov7-seed0.json");
    let mut c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cell).expect("cell")).expect("json");
    let current = c["attention_hash"].as_str().expect("hash").to_string();
    assert_eq!(current.len(), 16, "{c}");
    c["attention_hash"] = "00000000000000ff".into();
    std::fs::write(&cell, c.to_string()).expect("write");
    let o = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(900));
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("set aside") && t.contains("cell 8/10"), "{t}");
    assert!(!t.contains("cell 1/10") && !t.contains("cell 10/10"), "{t}");
    let old = out.join("superseded/attention-00000000000000ff");
    assert!(old.join("cells/att-yolov7-seed0.json").exists(), "{t}");
    assert!(old.join("results.md").exists(), "{t}");
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cell).expect("cell")).expect("json");
    assert_eq!(again["attention_hash"].as_str(), Some(current.as_str()));
}
