//! `gazeflow experiment budget --scale ci` end to end: it records its drives, trains and drives
//! both agents at every budget and the two controls (marks on a blank frame, larger marks) at
//! one (one cell each), writes its tables and figures with paired differences per output, and a
//! second run finds every cell done; every cell's MSE is in the same units.

mod common;

use common::*;
use std::time::Duration;

#[test]
fn the_ci_scale_writes_its_cells_table_and_figures_and_resumes() {
    let dir = TestDir::new("experiment-budget");
    let out = dir.path.join("exp");
    let args = [
        "experiment",
        "budget",
        "--scale",
        "ci",
        "--out",
        out.to_str().expect("utf8"),
    ];
    // A budget the scale does not have is refused before anything runs.
    let mut wrong = args.to_vec();
    wrong.extend(["--budgets", "0.3"]);
    let o = run_with_timeout(gazeflow(&dir.path, &wrong), Duration::from_secs(120));
    assert!(!o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("no cells at budget 0.3"), "{}", text(&o));
    // The first two cells of one budget alone.
    let mut first = args.to_vec();
    first.extend(["--cells", "2", "--budgets", "0.5"]);
    let o = run_with_timeout(gazeflow(&dir.path, &first), Duration::from_secs(900));
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("2 of 14 cells done"), "{}", text(&o));
    let mut names: Vec<String> = std::fs::read_dir(out.join("cells"))
        .expect("cells")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["agent-att-b0.50-seed0.json", "agent-noatt-b0.50-seed0.json"],
        "{}",
        text(&o)
    );
    let o = run_with_timeout(gazeflow(&dir.path, &args), Duration::from_secs(900));
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert_eq!(
        t.matches("== cell").count(),
        12,
        "done cells ran again: {t}"
    );
    let cells: Vec<serde_json::Value> = std::fs::read_dir(out.join("cells"))
        .expect("cells")
        .filter_map(|e| e.ok())
        .map(|e| {
            serde_json::from_str(&std::fs::read_to_string(e.path()).expect("read")).expect("json")
        })
        .collect();
    assert_eq!(cells.len(), 14, "{t}");
    for c in &cells {
        let mse = c["mse_last_k"].as_f64().expect("mse");
        assert!(mse.is_finite() && mse > 0.0, "{c}");
        // The marks-only control sees blank frames: it is not driven.
        if c["agent"] == "agent-marks-only" {
            assert!(c["drive"].is_null(), "{c}");
        } else {
            assert!(c["drive"]["frames"].as_u64() == Some(30), "{c}");
        }
    }
    // The large marks are in the run's configuration.
    let radius = |run: &str| {
        let text =
            std::fs::read_to_string(out.join("runs").join(run).join("last.json")).expect("cfg");
        serde_json::from_str::<serde_json::Value>(&text).expect("json")["mark_style"]["radius"]
            .as_f64()
    };
    assert_eq!(radius("agent-att-r8-b0.50-seed0"), Some(8.0));
    assert_eq!(radius("agent-att-b0.50-seed0"), Some(3.0));
    // Budgets are nested fractions of one pool of 40 examples.
    let examples = |agent: &str, budget: f64| {
        cells
            .iter()
            .find(|c| {
                c["agent"] == agent && (c["budget"].as_f64().unwrap_or(0.0) - budget).abs() < 1e-9
            })
            .and_then(|c| c["examples"].as_u64())
    };
    assert_eq!(examples("agent-att", 0.05), Some(2));
    assert_eq!(examples("agent-noatt", 0.25), Some(10));
    assert_eq!(examples("agent-att", 1.0), Some(40));
    // A DAgger agent: its budget's 20 examples and the 20 frames of its round's drive, which the
    // policy of its behaviour-cloning cell drove on a training track with the expert labelling.
    assert_eq!(examples("agent-att-dagger", 0.5), Some(40));
    assert_eq!(examples("agent-noatt-dagger", 0.5), Some(40));
    let round = out.join("runs/agent-att-dagger-b0.50-seed0/round-1");
    assert!(round.join("drives/seed-411.mcap").exists());
    // One output scaling for every cell: the runs' configurations agree.
    let cfg = |run: &str| {
        let text =
            std::fs::read_to_string(out.join("runs").join(run).join("last.json")).expect("cfg");
        serde_json::from_str::<serde_json::Value>(&text).expect("json")["output"].clone()
    };
    assert_eq!(cfg("agent-att-b0.05-seed0"), cfg("agent-noatt-b1.00-seed0"));
    assert_eq!(
        cfg("agent-att-dagger-b0.50-seed0/round-1"),
        cfg("agent-att-b0.50-seed0"),
        "a round goes on from the weights (and scaling) of the cell before"
    );
    for f in [
        "results.json",
        "results.md",
        "figure.png",
        "figure-outputs.png",
        "figure-drive.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let md = std::fs::read_to_string(out.join("results.md")).expect("md");
    assert!(
        md.contains("| Agent+Att | 0.05 |") && md.contains("| Agent-Att | 1 |"),
        "{md}"
    );
    assert!(
        md.contains("steering MSE (rad²)") && md.contains("paired by seed"),
        "{md}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).expect("json"))
            .expect("json");
    // Both agents at every budget, so a paired difference of each measure at each budget.
    let diffs = json["diffs"].as_array().expect("diffs");
    let main: Vec<_> = diffs
        .iter()
        .filter(|d| d["arm"] == "Agent+Att" && d["baseline"] == "Agent-Att")
        .collect();
    assert_eq!(main.len(), 5 * 6, "{json}");
    assert!(
        main.iter().any(|d| d["measure"] == "off_track_events"),
        "{json}"
    );
    // The DAgger agents are compared with each other and with their behaviour cloning.
    for (arm, base) in [
        ("Agent+Att DAgger", "Agent-Att DAgger"),
        ("Agent+Att DAgger", "Agent+Att"),
    ] {
        assert!(
            diffs.iter().any(|d| d["arm"] == arm
                && d["baseline"] == base
                && d["measure"] == "progress_m"
                && d["budget"] == 0.5),
            "{arm} - {base}: {json}"
        );
    }
    // The marks-only control has no closed-loop measure to compare.
    let marks_only = diffs.iter().filter(|d| d["arm"] == "Marks only").count();
    assert_eq!(marks_only, 3, "{json}");
    let speed = diffs
        .iter()
        .find(|d| d["measure"] == "speed_mse" && d["budget"] == 0.05 && d["arm"] == "Agent+Att")
        .expect("speed at 0.05");
    assert!(
        speed["diff"]["mean"].as_f64().is_some_and(f64::is_finite),
        "{speed}"
    );
}
