//! `scribe replay DIR/session.jsonl [--json]`: recomputes a session's report from its log.

use std::path::PathBuf;

use clap::Args as ClapArgs;

use super::Context;
use crate::command::{CommandError, CommandResult};
use crate::session::record::{Log, report};

/// Arguments of `scribe replay`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// The session log (session.jsonl).
    pub log: PathBuf,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `scribe replay`.
pub fn run(args: &Args, _ctx: &Context) -> CommandResult {
    let log = Log::read(&args.log).map_err(CommandError::input)?;
    let r = report(&log);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r).map_err(CommandError::runtime)?);
    } else {
        print!("{}", r.to_text());
    }
    Ok(())
}
