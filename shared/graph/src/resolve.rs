//! Finding the program behind a node's `path` and the command that starts it (never a shell).

use std::path::{Path, PathBuf};

/// What a node's `path` names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NodeProgram {
    /// A crate in the workspace's `nodes/` folder, built by cargo.
    Workspace {
        /// Crate (and binary) name.
        name: String,
        /// Crate directory (holds `node.yaml`).
        crate_dir: PathBuf,
    },
    /// A file: an executable, or a Python script run with `python3`.
    File(PathBuf),
    /// A program looked up on `PATH`.
    Program(String),
}

/// The workspace holding `nodes/`: searched upwards from `start`, then `GAZEFLOW_WORKSPACE`,
/// then the source tree this binary was built from.
pub fn find_workspace(start: &Path) -> Option<PathBuf> {
    let is_ws = |p: &Path| p.join("Cargo.toml").is_file() && p.join("nodes").is_dir();
    let start = std::fs::canonicalize(start).unwrap_or_else(|_| start.to_path_buf());
    if let Some(p) = start.ancestors().find(|p| is_ws(p)) {
        return Some(p.to_path_buf());
    }
    if let Some(p) = std::env::var_os("GAZEFLOW_WORKSPACE").map(PathBuf::from) {
        if is_ws(&p) {
            return Some(p);
        }
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    is_ws(&built).then(|| std::fs::canonicalize(&built).unwrap_or(built))
}

/// Resolves `path` of a node in a graph whose file lies in `graph_dir`.
pub fn resolve(graph_dir: &Path, workspace: Option<&Path>, path: &str) -> NodeProgram {
    if path.contains('/') || path.starts_with('.') {
        let p = Path::new(path);
        return NodeProgram::File(if p.is_absolute() {
            p.to_path_buf()
        } else {
            graph_dir.join(p)
        });
    }
    if let Some(ws) = workspace {
        let dir = ws.join("nodes").join(path);
        if dir.join("Cargo.toml").is_file() {
            return NodeProgram::Workspace {
                name: path.to_string(),
                crate_dir: dir,
            };
        }
    }
    NodeProgram::Program(path.to_string())
}

/// Where cargo puts binaries of `profile` for `workspace`.
pub fn target_dir(workspace: &Path, profile: &str) -> PathBuf {
    let base = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace.join("target"));
    let base = if base.is_absolute() {
        base
    } else {
        workspace.join(base)
    };
    base.join(profile)
}

impl NodeProgram {
    /// Program and leading arguments to exec, for a workspace built with `profile`.
    pub fn command(&self, workspace: Option<&Path>, profile: &str) -> (PathBuf, Vec<String>) {
        match self {
            NodeProgram::Workspace { name, .. } => {
                let ws = workspace.unwrap_or(Path::new("."));
                (target_dir(ws, profile).join(name), Vec::new())
            }
            NodeProgram::File(p) if p.extension().is_some_and(|e| e == "py") => {
                (PathBuf::from("python3"), vec![p.display().to_string()])
            }
            NodeProgram::File(p) => (p.clone(), Vec::new()),
            NodeProgram::Program(p) => (PathBuf::from(p), Vec::new()),
        }
    }

    /// Whether the program can be found now (workspace nodes count as found: they get built).
    pub fn exists(&self) -> bool {
        match self {
            NodeProgram::Workspace { .. } => true,
            NodeProgram::File(p) => p.is_file(),
            NodeProgram::Program(p) => std::env::var_os("PATH")
                .map(|paths| std::env::split_paths(&paths).any(|d| d.join(p).is_file()))
                .unwrap_or(false),
        }
    }
}
