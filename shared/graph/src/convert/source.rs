//! Where an input reads from: `NODE/OUTPUT`, or a built-in timer within what a node can be
//! woken at.

use crate::spec::{Source, MAX_TIMER_NS, MIN_TIMER_NS};

/// Why a source does not parse: a hint for the user, which the graph's diagnostics show under
/// the line and key.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SourceError(pub String);

/// Parses `node/output` or a built-in timer `gazeflow/timer/UNIT/N` (`dora/timer/...` too).
pub fn parse_source(text: &str) -> Result<Source, SourceError> {
    parse(text).map_err(SourceError)
}

fn parse(text: &str) -> Result<Source, String> {
    let parts: Vec<&str> = text.split('/').collect();
    match parts.as_slice() {
        [ns, "timer", unit, value] if *ns == "gazeflow" || *ns == "dora" => {
            let v: f64 = value
                .parse()
                .ok()
                .filter(|v: &f64| *v > 0.0 && v.is_finite())
                .ok_or_else(|| format!("timer value `{value}` must be a positive number"))?;
            let period_ns = match *unit {
                "hz" => 1e9 / v,
                "secs" => v * 1e9,
                "millis" => v * 1e6,
                "micros" => v * 1e3,
                "nanos" => v,
                other => {
                    return Err(format!(
                        "unknown timer unit `{other}`; use hz, secs, millis, micros or nanos"
                    ))
                }
            };
            if !(MIN_TIMER_NS as f64..=MAX_TIMER_NS as f64).contains(&period_ns.round()) {
                return Err(format!(
                    "a timer period of {} ns is outside {} us to {} h, what a node can be woken at",
                    period_ns,
                    MIN_TIMER_NS / 1_000,
                    MAX_TIMER_NS / 3_600_000_000_000
                ));
            }
            Ok(Source::Timer {
                period_ns: period_ns.round() as u64,
            })
        }
        [node, output] if !node.is_empty() && !output.is_empty() => Ok(Source::Node {
            node: node.to_string(),
            output: output.to_string(),
        }),
        _ => Err(
            "write NODE/OUTPUT (e.g. `camera/frame`) or a timer such as `gazeflow/timer/hz/30`"
                .into(),
        ),
    }
}
