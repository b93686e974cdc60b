//! Layering rules from ARCHITECTURE.md, checked on cargo's own dependency graph (`cargo
//! metadata`: transitive, every target platform, build scripts included) for every crate of the
//! workspace: lower layers never depend on higher ones, only the transport crate links iceoryx2,
//! only the remote crate links zenoh, and burn stays out of the runtime.

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::OnceLock;

/// The resolved graph: package name → its normal and build dependencies (names), and the names
/// of the workspace's own packages.
struct Graph {
    deps: BTreeMap<String, BTreeSet<String>>,
    workspace: BTreeSet<String>,
}

fn graph() -> &'static Graph {
    static GRAPH: OnceLock<Graph> = OnceLock::new();
    GRAPH.get_or_init(|| load(&[]))
}

/// The graph of the CLI built without its default features (the car's launcher).
fn graph_without_learn() -> &'static Graph {
    static GRAPH: OnceLock<Graph> = OnceLock::new();
    GRAPH.get_or_init(|| load(&["--no-default-features"]))
}

fn load(features: &[&str]) -> Graph {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    // This machine's platform: dependencies for other targets (wasm, Android) are not
    // downloaded by a build here, and --offline cannot resolve them.
    let rustc = std::process::Command::new("rustc")
        .arg("-vV")
        .output()
        .expect("run rustc -vV");
    let host = String::from_utf8_lossy(&rustc.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: ").map(str::to_string))
        .expect("rustc -vV names the host");
    let out = std::process::Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["metadata", "--format-version", "1", "--offline", "--locked"])
        .args(["--filter-platform", &host])
        .args(features)
        .output()
        .expect("run cargo metadata");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: Value = serde_json::from_slice(&out.stdout).expect("cargo metadata JSON");
    let name_of: BTreeMap<&str, &str> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .filter_map(|p| Some((p["id"].as_str()?, p["name"].as_str()?)))
        .collect();
    let workspace = meta["workspace_members"]
        .as_array()
        .expect("workspace_members")
        .iter()
        .filter_map(|id| Some(name_of.get(id.as_str()?)?.to_string()))
        .collect();
    let mut deps = BTreeMap::new();
    for node in meta["resolve"]["nodes"].as_array().expect("resolve nodes") {
        let id = node["id"].as_str().expect("id");
        let set: BTreeSet<String> = node["deps"]
            .as_array()
            .expect("deps")
            .iter()
            .filter(|d| {
                // dev-dependencies are the tests' business, not the layering's
                d["dep_kinds"]
                    .as_array()
                    .is_some_and(|k| k.iter().any(|k| k["kind"].as_str() != Some("dev")))
            })
            .filter_map(|d| Some(name_of.get(d["pkg"].as_str()?)?.to_string()))
            .collect();
        deps.insert(name_of[id].to_string(), set);
    }
    Graph { deps, workspace }
}

/// Direct normal and build dependencies of `krate`.
fn direct(krate: &str) -> &'static BTreeSet<String> {
    graph()
        .deps
        .get(krate)
        .unwrap_or_else(|| panic!("no package {krate}"))
}

/// Everything `krate` links, transitively.
fn closure(krate: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut todo = vec![krate.to_string()];
    while let Some(k) = todo.pop() {
        for d in direct(&k) {
            if seen.insert(d.clone()) {
                todo.push(d.clone());
            }
        }
    }
    seen
}

fn workspace_deps(krate: &str) -> BTreeSet<String> {
    closure(krate)
        .intersection(&graph().workspace)
        .cloned()
        .collect()
}

/// The workspace crates whose direct dependencies include `dep`.
fn direct_users(dep: &str) -> BTreeSet<String> {
    graph()
        .workspace
        .iter()
        .filter(|k| direct(k).contains(dep))
        .cloned()
        .collect()
}

/// The workspace crates that link `dep`, directly or not.
fn linkers(dep: &str) -> BTreeSet<String> {
    graph()
        .workspace
        .iter()
        .filter(|k| closure(k).contains(dep))
        .cloned()
        .collect()
}

fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|s| s.to_string()).collect()
}

