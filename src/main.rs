//! `gazeflow`: run, check and inspect dataflow graphs. A thin binary: parse, dispatch, exit.

mod bench;
mod cli;
mod commands;
mod drive;
mod graph_load;
mod launcher;

use clap::Parser;

fn main() {
    let cli = cli::Cli::parse();
    let code = match commands::dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            1
        }
    };
    std::process::exit(code);
}
