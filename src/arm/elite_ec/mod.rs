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

pub use arm::{EliteEc, EliteEcConfig, packet_fault};
pub use emulator::{Emulator, EmulatorConfig, EmulatorHandle};
