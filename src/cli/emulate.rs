//! `scribe emulate ec`: run the loopback Elite EC controller emulator as a process, so the
//! client (or the vendor's own tools) can be pointed at it.

use std::net::IpAddr;

use clap::{Args, Subcommand};

use crate::arm::elite_ec::{Emulator, EmulatorConfig};
use crate::command::{CommandError, CommandResult};
use crate::profile::RobotModel;

/// Emulators.
#[derive(Debug, Subcommand)]
pub enum EmulateCommand {
    /// The Elite EC controller: JSON-RPC on --port (8055), state packets on --monitor-port (8056).
    Ec(EcArgs),
}

/// Options of `scribe emulate ec`.
#[derive(Debug, Args)]
pub struct EcArgs {
    /// Address to listen on; anything but loopback needs --allow-remote.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// JSON-RPC control port (0 = any free port).
    #[arg(long, default_value_t = 8055)]
    pub port: u16,
    /// State monitor port (0 = any free port).
    #[arg(long, default_value_t = 8056)]
    pub monitor_port: u16,
    /// Allow listening on a non-loopback address (anyone on that network can then drive it).
    #[arg(long)]
    pub allow_remote: bool,
    /// Arm model: ec63, ec66 or ec612 (kinematics and subtype).
    #[arg(long, default_value = "ec66", value_parser = parse_model)]
    pub model: RobotModel,
}

fn parse_model(s: &str) -> Result<RobotModel, String> {
    match s.to_ascii_lowercase().as_str() {
        "ec63" => Ok(RobotModel::Ec63),
        "ec66" => Ok(RobotModel::Ec66),
        "ec612" => Ok(RobotModel::Ec612),
        other => Err(format!("unknown model {other:?} (ec63, ec66, ec612)")),
    }
}

/// Runs an emulator until Ctrl-C.
pub fn run(cmd: &EmulateCommand) -> CommandResult {
    let EmulateCommand::Ec(a) = cmd;
    if !a.bind.is_loopback() && !a.allow_remote {
        return Err(CommandError::input(format!(
            "--bind {} is not a loopback address; add --allow-remote to expose the emulator on the network",
            a.bind
        )));
    }
    let cfg = EmulatorConfig {
        bind: a.bind,
        control_port: a.port,
        monitor_port: a.monitor_port,
        allow_remote: a.allow_remote,
        model: a.model,
        ..EmulatorConfig::default()
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(CommandError::runtime)?;
    rt.block_on(async move {
        let h = Emulator::spawn(cfg).await.map_err(CommandError::runtime)?;
        println!(
            "Elite EC emulator ({:?}): JSON-RPC on {}, monitor on {}; Ctrl-C to stop",
            a.model,
            h.control_addr(),
            h.monitor_addr()
        );
        tokio::signal::ctrl_c().await.map_err(CommandError::runtime)?;
        drop(h);
        println!("emulator stopped");
        Ok(())
    })
}
