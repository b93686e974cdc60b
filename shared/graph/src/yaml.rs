//! Reading graph files into marked YAML trees and merging overlays and `--set` values.
//!
//! Overlays merge by node id: keys of a node in the overlay replace or extend that node's keys
//! (mappings merge deeply, everything else is replaced); nodes the base lacks are appended.

use crate::diag::{Diagnostic, Loc};
use marked_yaml::types::{MarkedMappingNode, MarkedScalarNode, MarkedSequenceNode};
use marked_yaml::{LoadError, LoaderOptions, Node, Span};

/// Parses one YAML text registered as source `source`. A graph file is one document: a
/// second one after `---` would be silently dropped by the loader, so it is an error.
pub fn parse(source: usize, text: &str) -> Result<Node, Diagnostic> {
    if let Some(line) = second_document(text) {
        return Err(Diagnostic::error(
            Loc {
                source,
                line,
                column: 1,
            },
            "a second YAML document starts here; a graph file holds one",
        )
        .help("remove the `---` line and what follows, or put the other graph in its own file (an overlay is given with -f)"));
    }
    let opts = LoaderOptions::default()
        .error_on_duplicate_keys(true)
        .toplevel_mapping();
    marked_yaml::parse_yaml_with_options(source, text, opts).map_err(|e| load_error(source, e))
}

/// The line of a document marker (`---`) that follows content, if any.
fn second_document(text: &str) -> Option<usize> {
    let mut content = false;
    for (i, line) in text.lines().enumerate() {
        let marker = line == "---" || line.starts_with("--- ") || line.starts_with("---\t");
        if marker && content {
            return Some(i + 1);
        }
        let t = line.trim();
        content |= !marker && !t.is_empty() && !t.starts_with('#') && !t.starts_with('%');
    }
    None
}

/// Turns CRLF and lone CR line breaks into LF.
pub fn normalize_newlines(text: &str) -> String {
    if !text.contains('\r') {
        return text.to_string();
    }
    text.replace("\r\n", "\n").replace('\r', "\n")
}

/// The error for a file that is not UTF-8: the line and byte of the first bad byte.
pub fn utf8_error(bytes: &[u8], valid_up_to: usize, name: &str) -> Diagnostic {
    let before = &bytes[..valid_up_to.min(bytes.len())];
    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let column = valid_up_to - line_start + 1;
    Diagnostic::error(
        Loc {
            source: 0,
            line,
            column,
        },
        format!("{name} is not valid UTF-8: byte {column} of line {line} (offset {valid_up_to})"),
    )
    .help("save the file as UTF-8")
}

fn load_error(source: usize, e: LoadError) -> Diagnostic {
    let at = |m: &marked_yaml::Marker| Loc {
        source,
        line: m.line(),
        column: m.column(),
    };
    match e {
        LoadError::TopLevelMustBeMapping(m) | LoadError::TopLevelMustBeSequence(m) => {
            Diagnostic::error(
                at(&m),
                "a graph file must be a mapping with a `nodes:` list",
            )
        }
        LoadError::UnexpectedAnchor(m) => Diagnostic::error(
            at(&m),
            "YAML anchors and aliases are not supported in graph files",
        )
        .help("write the value out; use an overlay (-f) to share settings"),
        LoadError::MappingKeyMustBeScalar(m) => {
            Diagnostic::error(at(&m), "mapping keys must be plain names")
        }
        LoadError::UnexpectedTag(m) => Diagnostic::error(at(&m), "YAML tags are not supported"),
        LoadError::ScanError(m, err) => {
            Diagnostic::error(at(&m), format!("YAML syntax error: {err}"))
                .help("check indentation and that every `key: value` has a space after the colon")
        }
        LoadError::DuplicateKey(inner) => {
            let first = Loc::of(inner.prev_key.span());
            Diagnostic::error(
                Loc::of(inner.key.span()),
                format!("duplicate key `{}`", inner.key.as_str()),
            )
            .help(format!("it was first set at line {}; keep one", first.line))
        }
    }
}

