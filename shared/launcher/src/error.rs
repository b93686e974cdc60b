//! Why a graph could not be run or a launcher not be reached.

/// What went wrong, said so that the user knows what to do.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    /// A file or folder of the run could not be made or used.
    #[error("{what}: {source}")]
    Io {
        /// What was being done (names the path).
        what: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// The graph cannot be placed on the machines its file names.
    #[error(transparent)]
    Placement(#[from] gazeflow_graph::placement::PlanError),
    /// Workspace nodes are used, but no workspace was found to build them in.
    #[error("workspace nodes are used but no workspace with nodes/ was found")]
    NoWorkspace,
    /// cargo could not build the graph's nodes.
    #[error("building nodes {crates} failed ({status})")]
    Build {
        /// The node crates.
        crates: String,
        /// How cargo exited.
        status: std::process::ExitStatus,
    },
    /// The graph runs already (one launcher per graph name).
    #[error("graph `{graph}` is already running (launcher pid {pid}); stop it first, or set another `name:` in the graph file")]
    AlreadyRunning {
        /// Its name.
        graph: String,
        /// The running launcher.
        pid: u32,
    },
    /// The launcher of a graph could not be reached.
    #[error("cannot reach the launcher of graph `{graph}` at {path}: {source}")]
    Unreachable {
        /// The graph.
        graph: String,
        /// Its control socket.
        path: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A bug of the launcher's own (please report it).
    #[error("internal: {0}")]
    Internal(String),
    /// A message of the control protocol could not be written or read.
    #[error("control message: {0}")]
    Json(#[from] serde_json::Error),
}

/// `source` as a [`LaunchError::Io`] of `what`.
pub(crate) fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> LaunchError {
    let what = what.into();
    move |source| LaunchError::Io { what, source }
}
