//! Building the workspace nodes a graph needs, with cargo, before they start.

use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::Command;

/// The `cargo` arguments that build every node binary of the workspace (the launcher, the
/// `gazeflow` package itself, is left out: it is the running program).
pub const NODE_BUILD_ARGS: &[&str] = &["build", "--workspace", "--exclude", "gazeflow", "--bins"];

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
    cmd.current_dir(workspace)
        .args(NODE_BUILD_ARGS)
        .arg("--quiet");
    if profile == "release" {
        cmd.arg("--release");
    }
    let status = cmd.status().with_context(|| "cannot run cargo to build the graph's nodes (use --no-build to start already built binaries)")?;
    if !status.success() {
        bail!("building nodes {} failed ({status})", crates.join(", "));
    }
    Ok(())
}
