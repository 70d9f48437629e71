//! `scribe bench ...`: benchmarks of the real code paths, one subcommand per module.

use clap::Subcommand;

use super::{Context, bench_arm, bench_dmp, bench_live, bench_strokes};
use crate::command::CommandResult;

/// Benchmark subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// DMP fit time, stepping speed (RK4, Euler) and accuracy on the shared demo stroke, with the
    /// Python peers (movement_primitives, pydmps) side by side.
    Dmp(bench_dmp::Args),
    /// Stroke extraction against the reference medians (count, precision/recall, direction,
    /// order, distance) and its throughput.
    Strokes(bench_strokes::Args),
    /// Elite EC client vs the emulator on loopback: JSON-RPC latency, streaming tick jitter.
    Arm(bench_arm::Args),
    /// Board pose from rendered camera images: accuracy and time per frame (feature `opencv`).
    #[cfg(feature = "opencv")]
    Vision(super::bench_vision::BenchVisionArgs),
    /// The live loop on 中 (paper disturbance, simulated camera, EC emulator at 125 Hz): pen
    /// trace errors on the board for board/paper modes with and without prediction, tick compute
    /// time and jitter.
    Live(bench_live::Args),
}

/// Runs a benchmark subcommand.
pub fn run(cmd: &BenchCommand, ctx: &Context) -> CommandResult {
    match cmd {
        BenchCommand::Dmp(args) => bench_dmp::run(args, ctx),
        BenchCommand::Strokes(args) => bench_strokes::run(args, ctx),
        BenchCommand::Arm(args) => bench_arm::run(args, ctx),
        #[cfg(feature = "opencv")]
        BenchCommand::Vision(args) => super::bench_vision::run(args, ctx),
        BenchCommand::Live(args) => bench_live::run(args, ctx),
    }
}
