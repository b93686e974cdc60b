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
pub mod source;
pub mod spec;
pub mod yaml;
pub mod zenoh_config;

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

    /// `FILE: N error(s)` per file that has errors (an overlay's count under its own name).
    pub fn error_totals(&self, diags: &[Diagnostic]) -> String {
        let mut per: Vec<(usize, usize)> = Vec::new();
        for d in diags.iter().filter(|d| d.is_error()) {
            match per.iter_mut().find(|(s, _)| *s == d.loc.source) {
                Some((_, n)) => *n += 1,
                None => per.push((d.loc.source, 1)),
            }
        }
        per.iter()
            .map(|(s, n)| {
                let name = self.sources.files.get(*s).map_or("?", |(n, _)| n.as_str());
                format!("{name}: {n} error(s)")
            })
            .collect::<Vec<_>>()
            .join("\n")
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
        match std::fs::read(path) {
            Ok(bytes) => match String::from_utf8(bytes) {
                Ok(t) => texts.push((path.display().to_string(), t)),
                Err(e) => {
                    let name = path.display().to_string();
                    let d = yaml::utf8_error(e.as_bytes(), e.utf8_error().valid_up_to(), &name);
                    let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
                    let idx = sources.add(name, text);
                    diagnostics.push(d.at_source(idx));
                    return Loaded {
                        graph: None,
                        diagnostics,
                        sources,
                    };
                }
            },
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
        // CR-only and CRLF files: one line break, so lines are counted and quoted alike.
        let text = yaml::normalize_newlines(text);
        let idx = sources.add(name.clone(), text.clone());
        match yaml::parse(idx, &text) {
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
