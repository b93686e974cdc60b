//! Diagnostics that point at a file, line and column and say how to fix the problem.

use std::fmt;

/// A position in one of the files that make up a graph (base file, overlays, `--set`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Loc {
    /// Index into [`Sources`].
    pub source: usize,
    /// 1-based line; 0 when unknown.
    pub line: usize,
    /// 1-based column; 0 when unknown.
    pub column: usize,
}

impl Loc {
    /// The start of a marked-yaml span.
    pub fn of(span: &marked_yaml::Span) -> Self {
        span.start()
            .map(|m| Loc {
                source: m.source(),
                line: m.line(),
                column: m.column(),
            })
            .unwrap_or_default()
    }
}

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// The graph cannot run.
    Error,
    /// The graph runs, but something is likely wrong or unchecked.
    Warning,
}

/// One finding about a graph file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Where.
    pub loc: Loc,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub help: Option<String>,
}

impl Diagnostic {
    /// An error at `loc`.
    pub fn error(loc: Loc, message: impl Into<String>) -> Self {
        Self {
            severity: Severity::Error,
            loc,
            message: message.into(),
            help: None,
        }
    }

    /// A warning at `loc`.
    pub fn warning(loc: Loc, message: impl Into<String>) -> Self {
        Self {
            severity: Severity::Warning,
            ..Self::error(loc, message)
        }
    }

    /// The same finding in source `source` (made before the source was registered).
    pub fn at_source(mut self, source: usize) -> Self {
        self.loc.source = source;
        self
    }

    /// Adds a hint on how to fix it.
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// Whether this stops the graph from running.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// The texts a graph was read from, so diagnostics can quote the offending line.
#[derive(Debug, Clone, Default)]
pub struct Sources {
    /// (display name, text) per source index.
    pub files: Vec<(String, String)>,
}

impl Sources {
    /// Adds a source and returns its index.
    pub fn add(&mut self, name: impl Into<String>, text: impl Into<String>) -> usize {
        self.files.push((name.into(), text.into()));
        self.files.len() - 1
    }

    /// Renders a diagnostic like a compiler does: headline, location, quoted line, help.
    pub fn render(&self, d: &Diagnostic) -> String {
        let mut out = String::new();
        let level = match d.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        out.push_str(&format!("{level}: {}\n", d.message));
        if let Some((name, text)) = self.files.get(d.loc.source) {
            out.push_str(&format!("  --> {name}:{}:{}\n", d.loc.line, d.loc.column));
            if let Some(line) = d.loc.line.checked_sub(1).and_then(|i| text.lines().nth(i)) {
                let gutter = d.loc.line.to_string();
                let pad = " ".repeat(gutter.len());
                out.push_str(&format!("{pad} |\n{gutter} | {line}\n"));
                let caret = " ".repeat(d.loc.column.saturating_sub(1));
                out.push_str(&format!("{pad} | {caret}^\n"));
            }
        }
        if let Some(help) = &d.help {
            out.push_str(&format!("  = help: {help}\n"));
        }
        out
    }

    /// `file:line:column` of a location.
    pub fn locate(&self, loc: Loc) -> String {
        let name = self
            .files
            .get(loc.source)
            .map(|(n, _)| n.as_str())
            .unwrap_or("?");
        format!("{name}:{}:{}", loc.line, loc.column)
    }
}

/// The closest of `candidates` to `word`, if close enough to be a likely typo.
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (edit_distance(word, c), c))
        .filter(|(d, c)| *d <= (c.len().max(word.len()) / 3).max(1))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// Edit distance counting a swap of neighbours as one edit (typos like `cra` for `car`).
fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[a.len()][b.len()]
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.loc.line, self.loc.column, self.message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_close_names_only() {
        assert_eq!(
            did_you_mean("restrat", ["restart", "inputs"]),
            Some("restart")
        );
        assert_eq!(did_you_mean("xyz", ["restart", "inputs"]), None);
    }

    #[test]
    fn render_quotes_the_line() {
        let mut s = Sources::default();
        let i = s.add("g.yaml", "a: 1\nb: 2\n");
        let d = Diagnostic::error(
            Loc {
                source: i,
                line: 2,
                column: 4,
            },
            "bad",
        )
        .help("fix");
        let r = s.render(&d);
        assert!(r.contains("--> g.yaml:2:4"), "{r}");
        assert!(r.contains("2 | b: 2"), "{r}");
        assert!(r.contains("help: fix"), "{r}");
    }
}
