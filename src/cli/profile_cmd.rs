//! `scribe profile check FILE`: validate a profile and print it with the defaults filled in.

use std::path::PathBuf;

use clap::Subcommand;

use crate::command::{CommandError, CommandResult};
use crate::profile::{Profile, SIM_PROFILE_NAME, SIM_PROFILE_YAML};

/// Profile subcommands.
#[derive(Debug, Subcommand)]
pub enum ProfileCommand {
    /// Validate a profile and print the resolved profile (defaults filled in).
    Check {
        /// The profile file; without it, the embedded default (profiles/sim.yaml).
        file: Option<PathBuf>,
    },
    /// Print the embedded default profile (profiles/sim.yaml), comments included.
    Default,
}

/// Runs a profile subcommand.
pub fn run(cmd: &ProfileCommand) -> CommandResult {
    match cmd {
        ProfileCommand::Check { file } => {
            let (profile, name) = match file {
                Some(f) => (Profile::load(f).map_err(CommandError::input)?, f.display().to_string()),
                None => (
                    Profile::from_yaml_str(SIM_PROFILE_YAML, SIM_PROFILE_NAME)
                        .map_err(CommandError::input)?,
                    SIM_PROFILE_NAME.to_string(),
                ),
            };
            println!("# {name}: ok; resolved profile with defaults filled in:");
            print!("{}", profile.to_yaml());
            Ok(())
        }
        ProfileCommand::Default => {
            print!("{SIM_PROFILE_YAML}");
            Ok(())
        }
    }
}
