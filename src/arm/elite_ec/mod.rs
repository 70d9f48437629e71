//! The Elite EC controller (EC63/EC66/EC612): JSON-RPC control on 8055 ([`rpc`], [`client`]),
//! the 8056 state monitor ([`monitor`]), transparent-transmission streaming ([`stream`]), the
//! [`EliteEc`] arm built on them, and a loopback [`emulator`] of the controller.
//!
//! Wire units: joints in degrees, positions in mm, rotations in rad; the [`crate::arm::Arm`]
//! API is in radians, converted at this boundary. Protocol facts: `shared/reference/elite-protocol.md`.

mod arm;
pub mod client;
pub mod emulator;
pub mod monitor;
pub mod rpc;
pub mod stream;

pub use arm::{EliteEc, EliteEcConfig, STALE_RECHECK, packet_fault};
pub use emulator::{Emulator, EmulatorConfig, EmulatorHandle, EmulatorThread};

use crate::arm::kinematics::{Kinematics, KinematicsError};
use crate::profile::RobotConfig;

/// Errors starting the in-process emulated arm.
#[derive(Debug, thiserror::Error)]
pub enum EmulatedError {
    /// The emulator did not start.
    #[error(transparent)]
    Emulator(#[from] emulator::EmulatorError),
    /// The profile's kinematics are not usable.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
}

/// The `elite-ec-emulated` robot kind: an emulator on loopback (free ports, the profile's model)
/// and a client pointed at it (not yet connected). Keep the handle alive while the arm is used.
pub async fn spawn_emulated(robot: &RobotConfig) -> Result<(EmulatorHandle, EliteEc), EmulatedError> {
    let h = Emulator::spawn(EmulatorConfig { model: robot.model, ..EmulatorConfig::ephemeral() }).await?;
    let cfg = EliteEcConfig::with_addrs(robot, h.control_addr().to_string(), h.monitor_addr().to_string());
    let arm = EliteEc::new(cfg, Kinematics::for_robot(robot)?);
    Ok((h, arm))
}
