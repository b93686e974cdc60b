//! `gazeflow`: run, check and inspect dataflow graphs. A thin binary: parse, dispatch, exit.

mod cli;
mod commands;
mod drive;
mod graph_load;

use clap::Parser;

/// The modules whose log lines go among the nodes' on the launcher's console, marked
/// `[gazeflow]` to tell them apart.
const LAUNCHER_MODULES: &[&str] = &["gazeflow::launcher", "gazeflow::commands::run"];

fn main() {
    // Benchmarks, training and evaluation run models in this process.
    #[cfg(feature = "learn")]
    gazeflow_nn::alloc::keep_freed_memory();
    let cli = cli::Cli::parse();
    gazeflow_log::init(
        gazeflow_log::Who::Cli {
            prefixed: LAUNCHER_MODULES,
        },
        cli.verbose,
    );
    if !matches!(
        cli.command,
        cli::Command::Run { .. } | cli::Command::Bench { .. }
    ) {
        // A tool's output piped into `head` ends the tool quietly, as any Unix tool does. The
        // launcher keeps ignoring SIGPIPE: it must outlive a closed console to stop its nodes.
        // SAFETY: restoring the default action of one signal before any thread is started.
        unsafe { libc::signal(libc::SIGPIPE, libc::SIG_DFL) };
    }
    let code = match commands::dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            tracing::error!("{}", chain_text(&e));
            1
        }
    };
    std::process::exit(code);
}

/// The error and its causes, `: `-joined as anyhow's `{:#}`, leaving out a cause whose text
/// ends the line already: a library error that names its source in its own message (`{path}:
/// {source}`) would otherwise print the system's words twice.
fn chain_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if text.ends_with(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

#[cfg(test)]
mod tests {
    use super::chain_text;
    use anyhow::Context;

    #[test]
    fn a_cause_already_in_the_message_is_printed_once() {
        #[derive(Debug)]
        struct Named {
            source: std::io::Error,
        }
        impl std::fmt::Display for Named {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "model.bpk: {}", self.source)
            }
        }
        impl std::error::Error for Named {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.source)
            }
        }
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = anyhow::Error::from(Named { source: io });
        assert_eq!(chain_text(&e), "model.bpk: no such file");
        let e: anyhow::Result<()> = Err(anyhow::anyhow!("bad byte")).context("cannot read a.mcap");
        let e = e.expect_err("an error");
        assert_eq!(chain_text(&e), "cannot read a.mcap: bad byte");
    }
}
