//! `scribe bench ...`: benchmarks of the real code paths, printed.

use clap::Subcommand;

use super::{Context, bench_arm};
use crate::command::CommandResult;

/// Benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Elite EC client vs the emulator on loopback: JSON-RPC latency, streaming tick jitter.
    Arm(bench_arm::Args),
}

/// Runs a benchmark.
pub fn run(cmd: &BenchCommand, ctx: &Context) -> CommandResult {
    match cmd {
        BenchCommand::Arm(a) => bench_arm::run(a, ctx),
    }
}
