//! `gazeflow experiment brightness --scale ci` end to end: it records its drives, trains and
//! evaluates the four models (one cell each), writes every result file, and a second run
//! finds every cell done; a cell made with another attention model is set aside and run again.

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
    // One cell first, as an interrupted run would leave it.
    let mut first = args.to_vec();
    first.extend(["--cells", "1"]);
    let o = run_with_timeout(gazeflow(&dir.path, &first), Duration::from_secs(900));
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("1 of 4 cells done"), "{}", text(&o));
    let o = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(900));
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(!t.contains("cell 1/4"), "the done cell ran again: {t}");
    let cells: Vec<_> = std::fs::read_dir(out.join("cells"))
        .expect("cells")
        .filter_map(|e| e.ok())
        .collect();
    assert_eq!(cells.len(), 4, "{t}");
    for f in ["results.json", "results.md", "figure.png"] {
        assert!(out.join(f).exists(), "{f} missing: {t}");
    }
    let md = std::fs::read_to_string(out.join("results.md")).expect("md");
    for name in ["| YOLOv7 |", "| Att-YOLOv7 w/o Mosaic |", "185%"] {
        assert!(md.contains(name), "{md}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).expect("json"))
            .expect("json");
    // Four models at six brightness levels, each a mean over one seed here.
    assert_eq!(json["rows"].as_array().map(Vec::len), Some(24), "{json}");
    assert!(json["rows"][0]["map50_95"]["mean"]
        .as_f64()
        .is_some_and(|m| (0.0..=1.0).contains(&m)));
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
    assert!(t.contains("set aside") && t.contains("cell 3/4"), "{t}");
    assert!(!t.contains("cell 1/4") && !t.contains("cell 4/4"), "{t}");
    let old = out.join("superseded/attention-00000000000000ff");
    assert!(old.join("cells/att-yolov7-seed0.json").exists(), "{t}");
    assert!(old.join("results.md").exists(), "{t}");
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cell).expect("cell")).expect("json");
    assert_eq!(again["attention_hash"].as_str(), Some(current.as_str()));
}
