//! The `dataflow.yaml` graph spec: parsing, overlays, checking and rendering.
//!
//! Depends on `gazeflow-msg` for message type names only; it knows nothing of processes or
//! shared memory. [`load`] reads a base file plus overlays and `--set` values and reports shape
//! errors; [`check::check`] adds the semantic checks against node manifests; [`runtime::plan`]
//! turns a checked graph into the settings each node process receives.

pub mod check;
mod check_remote;
pub mod convert;
pub mod diag;
pub mod manifest;
pub mod placement;
pub mod probe;
pub mod remote;
pub mod render;
pub mod resolve;
pub mod runtime;
pub mod spec;
pub mod yaml;

pub use diag::{Diagnostic, Loc, Severity, Sources};
pub use manifest::Manifest;
pub use spec::*;

use std::path::{Path, PathBuf};

/// A graph as read from its files, with everything found wrong on the way.
#[derive(Debug)]
pub struct Loaded {
    /// The graph, if its shape could be read at all.
    pub graph: Option<Graph>,
    /// Errors and warnings found so far.
    pub diagnostics: Vec<Diagnostic>,
    /// File texts, for rendering diagnostics.
    pub sources: Sources,
}

impl Loaded {
    /// Whether any diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.graph.is_none() || self.diagnostics.iter().any(Diagnostic::is_error)
    }

    /// All diagnostics rendered for a terminal.
    pub fn render(&self) -> String {
        self.diagnostics
            .iter()
            .map(|d| self.sources.render(d))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// Reads graph file `base`, merges `overlays` in order, applies `sets` (`NODE.KEY=VALUE`).
pub fn load(base: &Path, overlays: &[PathBuf], sets: &[String]) -> Loaded {
    let mut texts = Vec::new();
    let mut sources = Sources::default();
    let mut diagnostics = Vec::new();
    for path in std::iter::once(base).chain(overlays.iter().map(PathBuf::as_path)) {
        match std::fs::read_to_string(path) {
            Ok(t) => texts.push((path.display().to_string(), t)),
            Err(e) => {
                let idx = sources.add(path.display().to_string(), "");
                diagnostics.push(Diagnostic::error(
                    Loc {
                        source: idx,
                        line: 0,
                        column: 0,
                    },
                    format!("cannot read {}: {e}", path.display()),
                ));
                return Loaded {
                    graph: None,
                    diagnostics,
                    sources,
                };
            }
        }
    }
    load_texts(base, &texts, sets)
}

/// Like [`load`] for texts already in memory: `texts[0]` is the base, the rest overlays.
pub fn load_texts(base: &Path, texts: &[(String, String)], sets: &[String]) -> Loaded {
    let mut sources = Sources::default();
    let mut diagnostics = Vec::new();
    let mut root: Option<marked_yaml::Node> = None;
    for (name, text) in texts {
        let idx = sources.add(name.clone(), text.clone());
        match yaml::parse(idx, text) {
            Ok(tree) => match &mut root {
                None => root = Some(tree),
                Some(r) => yaml::merge(r, &tree),
            },
            Err(d) => diagnostics.push(d),
        }
    }
    let Some(mut root) = root.filter(|_| diagnostics.is_empty()) else {
        return Loaded {
            graph: None,
            diagnostics,
            sources,
        };
    };
    for set in sets {
        let idx = sources.add(format!("--set {set}"), set.clone());
        if let Err(d) = yaml::apply_set(&mut root, idx, set) {
            diagnostics.push(d);
        }
    }
    let mut conv = convert::Converter { diagnostics };
    let graph = conv.graph(&root, base);
    Loaded {
        graph,
        diagnostics: conv.diagnostics,
        sources,
    }
}