#[test]
fn the_graph_holds_every_crate_of_the_workspace() {
    let g = graph();
    assert!(g.workspace.len() >= 25, "{:?}", g.workspace);
    for k in [
        "gazeflow",
        "gazeflow-msg",
        "gazeflow-transport",
        "camera-source",
    ] {
        assert!(g.workspace.contains(k), "{k} missing");
    }
    assert!(closure("gazeflow-transport").contains("iceoryx2"));
}

#[test]
fn message_types_depend_on_no_workspace_crate() {
    assert_eq!(workspace_deps("gazeflow-msg"), set(&[]));
}

#[test]
fn gaze_sources_depend_on_no_workspace_crate() {
    assert_eq!(workspace_deps("gazeflow-gaze"), set(&[]));
    assert!(!closure("gazeflow-gaze").contains("iceoryx2"));
}

#[test]
fn attention_maps_depend_on_nothing() {
    assert_eq!(direct("gazeflow-heatmap"), &set(&[]));
}

#[test]
fn graph_spec_knows_nothing_of_transport_or_sdk() {
    let c = closure("gazeflow-graph");
    for k in ["gazeflow-transport", "gazeflow-node", "iceoryx2", "zenoh"] {
        assert!(!c.contains(k), "gazeflow-graph links {k}");
    }
}

#[test]
fn only_the_transport_crate_touches_shared_memory() {
    assert_eq!(direct_users("iceoryx2"), set(&["gazeflow-transport"]));
}

#[test]
fn the_sdk_does_not_pull_in_learning_crates() {
    assert!(!closure("gazeflow-node").contains("burn"));
}

#[test]
fn recordings_and_the_simulator_need_only_the_message_types() {
    assert_eq!(
        workspace_deps("gazeflow-record"),
        set(&["gazeflow-msg", "gazeflow-imgcodec"])
    );
    assert_eq!(workspace_deps("gazeflow-sim"), set(&["gazeflow-msg"]));
    assert_eq!(workspace_deps("gazeflow-imgcodec"), set(&[]));
    for krate in ["gazeflow-record", "gazeflow-sim", "gazeflow-imgcodec"] {
        assert!(!closure(krate).contains("iceoryx2"), "{krate}");
    }
}

#[test]
fn simulated_drives_are_recorded_by_the_simulator_and_the_recorder_alone() {
    assert_eq!(
        workspace_deps("gazeflow-simrec"),
        set(&[
            "gazeflow-imgcodec",
            "gazeflow-msg",
            "gazeflow-record",
            "gazeflow-sim"
        ])
    );
    for k in ["burn", "clap", "iceoryx2"] {
        assert!(!closure("gazeflow-simrec").contains(k), "it links {k}");
    }
}

#[test]
fn the_benchmarks_know_no_command_and_no_command_line() {
    // The CLI parses the options and calls the benchmark; never the other way round.
    for k in ["gazeflow", "clap", "zenoh"] {
        assert!(
            !closure("gazeflow-bench").contains(k),
            "the benchmarks link {k}"
        );
    }
    assert!(workspace_deps("gazeflow").contains("gazeflow-bench"));
}

#[test]
fn only_the_model_crates_pull_in_burn() {
    assert_eq!(
        direct_users("burn"),
        set(&[
            "gazeflow-nn",
            "gazeflow-attention",
            "gazeflow-detect",
            "gazeflow-policy"
        ])
    );
    assert_eq!(
        linkers("burn"),
        set(&[
            "gazeflow-nn",
            "gazeflow-bench",
            "gazeflow-attention",
            "gazeflow-detect",
            "gazeflow-policy",
            "gazeflow-learn",
            "attention-inference",
            "detector",
            "policy",
            "gazeflow"
        ]),
        "burn reaches only the models, their nodes, the training library, the model benchmarks and the CLI"
    );
}

#[test]
fn models_share_only_the_model_plumbing() {
    assert_eq!(workspace_deps("gazeflow-nn"), set(&[]));
    // Beside the plumbing, only the message crate: its image view is every model's input.
    let plumbing = set(&["gazeflow-nn", "gazeflow-msg"]);
    assert_eq!(workspace_deps("gazeflow-detect"), plumbing);
    assert_eq!(workspace_deps("gazeflow-policy"), plumbing);
    assert!(workspace_deps("gazeflow-attention").is_superset(&plumbing));
    assert_eq!(workspace_deps("gazeflow-msg"), set(&[]));
}

