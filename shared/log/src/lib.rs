//! Logging for every gazeflow binary, in one place: `tracing` events filtered by `RUST_LOG`
//! (the env filter's syntax, as in dora and ROS 2's Rust nodes), written to stderr as plain
//! lines. Libraries log with `tracing`'s macros and never install anything; a binary calls
//! [`init`] once, first thing.
//!
//! A line is `PREFIX LEVEL message key=value ...`. The CLI prints no level for `info` and words
//! (`warning:`, `error:`) for the others, so a tool's output reads as plain prose; the
//! launcher's own lines, among the nodes' on one console, get the `[gazeflow]` prefix. A node
//! prints its level, and its id as the prefix unless the launcher already puts the id in front
//! of every line it echoes.

use std::fmt;
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::fmt::format::Writer;
use tracing_subscriber::fmt::MakeWriter;
use tracing_subscriber::fmt::{FmtContext, FormatEvent, FormatFields};
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::registry::LookupSpan;
use tracing_subscriber::util::SubscriberInitExt;
use tracing_subscriber::EnvFilter;

/// Set by the launcher in every node's environment: the launcher writes the node id in front
/// of each line, so the node does not repeat it.
pub const PREFIXED_ENV: &str = "GAZEFLOW_LOG_PREFIXED";

/// Dependencies that are loud at `info` and `debug`: they stay at `warn` unless `RUST_LOG`
/// names them.
const QUIET: &[&str] = &[
    "zenoh", "iceoryx2", "wgpu", "naga", "cubecl", "burn", "h2", "tokio", "quinn", "rustls",
];

/// Who is logging: the lines' prefix and whether `info` shows its level.
#[derive(Debug, Clone)]
pub enum Who {
    /// The `gazeflow` CLI: events whose target (module path) starts with one of `prefixed`
    /// get `[gazeflow] ` in front (the launcher's, beside its nodes' lines).
    Cli {
        /// Module paths whose lines carry the prefix.
        prefixed: &'static [&'static str],
    },
    /// A node, by its id from the graph.
    Node(String),
}

/// Installs the process's logger: `RUST_LOG` if set, else `info` (`debug` with `verbose`) for
/// gazeflow's own code and `warn` for the loud dependencies. A second call does nothing.
/// Writing never panics: a closed stderr (a launcher that is gone, `| head`) drops the line.
pub fn init(who: Who, verbose: bool) {
    let filter = match std::env::var("RUST_LOG") {
        Ok(spec) if !spec.trim().is_empty() => {
            EnvFilter::try_new(&spec).unwrap_or_else(|e| {
                let fallback = default_filter(verbose);
                // The logger is not up yet; this is the one line that cannot go through it.
                use std::io::Write;
                let _ = writeln!(
                    std::io::stderr(),
                    "RUST_LOG={spec:?} is not a valid filter ({e}); using {fallback:?}"
                );
                EnvFilter::new(fallback)
            })
        }
        _ => EnvFilter::new(default_filter(verbose)),
    };
    let launched = std::env::var_os(PREFIXED_ENV).is_some();
    let _ = subscriber(&who, launched, filter, std::io::stderr).try_init();
}

/// The logger for `who` writing to `writer`; `launched`: the launcher prefixes the lines.
fn subscriber<W>(
    who: &Who,
    launched: bool,
    filter: EnvFilter,
    writer: W,
) -> impl tracing::Subscriber + Send + Sync
where
    W: for<'w> MakeWriter<'w> + Send + Sync + 'static,
{
    let format = match who {
        Who::Cli { prefixed } => Line {
            prefix: Some("[gazeflow]".to_string()),
            prefixed,
            info_level: false,
        },
        Who::Node(id) => Line {
            prefix: (!launched).then(|| format!("[{id}]")),
            prefixed: &[""],
            info_level: true,
        },
    };
    let layer = tracing_subscriber::fmt::layer()
        .with_writer(writer)
        .event_format(format)
        .log_internal_errors(false);
    tracing_subscriber::registry().with(filter).with(layer)
}

