//! Burn and zenoh compile once: the builds that `cargo run`, the launcher and `cargo test`
//! make must agree on every dependency's features, or cargo compiles the lot a second time
//! (a dev-dependency that switched on one more feature of `regex-syntax` once cost CI a second
//! 22-minute build of burn and zenoh, and its time limit).

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// Each package (name and version) with the feature sets cargo resolves for it (one per
/// instance: a dependency built for the host and for the target may differ), from `cargo tree`.
fn resolved(edges: &str) -> BTreeMap<String, BTreeSet<String>> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "tree",
            "--workspace",
            "--offline",
            "--locked",
            "--prefix",
            "none",
        ])
        .args(["-e", edges, "-f", "{p}|{f}"])
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let line = line.trim_end_matches(" (*)");
        let Some((pkg, features)) = line.split_once('|') else {
            continue;
        };
        map.entry(pkg.trim().to_string())
            .or_default()
            .insert(features.trim().to_string());
    }
    map
}

#[test]
fn dev_dependencies_change_no_feature_of_a_normal_dependency() {
    // `-e all` resolves with dev-dependencies (what `cargo test --workspace` builds);
    // `-e no-dev` without (what `cargo run` and the launcher build).
    let with_dev = resolved("all");
    let without = resolved("no-dev");
    assert!(
        without.len() > 100,
        "cargo tree listed too little: {}",
        without.len()
    );
    let differing: Vec<String> = without
        .iter()
        .filter(|(pkg, features)| with_dev.get(*pkg) != Some(features))
        .map(|(pkg, features)| {
            format!(
                "{pkg}: without dev-dependencies {features:?}, with them {:?}",
                with_dev.get(pkg)
            )
        })
        .collect();
    assert!(
        differing.is_empty(),
        "a dev-dependency changes the features of normal dependencies, so `cargo test` and the \
         launcher would each compile them (choose the dev-dependency's features to match, or \
         another crate):\n{}",
        differing.join("\n")
    );
}

#[test]
fn the_launcher_builds_the_package_set_cargo_run_resolves() {
    // `cargo run` and the launcher's `cargo build --bin ...` resolve over the default members,
    // the tests' build over `--workspace`: the default members must be every package.
    let manifest = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml"))
        .expect("read Cargo.toml");
    let members = manifest
        .lines()
        .find(|l| l.starts_with("members"))
        .expect("workspace members");
    let default = manifest
        .lines()
        .find(|l| l.starts_with("default-members"))
        .expect("default-members: every package, so `cargo run` unifies like the launcher");
    let list = |l: &str| -> BTreeSet<String> {
        l.split_once('=')
            .map(|(_, v)| v)
            .unwrap_or("")
            .trim()
            .trim_matches(['[', ']'])
            .split(',')
            .map(|s| s.trim().trim_matches('"').to_string())
            .filter(|s| !s.is_empty())
            .collect()
    };
    let mut expected = list(members);
    expected.insert(".".into());
    assert_eq!(list(default), expected);
}
