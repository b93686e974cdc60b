//! Building the workspace nodes a graph needs, with cargo, before they start.

use crate::{LaunchError, Result};
use std::path::Path;
use std::process::Command;

/// The `cargo` arguments that build every binary of the workspace, the launcher's own included
/// (the benchmarks that start graphs of their own).
pub const NODE_BUILD_ARGS: &[&str] = &["build", "--workspace", "--bins"];

/// The `cargo` arguments that build the binaries `bins` and nothing else.
///
/// `--bin`, never `-p`: without `-p` cargo selects the default members (every package of the
/// workspace) and unifies dependency features over all of them, exactly as `cargo run` and
/// `cargo test --workspace` do, so burn and iceoryx2 stay on the same artefacts; `--bin` then
/// compiles only what these binaries link (a graph without a remote bridge compiles no zenoh,
/// which is half of the first run's node build). `-p` per graph would resolve features over
/// that graph's packages alone and compile burn a second time.
pub fn build_args(bins: &[String]) -> Vec<String> {
    let mut args = vec!["build".to_string()];
    for b in bins {
        args.push("--bin".into());
        args.push(b.clone());
    }
    args
}

/// The environment variable naming extra cargo features for the node binaries (e.g.
/// `gazeflow-nn/wgpu` for the GPU backend). Build the CLI with the same `--features`, or burn
/// compiles twice.
pub const FEATURES_VAR: &str = "GAZEFLOW_FEATURES";

/// The `--features` arguments from [`FEATURES_VAR`], none when it is unset or empty.
pub fn feature_args() -> Vec<String> {
    match std::env::var(FEATURES_VAR) {
        Ok(f) if !f.trim().is_empty() => vec!["--features".into(), f.trim().to_string()],
        _ => Vec::new(),
    }
}

/// Variables cargo sets for the program it runs (`cargo run`, a test), describing that one
/// package. A nested cargo must not inherit them: build scripts that track one (ring's tracks
/// `CARGO_MANIFEST_DIR`) would see a changed environment and rebuild, with everything above
/// them (rustls, zenoh), on every switch between a plain build and a nested one.
fn is_per_package(name: &str) -> bool {
    const EXACT: [&str; 7] = [
        "CARGO_MANIFEST_DIR",
        "CARGO_MANIFEST_PATH",
        "CARGO_CRATE_NAME",
        "CARGO_BIN_NAME",
        "CARGO_PRIMARY_PACKAGE",
        "CARGO_TARGET_TMPDIR",
        "OUT_DIR",
    ];
    EXACT.contains(&name) || name.starts_with("CARGO_PKG_") || name.starts_with("CARGO_BIN_EXE_")
}

/// `cargo` (the one that runs us, if any) without the per-package variables of the program
/// cargo started (see [`is_per_package`]).
pub fn cargo_command() -> Command {
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    for (name, _) in std::env::vars_os() {
        if name.to_str().is_some_and(is_per_package) {
            cmd.env_remove(&name);
        }
    }
    cmd
}

/// The cargo profile binaries are built with: the launcher's own, unless overridden.
pub fn default_profile() -> &'static str {
    if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    }
}

/// Builds the graph's workspace binaries `crates` (cargo itself skips what is fresh), with the
/// features of the whole workspace (see [`build_args`]), so every graph, and a node swapped in
/// at run time, stays on the same artefacts.
pub fn build(workspace: &Path, crates: &[String], profile: &str) -> Result<()> {
    if crates.is_empty() {
        return Ok(());
    }
    let mut cmd = cargo_command();
    // Not `--quiet`: a first build takes minutes, and cargo's progress is what the user watches.
    cmd.current_dir(workspace)
        .args(build_args(crates))
        .args(feature_args());
    if profile == "release" {
        cmd.arg("--release");
    }
    let status = cmd.status().map_err(crate::error::io(
        "cannot run cargo to build the graph's nodes (use --no-build to start already built binaries)",
    ))?;
    if !status.success() {
        return Err(LaunchError::Build {
            crates: crates.join(", "),
            status,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_graph_builds_its_own_binaries_with_the_workspaces_features() {
        let bins = ["logger".to_string(), "camera-source".to_string()];
        assert_eq!(
            build_args(&bins),
            ["build", "--bin", "logger", "--bin", "camera-source"]
        );
        // Selecting packages would change the feature set and compile burn again.
        for a in build_args(&bins) {
            assert!(!["-p", "--package", "--workspace", "--exclude"].contains(&a.as_str()));
        }
    }

    #[test]
    fn nested_cargo_gets_none_of_the_running_packages_variables() {
        for name in [
            "CARGO_MANIFEST_DIR",
            "CARGO_PKG_NAME",
            "CARGO_BIN_EXE_gazeflow",
            "OUT_DIR",
        ] {
            assert!(is_per_package(name), "{name}");
        }
        for name in [
            "CARGO_HOME",
            "CARGO_TARGET_DIR",
            "CARGO",
            "PATH",
            "GAZEFLOW_FEATURES",
        ] {
            assert!(!is_per_package(name), "{name}");
        }
        // `cargo test` set CARGO_MANIFEST_DIR for this very process: the command drops it.
        assert!(std::env::var_os("CARGO_MANIFEST_DIR").is_some());
        let cmd = cargo_command();
        let removed: Vec<_> = cmd
            .get_envs()
            .filter(|(_, v)| v.is_none())
            .map(|(k, _)| k.to_string_lossy().into_owned())
            .collect();
        assert!(
            removed.iter().any(|k| k == "CARGO_MANIFEST_DIR"),
            "{removed:?}"
        );
    }
}
