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
            tracing::error!("{e:#}");
            1
        }
    };
    std::process::exit(code);
}
