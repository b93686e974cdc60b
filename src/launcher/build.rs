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
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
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
