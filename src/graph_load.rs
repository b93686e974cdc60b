//! The CLI's graph arguments loaded and checked, their diagnostics on stderr (see
//! `gazeflow_graph::source`).

use crate::cli::GraphArgs;
use gazeflow_graph::check::Manifests;
use gazeflow_graph::source::{to_stderr, GraphSource};
use gazeflow_graph::Graph;

/// Loads and checks; prints every diagnostic; `None` when there were errors.
pub fn load_checked(args: &GraphArgs) -> Option<(Graph, Manifests)> {
    gazeflow_graph::source::load_checked(&args.source(), &mut to_stderr)
}

impl GraphArgs {
    /// The graph these arguments name.
    pub fn source(&self) -> GraphSource {
        GraphSource {
            file: self.file.clone(),
            overlays: self.overlays.clone(),
            sets: self.sets.clone(),
        }
    }
}
