//! The live writing session: plan, control loop, tracker and arm tasks, safety states, recording.
//!
//! - [`plan`]: the writing plan from a skill (approach, pen down, stroke, lift, travel, retract).
//! - [`arm_delay`]: the arm's delay measured from its feedback, for the board prediction.
//! - [`control`]: one control tick (estimate → DMP step → base-frame setpoint → IK → limits).
//! - [`live`]: the wiring (tracker task, control thread with absolute deadlines, arm task,
//!   telemetry, shutdown) and the simulated-clock runner used by tests.
//! - [`safety`]: the states and transitions.
//! - [`record`]: the session log (JSON lines), report and replay.

pub mod arm_delay;
pub mod control;
pub mod live;
pub mod plan;
pub mod record;
pub mod safety;
