//! Building the workspace nodes a graph needs, with cargo, before they start.

use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::Command;

/// The cargo profile binaries are built with: the launcher's own, unless overridden.
pub fn default_profile() -> &'static str {
    if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    }
}

/// Runs `cargo build` for `crates` in `workspace` (cargo itself skips what is up to date).
pub fn build(workspace: &Path, crates: &[String], profile: &str) -> Result<()> {
    if crates.is_empty() {
        return Ok(());
    }
    let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    cmd.current_dir(workspace).arg("build").arg("--quiet");
    if profile == "release" {
        cmd.arg("--release");
    }
    for c in crates {
        cmd.arg("-p").arg(c);
    }
    let status = cmd.status().with_context(|| "cannot run cargo to build the graph's nodes (use --no-build to start already built binaries)")?;
    if !status.success() {
        bail!("building nodes {} failed ({status})", crates.join(", "));
    }
    Ok(())
}
