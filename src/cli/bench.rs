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

/// CPU time of the calling thread, s: immune to other processes sharing the cores (the
/// benchmarks report it beside wall-clock figures).
pub(super) fn thread_cpu_s() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}
