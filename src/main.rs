//! The `scribe` binary: parses the command line, runs the command, maps failures to exit codes
//! (2 bad input, 1 runtime failure) and prints them as `error: <what>` with their causes.

use std::process::ExitCode;

use clap::Parser;

/// mimalloc instead of the system allocator: the stroke extraction allocates and frees many
/// buffers per glyph (work-size images of ~300 kB among them), which glibc's allocator returns to
/// the kernel and faults back in each time; measured ~10 % more glyphs/s in `scribe bench strokes`.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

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
