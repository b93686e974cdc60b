//! Building the workspace nodes a graph needs, with cargo, before they start.

use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::Command;

/// The `cargo` arguments that build every binary of the workspace, the launcher's own included.
///
/// The package set must be the whole workspace: cargo unifies features over the packages it
/// builds, and `cargo run` (every package is a default member) and `cargo test --workspace`
/// resolve over all of them. Leaving the `gazeflow` package out would compile burn and zenoh a
/// second time with another feature set; with it, they are fresh and only node crates build.
pub const NODE_BUILD_ARGS: &[&str] = &["build", "--workspace", "--bins"];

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

/// Builds the workspace's node binaries so that `crates` are up to date (cargo itself skips
/// what is fresh).
///
/// Always every node binary, never `-p` per graph: cargo unifies dependency features over the
/// packages it builds, so each graph's own subset would compile iceoryx2 and burn again with
/// another feature set. One fixed set keeps every graph, and a node swapped in at run time,
/// on the same artefacts.
pub fn build(workspace: &Path, crates: &[String], profile: &str) -> Result<()> {
    if crates.is_empty() {
        return Ok(());
    }
    let mut cmd = cargo_command();
    // Not `--quiet`: a first build takes minutes, and cargo's progress is what the user watches.
    cmd.current_dir(workspace)
        .args(NODE_BUILD_ARGS)
        .args(feature_args());
    if profile == "release" {
        cmd.arg("--release");
    }
    let status = cmd.status().with_context(|| "cannot run cargo to build the graph's nodes (use --no-build to start already built binaries)")?;
    if !status.success() {
        bail!("building nodes {} failed ({status})", crates.join(", "));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
