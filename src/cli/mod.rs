//! The command line: `scribe` alone opens the console; subcommands run each stage headless.
//! Exit codes: 0 ok, 1 runtime failure, 2 bad input.

mod bench;
mod bench_arm;
mod bench_dmp;
mod bench_live;
pub mod bench_strokes;
#[cfg(feature = "opencv")]
mod bench_vision;
#[cfg(feature = "opencv")]
mod calibrate;
#[cfg(feature = "opencv")]
mod capture;
mod emulate;
pub mod extract;
mod fit;
mod profile_cmd;
mod replay;
pub mod write;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::command::{CommandError, CommandResult};
use crate::profile::{Profile, SIM_PROFILE_NAME};

/// scribe: teach a robot arm to write Chinese characters by observation, and keep the writing
/// right while a person moves the board. Without a command it opens the teaching console on
/// the simulated profile.
#[derive(Debug, Parser)]
#[command(name = "scribe", version, about, long_about = None)]
pub struct Cli {
    /// Profile (YAML) to use; default: the embedded profiles/sim.yaml (everything simulated).
    #[arg(long, global = true, value_name = "FILE")]
    pub profile: Option<PathBuf>,
    /// Log file (tracing, filter from RUST_LOG); default: <session.record_dir>/scribe.log for
    /// the console and live commands, none otherwise.
    #[arg(long, global = true, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// What to do; without one, the teaching console opens.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Open the teaching console (the default).
    Console(crate::tui::ConsoleArgs),
    /// Check and print profiles.
    #[command(subcommand)]
    Profile(profile_cmd::ProfileCommand),
    /// Extract ordered, directed strokes from a glyph image.
    Extract(extract::Args),
    /// Fit a character's stroke DMPs from STROKES.json and save the skill (YAML).
    Fit(fit::Args),
    /// Run a controller emulator (loopback by default).
    #[command(subcommand)]
    Emulate(emulate::EmulateCommand),
    /// Benchmark a real code path and print the figures.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Calibrate the camera: intrinsics (ChArUco), hand-eye or touch-off (feature `opencv`).
    #[cfg(feature = "opencv")]
    #[command(subcommand)]
    Calibrate(calibrate::CalibrateCommand),
    /// Grab a camera frame and save the writing box rectified head-on (feature `opencv`).
    #[cfg(feature = "opencv")]
    Capture(capture::CaptureArgs),
    /// Write a character in a live session (simulated board and camera), headless; report.
    Write(write::Args),
    /// Recompute a session's report from its log (session.jsonl).
    Replay(replay::Args),
}

impl Command {
    /// Whether the command logs to `<record_dir>/scribe.log` when `--log` is not given.
    fn logs_by_default(&self) -> bool {
        matches!(self, Command::Console(_))
    }
}

/// What every command gets: the resolved profile and where it came from.
#[derive(Debug, Clone)]
pub struct Context {
    /// The profile in force.
    pub profile: Profile,
    /// Its file name, or the embedded default's name.
    pub profile_name: String,
}

impl Context {
    /// Loads the profile named on the command line, or the embedded default.
    pub fn load(path: Option<&std::path::Path>) -> Result<Self, CommandError> {
        match path {
            Some(p) => Ok(Self {
                profile: Profile::load(p).map_err(CommandError::input)?,
                profile_name: p.display().to_string(),
            }),
            None => Ok(Self { profile: Profile::sim(), profile_name: SIM_PROFILE_NAME.to_string() }),
        }
    }
}

/// Runs the parsed command line; the binary maps the error to its exit code.
pub fn run(cli: Cli) -> CommandResult {
    let command = cli.command.unwrap_or_else(|| Command::Console(Default::default()));
    // `profile check FILE` loads its own file; everything else uses --profile.
    if let Command::Profile(p) = &command {
        return profile_cmd::run(p);
    }
    let ctx = Context::load(cli.profile.as_deref())?;
    let log_path = match (&cli.log, command.logs_by_default()) {
        (Some(p), _) => Some(p.clone()),
        (None, true) => Some(ctx.profile.session.record_dir.join("scribe.log")),
        (None, false) => None,
    };
    let _guard = match log_path {
        Some(p) => Some(crate::logging::init_file(&p).map_err(CommandError::runtime)?),
        None => None,
    };
    tracing::info!(profile = %ctx.profile_name, "scribe starting");
    match command {
        Command::Console(a) => crate::tui::run_console(&ctx, &a),
        Command::Profile(_) => Ok(()),
        Command::Extract(a) => extract::run(&a, &ctx),
        Command::Fit(args) => fit::run(&args, &ctx),
        Command::Emulate(e) => emulate::run(&e),
        Command::Bench(b) => bench::run(&b, &ctx),
        #[cfg(feature = "opencv")]
        Command::Calibrate(c) => calibrate::run(&c, &ctx),
        #[cfg(feature = "opencv")]
        Command::Capture(c) => capture::run(&c, &ctx),
        Command::Write(a) => write::run(&a, &ctx),
        Command::Replay(a) => replay::run(&a, &ctx),
    }
}
