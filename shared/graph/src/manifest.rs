//! What a node says about itself: its ports with their message types and its params.
//!
//! Workspace nodes ship `node.yaml` beside their `Cargo.toml`; any executable (a Python script
//! too) can instead answer `--describe` with the same content as JSON. The checker uses it to
//! reject type mismatches before anything runs.

use gazeflow_msg::MessageKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Manifests per node id, for nodes whose manifest could be had or inferred.
pub type Manifests = std::collections::BTreeMap<String, Manifest>;

/// A node's self-description.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// One line on what the node does.
    #[serde(default)]
    pub description: String,
    /// Inputs by name.
    #[serde(default)]
    pub inputs: BTreeMap<String, PortDecl>,
    /// Outputs by name.
    #[serde(default)]
    pub outputs: BTreeMap<String, PortDecl>,
    /// Params by name.
    #[serde(default)]
    pub params: BTreeMap<String, ParamDecl>,
    /// A recorder (the logger): takes inputs of any name and kind, and when the graph file lists
    /// none, reads every output of every other node (see [`crate::check::wire_recorders`]).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub recorder: bool,
    /// A recorder's queue per input when the graph file sets none: a live view wants the
    /// newest message (2), a logger rides out a slow disk (unset: sized by the kind's bytes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorder_queue: Option<usize>,
}

/// One port.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PortDecl {
    /// Message type name (see [`MessageKind`]).
    #[serde(rename = "type")]
    pub kind: String,
    /// What flows through it.
    #[serde(default)]
    pub doc: String,
    /// Inputs only: whether the graph may leave it unconnected.
    #[serde(default)]
    pub optional: bool,
}

impl PortDecl {
    /// The declared message kind, if valid.
    pub fn message_kind(&self) -> Option<MessageKind> {
        self.kind.parse().ok()
    }
}

/// Value types a param can have.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ParamType {
    /// Whole number.
    Int,
    /// Any number.
    Float,
    /// true / false.
    Bool,
    /// Text.
    String,
    /// A list.
    List,
    /// A mapping.
    Map,
    /// Anything.
    Any,
}

impl ParamType {
    /// Whether `v` is of this type.
    pub fn admits(self, v: &serde_json::Value) -> bool {
        use serde_json::Value;
        match self {
            ParamType::Int => v.is_i64() || v.is_u64(),
            ParamType::Float => v.is_number(),
            ParamType::Bool => v.is_boolean(),
            ParamType::String => v.is_string(),
            ParamType::List => v.is_array(),
            ParamType::Map => matches!(v, Value::Object(_)),
            ParamType::Any => true,
        }
    }
}

/// One param.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParamDecl {
    /// Its type.
    #[serde(rename = "type")]
    pub ty: ParamType,
    /// Value when the graph does not set it.
    #[serde(default)]
    pub default: Option<serde_json::Value>,
    /// What it does, with its unit.
    #[serde(default)]
    pub doc: String,
    /// For a string with a fixed set of meanings: the values the node understands, so the
    /// checker rejects a typo before the run instead of the node at start.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub values: Vec<String>,
}

/// Why a manifest could not be had.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    /// Reading the file failed.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The content is not a valid manifest.
    #[error("{path} is not a valid node manifest: {reason}")]
    Invalid {
        /// Where it came from.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// `--describe` failed.
    #[error("`{program} --describe` failed: {reason}")]
    Describe {
        /// The program.
        program: String,
        /// What happened.
        reason: String,
    },
}

impl Manifest {
    /// Parses manifest YAML (or JSON, which is YAML).
    pub fn from_yaml(origin: &str, text: &str) -> Result<Self, ManifestError> {
        let invalid = |reason: String| ManifestError::Invalid {
            path: origin.to_string(),
            reason,
        };
        let tree = marked_yaml::parse_yaml(0, text).map_err(|e| invalid(e.to_string()))?;
        let m: Manifest = serde_json::from_value(crate::convert::to_json(&tree))
            .map_err(|e| invalid(e.to_string()))?;
        for (name, p) in m.inputs.iter().chain(m.outputs.iter()) {
            if p.message_kind().is_none() {
                return Err(invalid(format!(
                    "port `{name}` has unknown type `{}`",
                    p.kind
                )));
            }
        }
        Ok(m)
    }

    /// Reads a `node.yaml`.
    pub fn from_file(path: &Path) -> Result<Self, ManifestError> {
        let text = std::fs::read_to_string(path).map_err(|source| ManifestError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_yaml(&path.display().to_string(), &text)
    }

    /// Asks a program for its manifest with `--describe` (10 s limit).
    pub fn describe(program: &str, args: &[String]) -> Result<Self, ManifestError> {
        let fail = |reason: String| ManifestError::Describe {
            program: program.to_string(),
            reason,
        };
        let mut child = Command::new(program)
            .args(args)
            .arg("--describe")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .env_remove("GAZEFLOW_NODE_CONFIG")
            .spawn()
            .map_err(|e| fail(e.to_string()))?;
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            match child.try_wait() {
                Ok(Some(_)) => break,
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(20))
                }
                Ok(None) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Err(fail("no answer within 10 s".into()));
                }
                Err(e) => return Err(fail(e.to_string())),
            }
        }
        let out = child.wait_with_output().map_err(|e| fail(e.to_string()))?;
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            return Err(fail(format!("{} {}", out.status, err.trim())));
        }
        Self::from_yaml(program, &String::from_utf8_lossy(&out.stdout))
    }

    /// The params with defaults applied to the graph's values.
    pub fn resolve_params(
        &self,
        given: &serde_json::Map<String, serde_json::Value>,
    ) -> serde_json::Map<String, serde_json::Value> {
        let mut out = serde_json::Map::new();
        for (k, decl) in &self.params {
            if let Some(d) = &decl.default {
                out.insert(k.clone(), d.clone());
            }
        }
        for (k, v) in given {
            out.insert(k.clone(), v.clone());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_rejects() {
        let m = Manifest::from_yaml(
            "t",
            "description: x\noutputs:\n  frame: {type: frame}\nparams:\n  fps: {type: float, default: 30}\n",
        )
        .expect("valid");
        assert_eq!(m.outputs["frame"].message_kind(), Some(MessageKind::Frame));
        assert!(m.params["fps"].ty.admits(&serde_json::json!(30)));
        assert!(!ParamType::Int.admits(&serde_json::json!(1.5)));
        assert!(Manifest::from_yaml("t", "outputs:\n  a: {type: image}\n").is_err());
        assert!(Manifest::from_yaml("t", "outputz: {}\n").is_err());
    }
}
