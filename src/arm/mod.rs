//! Robot arms: the [`Arm`] trait that the live session drives, kinematics, safety limits, the
//! in-process simulated arm and the Elite EC client and emulator.
//!
//! Units: joints in radians (the Elite EC wire protocol uses degrees; clients convert at the
//! boundary), positions in base-frame millimetres.

pub mod elite_ec;
pub mod kinematics;
pub mod limits;
pub mod rt;
pub mod sim;
pub mod ticker;

use std::future::Future;
use std::time::Instant;

use nalgebra::Isometry3;

/// Six joint angles, radians.
pub type JointsRad = [f64; 6];

/// What the arm reported last, with the time it was received.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmState {
    /// Measured joint angles, rad.
    pub joints_rad: JointsRad,
    /// Measured flange pose in the base frame (translation in mm).
    pub base_from_flange: Isometry3<f64>,
    /// When this state was received (monotonic clock).
    pub received: Instant,
    /// Servos enabled.
    pub servo_on: bool,
    /// The controller reports motion in progress.
    pub moving: bool,
    /// Emergency stop pressed.
    pub estop: bool,
    /// A fault the controller reports (alarm, collision), if any.
    pub fault: Option<String>,
}

/// What the start-up sequence found.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmInfo {
    /// Model or kind, e.g. `EC66` or `sim`.
    pub model: String,
    /// Controller software version, if reported.
    pub version: Option<String>,
    /// Joint angles at connect, rad.
    pub joints_rad: JointsRad,
}

/// Errors of an arm. Every error leaves the arm stopped or stopping.
#[derive(Debug, thiserror::Error)]
pub enum ArmError {
    /// Could not connect, or the connection dropped.
    #[error("connection to the arm failed: {0}")]
    Connection(String),
    /// A call did not answer in time.
    #[error("the arm did not answer {call} within {timeout_ms} ms")]
    Timeout {
        /// The call.
        call: String,
        /// The timeout, ms.
        timeout_ms: u64,
    },
    /// The controller refused or reported an error.
    #[error("the controller refused {call}: {message}")]
    Refused {
        /// The call.
        call: String,
        /// The controller's message.
        message: String,
    },
    /// The controller is not in a state to be driven (teach mode, e-stop, alarm...).
    #[error("the arm is not ready: {0}")]
    NotReady(String),
    /// The controller sent something that is not the protocol.
    #[error("protocol error: {0}")]
    Protocol(String),
    /// The arm faulted while moving (alarm, e-stop, collision, stale state).
    #[error("arm fault: {0}")]
    Fault(String),
    /// A setpoint broke a safety limit; it was not sent and streaming was stopped.
    #[error("safety limit: {0}")]
    Limit(limits::LimitViolation),
}

impl From<limits::LimitViolation> for ArmError {
    fn from(v: limits::LimitViolation) -> Self {
        ArmError::Limit(v)
    }
}

/// An arm the live session can drive. Implemented by the simulated arm and the Elite EC client;
/// the safety wrapper in `limits` checks every setpoint before it reaches one.
///
/// All methods are async (they wait on the network); the control loop never calls them
/// directly: it sends setpoints to an arm task that owns the `Arm`.
pub trait Arm: Send {
    /// Connects and runs the start-up sequence (remote mode, alarms, motors, servo on).
    fn connect(&mut self) -> impl Future<Output = Result<ArmInfo, ArmError>> + Send;
    /// Moves to joint angles (rad) at a fraction (0..1] of the arm's speed, and waits until done.
    fn move_joints(
        &mut self,
        target_rad: JointsRad,
        speed_fraction: f64,
    ) -> impl Future<Output = Result<(), ArmError>> + Send;
    /// Prepares streaming with one setpoint every `period_s` seconds.
    fn start_streaming(&mut self, period_s: f64) -> impl Future<Output = Result<(), ArmError>> + Send;
    /// Sends one streamed setpoint (rad); called once per control tick.
    fn stream(&mut self, setpoint_rad: JointsRad) -> impl Future<Output = Result<(), ArmError>> + Send;
    /// Ends streaming: clears the controller's buffer and leaves the arm holding.
    fn stop_streaming(&mut self) -> impl Future<Output = Result<(), ArmError>> + Send;
    /// Stops all motion now.
    fn stop(&mut self) -> impl Future<Output = Result<(), ArmError>> + Send;
    /// The latest state the arm reported, if any (see `ArmState::received` for its age).
    fn latest_state(&self) -> Option<ArmState>;
}