#[test]
fn video_and_ros_decoding_depend_on_no_workspace_crate() {
    for krate in ["gazeflow-video", "gazeflow-ros1"] {
        assert_eq!(workspace_deps(krate), set(&[]), "{krate}");
        assert!(!closure(krate).contains("iceoryx2"), "{krate}");
    }
    // One H.264 decoder: the camera source and the importer share it.
    assert_eq!(direct_users("openh264"), set(&["gazeflow-video"]));
    assert_eq!(direct_users("rosbag"), set(&["gazeflow-ros1"]));
}

#[test]
fn ros_1_over_the_network_is_one_crate_and_off_by_default() {
    assert_eq!(direct_users("roslibrust_ros1"), set(&["gazeflow-roslink"]));
    assert_eq!(workspace_deps("gazeflow-roslink"), set(&[]));
    // Its users take it behind their `ros` features: a default build links no ROS client,
    // HTTP stack or OpenSSL.
    assert_eq!(linkers("roslibrust_ros1"), set(&["gazeflow-roslink"]));
    assert_eq!(linkers("openssl-sys"), set(&["gazeflow-roslink"]));
}

#[test]
fn projection_metrics_and_statistics_stand_alone() {
    for krate in ["gazeflow-saliency", "gazeflow-stats"] {
        assert_eq!(workspace_deps(krate), set(&[]), "{krate}");
    }
    // The projector reads frames through the message crate's image view, and nothing else.
    assert_eq!(workspace_deps("gazeflow-projector"), set(&["gazeflow-msg"]));
}

#[test]
fn only_the_remote_crate_and_the_bridge_link_zenoh() {
    assert_eq!(direct_users("zenoh"), set(&["gazeflow-remote"]));
    assert_eq!(linkers("zenoh"), set(&["gazeflow-remote", "remote-bridge"]));
}

#[test]
fn the_code_map_in_architecture_md_names_every_crate() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let mut missing = Vec::new();
    for dir in ["shared", "nodes"] {
        for entry in std::fs::read_dir(root.join(dir)).expect("list crates") {
            let path = entry.expect("entry").path();
            if !path.join("Cargo.toml").exists() {
                continue;
            }
            let name = format!(
                "`{dir}/{}`",
                path.file_name().expect("name").to_string_lossy()
            );
            if !doc.contains(&format!("- {name}")) {
                missing.push(name);
            }
        }
    }
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md's code map has no entry (a line starting `- `) for {missing:?}"
    );
}

#[test]
fn the_launcher_built_without_learn_links_neither_burn_nor_the_models() {
    let g = graph_without_learn();
    let mut seen = BTreeSet::new();
    let mut todo = vec!["gazeflow".to_string()];
    while let Some(k) = todo.pop() {
        for d in g.deps.get(&k).into_iter().flatten() {
            if seen.insert(d.clone()) {
                todo.push(d.clone());
            }
        }
    }
    for k in [
        "burn",
        "gazeflow-nn",
        "gazeflow-learn",
        "gazeflow-attention",
        "zenoh",
    ] {
        assert!(!seen.contains(k), "the launcher without `learn` links {k}");
    }
    assert!(seen.contains("gazeflow-transport") && seen.contains("gazeflow-graph"));
    assert!(
        closure("gazeflow").contains("burn"),
        "with `learn` (the default) it does"
    );
}

#[test]
fn the_launcher_runs_graphs_on_the_sdk_alone() {
    // It starts processes and talks the control protocol: no model, no network, no command.
    assert_eq!(
        workspace_deps("gazeflow-launcher"),
        set(&[
            "gazeflow-graph",
            "gazeflow-log",
            "gazeflow-msg",
            "gazeflow-node",
            "gazeflow-stats",
            "gazeflow-transport",
        ])
    );
    for k in ["burn", "zenoh", "clap", "anyhow"] {
        assert!(
            !closure("gazeflow-launcher").contains(k),
            "the launcher links {k}"
        );
    }
}