/// Merges overlay tree `over` into `base`.
pub fn merge(base: &mut Node, over: &Node) {
    let (Some(b), Some(o)) = (base.as_mapping_mut(), over.as_mapping()) else {
        *base = over.clone();
        return;
    };
    for (key, value) in o.iter() {
        if key.as_str() == "nodes" {
            if let (Some(bn), Some(on)) = (
                b.get_mut("nodes").and_then(|n| n.as_sequence_mut()),
                value.as_sequence(),
            ) {
                merge_nodes(bn, on);
                continue;
            }
        }
        merge_key(b, key, value);
    }
}

fn merge_key(base: &mut MarkedMappingNode, key: &MarkedScalarNode, value: &Node) {
    match base.get_mut(key.as_str()) {
        Some(existing) if existing.as_mapping().is_some() && value.as_mapping().is_some() => {
            merge_mapping(existing, value)
        }
        Some(existing) => *existing = value.clone(),
        None => {
            base.insert(key.clone(), value.clone());
        }
    }
}

fn merge_mapping(base: &mut Node, over: &Node) {
    if let (Some(b), Some(o)) = (base.as_mapping_mut(), over.as_mapping()) {
        for (k, v) in o.iter() {
            merge_key(b, k, v);
        }
    }
}

fn node_id(n: &Node) -> Option<&str> {
    n.as_mapping()?.get_scalar("id").map(|s| s.as_str())
}

fn merge_nodes(base: &mut MarkedSequenceNode, over: &MarkedSequenceNode) {
    for o in over.iter() {
        let id = node_id(o);
        match base.iter_mut().find(|b| id.is_some() && node_id(b) == id) {
            Some(b) => merge_mapping(b, o),
            None => base.push(o.clone()),
        }
    }
}

/// Applies one `--set node.key.key=value` override (registered as source `source`).
pub fn apply_set(root: &mut Node, source: usize, text: &str) -> Result<(), Diagnostic> {
    let loc = Loc {
        source,
        line: 1,
        column: 1,
    };
    let Some((path, value)) = text.split_once('=') else {
        return Err(Diagnostic::error(loc, format!("`--set {text}` has no `=`"))
            .help("write --set NODE.KEY=VALUE, e.g. --set camera.params.fps=15"));
    };
    let parts: Vec<&str> = path.split('.').collect();
    if parts.len() < 2 || parts.iter().any(|p| p.is_empty()) {
        return Err(
            Diagnostic::error(loc, format!("`--set {path}` needs NODE.KEY"))
                .help("e.g. --set camera.params.fps=15 or --set camera.path=./my-camera"),
        );
    }
    let value_tree = parse(source, &format!("v: {value}"))?;
    let Some(value_node) = value_tree
        .as_mapping()
        .and_then(|m| m.get_node("v"))
        .cloned()
    else {
        return Err(Diagnostic::error(
            loc,
            format!("`{value}` is not a YAML value"),
        ));
    };
    let nodes = root
        .as_mapping_mut()
        .and_then(|m| m.get_mut("nodes"))
        .and_then(|n| n.as_sequence_mut());
    let known: Vec<String>;
    let target = match nodes {
        Some(seq) => {
            known = seq.iter().filter_map(node_id).map(String::from).collect();
            seq.iter_mut().find(|n| node_id(n) == Some(parts[0]))
        }
        None => {
            known = Vec::new();
            None
        }
    };
    let Some(mut cur) = target else {
        return Err(
            Diagnostic::error(loc, format!("`--set {path}`: no node `{}`", parts[0]))
                .help(format!("nodes in this graph: {}", known.join(", "))),
        );
    };
    for (i, part) in parts[1..].iter().enumerate() {
        let last = i == parts.len() - 2;
        let Some(map) = cur.as_mapping_mut() else {
            return Err(Diagnostic::error(
                loc,
                format!("`--set {path}`: `{part}` is inside a value that is not a mapping"),
            ));
        };
        if last {
            map.insert(MarkedScalarNode::new(Span::new_blank(), *part), value_node);
            return Ok(());
        }
        if map.get(*part).is_none() {
            map.insert(
                MarkedScalarNode::new(Span::new_blank(), *part),
                Node::Mapping(MarkedMappingNode::new_empty(Span::new_blank())),
            );
        }
        cur = match map.get_mut(*part) {
            Some(n) => n,
            None => return Err(Diagnostic::error(loc, "internal: key vanished")),
        };
    }
    Ok(())
}