/// The filter used when `RUST_LOG` is not set.
pub fn default_filter(verbose: bool) -> String {
    let mut spec = String::from(if verbose { "debug" } else { "info" });
    for krate in QUIET {
        spec.push_str(&format!(",{krate}=warn"));
    }
    spec
}

/// The line format (see the crate's doc).
struct Line {
    prefix: Option<String>,
    /// Targets the prefix is written for (`""`: all).
    prefixed: &'static [&'static str],
    info_level: bool,
}

impl<S, N> FormatEvent<S, N> for Line
where
    S: Subscriber + for<'a> LookupSpan<'a>,
    N: for<'a> FormatFields<'a> + 'static,
{
    fn format_event(
        &self,
        ctx: &FmtContext<'_, S, N>,
        mut writer: Writer<'_>,
        event: &Event<'_>,
    ) -> fmt::Result {
        let meta = event.metadata();
        if let Some(p) = &self.prefix {
            if self.prefixed.iter().any(|t| meta.target().starts_with(t)) {
                write!(writer, "{p} ")?;
            }
        }
        let level = *meta.level();
        match (level, self.info_level) {
            (Level::INFO, false) => {}
            (Level::WARN, false) => write!(writer, "warning: ")?,
            (Level::ERROR, false) => write!(writer, "error: ")?,
            _ => write!(writer, "{level:>5} ")?,
        }
        // Below info a line says where it comes from, as a developer asking for it wants.
        if level > Level::INFO {
            write!(writer, "{}: ", meta.target())?;
        }
        ctx.field_format().format_fields(writer.by_ref(), event)?;
        writeln!(writer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    #[test]
    fn the_default_filter_keeps_loud_dependencies_at_warn() {
        let spec = default_filter(false);
        assert!(spec.starts_with("info,"), "{spec}");
        assert!(spec.contains("zenoh=warn"), "{spec}");
        assert!(default_filter(true).starts_with("debug,"));
        assert!(EnvFilter::try_new(spec).is_ok());
    }

    /// The lines `who` writes for one event per level, at filter `spec`.
    fn lines(who: Who, launched: bool, spec: &str) -> String {
        #[derive(Clone, Default)]
        struct Buf(Arc<Mutex<Vec<u8>>>);
        impl std::io::Write for Buf {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                self.0.lock().expect("buffer").extend_from_slice(b);
                Ok(b.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let buf = Buf::default();
        let out = buf.clone();
        let sub = subscriber(&who, launched, EnvFilter::new(spec), move || out.clone());
        tracing::subscriber::with_default(sub, || {
            tracing::debug!("fine detail");
            tracing::info!("30 frames");
            tracing::warn!("frame 3 rejected");
            tracing::error!("gave up");
        });
        let bytes = buf.0.lock().expect("buffer").clone();
        String::from_utf8(bytes).expect("utf-8")
    }

    #[test]
    fn node_lines_carry_level_and_id_unless_the_launcher_adds_the_id() {
        let alone = lines(Who::Node("cam".into()), false, "info");
        assert_eq!(
            alone,
            "[cam]  INFO 30 frames\n[cam]  WARN frame 3 rejected\n[cam] ERROR gave up\n"
        );
        let launched = lines(Who::Node("cam".into()), true, "info");
        assert!(launched.starts_with(" INFO 30 frames\n"), "{launched}");
        let debug = lines(Who::Node("cam".into()), true, "debug");
        assert!(
            debug.starts_with("DEBUG gazeflow_log::tests: fine detail\n"),
            "{debug}"
        );
    }

    #[test]
    fn cli_lines_read_as_prose_and_only_the_named_modules_are_marked() {
        let tool = lines(
            Who::Cli {
                prefixed: &["elsewhere"],
            },
            false,
            "info",
        );
        assert_eq!(
            tool,
            "30 frames\nwarning: frame 3 rejected\nerror: gave up\n"
        );
        let launcher = lines(
            Who::Cli {
                prefixed: &["gazeflow_log"],
            },
            false,
            "warn",
        );
        assert_eq!(
            launcher,
            "[gazeflow] warning: frame 3 rejected\n[gazeflow] error: gave up\n"
        );
    }
}
