//! The `scribe` binary: parses the command line, runs the command, maps failures to exit codes
//! (2 bad input, 1 runtime failure) and prints them as `error: <what>` with their causes.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = scribe::cli::Cli::parse();
    match scribe::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", e.report());
            ExitCode::from(e.exit_code())
        }
    }
}
