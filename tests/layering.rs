//! Layering rules from ARCHITECTURE.md, checked on the manifests: lower layers never depend on
//! higher ones, and only the transport crate links iceoryx2.

use std::path::Path;

fn deps(krate: &str) -> String {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(krate)
        .join("Cargo.toml");
    let text = std::fs::read_to_string(&manifest).expect("manifest");
    text.split("[dependencies]")
        .nth(1)
        .unwrap_or("")
        .split("\n[")
        .next()
        .unwrap_or("")
        .to_string()
}

#[test]
fn message_types_depend_on_no_workspace_crate() {
    assert!(
        !deps("shared/msg").contains("gazeflow-"),
        "{}",
        deps("shared/msg")
    );
}

#[test]
fn gaze_sources_depend_on_no_workspace_crate() {
    let d = deps("shared/gaze");
    assert!(!d.contains("gazeflow-") && !d.contains("iceoryx2"), "{d}");
}

#[test]
fn attention_maps_depend_on_nothing() {
    assert!(
        deps("shared/heatmap").trim().is_empty(),
        "{}",
        deps("shared/heatmap")
    );
}

#[test]
fn graph_spec_knows_nothing_of_transport_or_sdk() {
    let d = deps("shared/graph");
    assert!(
        !d.contains("gazeflow-transport")
            && !d.contains("gazeflow-node")
            && !d.contains("iceoryx2"),
        "{d}"
    );
}

#[test]
fn only_the_transport_crate_touches_shared_memory() {
    for krate in [
        "shared/msg",
        "shared/graph",
        "shared/node",
        "nodes/test-pattern",
        "nodes/frame-check",
        "nodes/heatmap-aggregator",
        ".",
    ] {
        assert!(
            !deps(krate).contains("iceoryx2"),
            "{krate} depends on iceoryx2 directly"
        );
    }
    assert!(deps("shared/transport").contains("iceoryx2"));
}

#[test]
fn the_sdk_does_not_pull_in_learning_crates() {
    let d = deps("shared/node");
    assert!(!d.contains("burn"), "{d}");
}

#[test]
fn recordings_and_the_simulator_need_only_the_message_types() {
    for krate in ["shared/record", "shared/sim"] {
        let d = deps(krate);
        let workspace: Vec<&str> = d.lines().filter(|l| l.starts_with("gazeflow-")).collect();
        assert_eq!(workspace, ["gazeflow-msg.workspace = true"], "{krate}: {d}");
        assert!(!d.contains("iceoryx2"), "{krate}: {d}");
    }
}

#[test]
fn only_the_attention_crate_pulls_in_burn() {
    for krate in [
        "shared/node",
        "shared/projector",
        "shared/saliency",
        "shared/heatmap",
        "shared/record",
        "shared/sim",
        "nodes/gaze-projector",
        ".",
    ] {
        assert!(!deps(krate).contains("burn"), "{krate}: {}", deps(krate));
    }
    assert!(deps("shared/attention").contains("burn"));
}

#[test]
fn projection_and_metrics_depend_on_no_workspace_crate() {
    for krate in ["shared/projector", "shared/saliency"] {
        assert!(
            !deps(krate).contains("gazeflow-"),
            "{krate}: {}",
            deps(krate)
        );
    }
}

#[test]
fn only_the_remote_crate_and_the_bridge_link_zenoh() {
    let mut crates: Vec<String> = Vec::new();
    for dir in ["shared", "nodes"] {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
        for entry in std::fs::read_dir(&root).expect("crate folder").flatten() {
            crates.push(format!("{dir}/{}", entry.file_name().to_string_lossy()));
        }
    }
    crates.push(".".into());
    for krate in &crates {
        let linked = deps(krate).contains("zenoh") || deps(krate).contains("gazeflow-remote");
        let allowed = krate == "shared/remote" || krate == "nodes/remote-bridge";
        assert_eq!(linked, allowed, "{krate}: zenoh linked = {linked}");
    }
}
