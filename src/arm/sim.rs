//! The in-process simulated arm: it tracks streamed joint setpoints with a first-order lag
//! (time constant `time_constant_s`), reports its state like a real controller, and has no network.
//!
//! The arm's forward kinematics (joints → `base_from_flange`, mm) is injected, so the same sim
//! serves the 6R kinematics and the Cartesian-only stand-in (see `session::control`).

use std::sync::Arc;
use std::time::Instant;

use nalgebra::Isometry3;

use super::{Arm, ArmError, ArmInfo, ArmState, JointsRad};

/// Forward kinematics: joints (rad) → flange pose in the base frame (mm).
pub type ForwardKinematics = Arc<dyn Fn(&JointsRad) -> Isometry3<f64> + Send + Sync>;

/// Faults the sim can be told to produce (tests, demos).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SimArmFaults {
    /// The connection drops after this many streamed setpoints.
    pub disconnect_after_setpoints: Option<u64>,
    /// The controller reports an alarm after this many streamed setpoints.
    pub alarm_after_setpoints: Option<u64>,
}

/// The simulated arm.
pub struct SimArm {
    fk: ForwardKinematics,
    time_constant_s: f64,
    /// Joints at `at`, rad.
    joints: JointsRad,
    /// The setpoint being tracked, rad.
    target: JointsRad,
    at: Instant,
    /// Simulated time since `at` when driven by [`SimArm::advance`] (simulated clock), s.
    sim_elapsed_s: Option<f64>,
    connected: bool,
    streaming: bool,
    streamed: u64,
    faults: SimArmFaults,
    fault: Option<String>,
}

impl std::fmt::Debug for SimArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimArm")
            .field("time_constant_s", &self.time_constant_s)
            .field("joints", &self.joints)
            .field("target", &self.target)
            .field("streamed", &self.streamed)
            .finish_non_exhaustive()
    }
}

impl SimArm {
    /// An arm at `joints_rad`, tracking setpoints with time constant `time_constant_s` (≥ 0).
    pub fn new(joints_rad: JointsRad, time_constant_s: f64, fk: ForwardKinematics) -> Self {
        Self {
            fk,
            time_constant_s: time_constant_s.max(0.0),
            joints: joints_rad,
            target: joints_rad,
            at: Instant::now(),
            sim_elapsed_s: None,
            connected: false,
            streaming: false,
            streamed: 0,
            faults: SimArmFaults::default(),
            fault: None,
        }
    }

    /// Sets the faults to inject.
    pub fn with_faults(mut self, faults: SimArmFaults) -> Self {
        self.faults = faults;
        self
    }

    /// Switches to a simulated clock: time then only passes through [`SimArm::advance`].
    pub fn use_simulated_clock(&mut self) {
        self.sim_elapsed_s = Some(0.0);
    }

    /// Lets `dt_s` of simulated time pass (simulated clock only; ignored otherwise).
    pub fn advance(&mut self, dt_s: f64) {
        if let Some(e) = self.sim_elapsed_s.as_mut() {
            *e += dt_s.max(0.0);
        }
    }

    fn elapsed_s(&self) -> f64 {
        self.sim_elapsed_s.unwrap_or_else(|| self.at.elapsed().as_secs_f64())
    }

    /// Joints now under the first-order lag.
    fn joints_now(&self) -> JointsRad {
        let k =
            if self.time_constant_s > 0.0 { (-self.elapsed_s() / self.time_constant_s).exp() } else { 0.0 };
        let mut q = self.target;
        for (qi, (j, t)) in q.iter_mut().zip(self.joints.iter().zip(self.target.iter())) {
            *qi = t + (j - t) * k;
        }
        q
    }

    fn settle_and_retarget(&mut self, target: JointsRad) {
        self.joints = self.joints_now();
        self.target = target;
        self.at = Instant::now();
        if self.sim_elapsed_s.is_some() {
            self.sim_elapsed_s = Some(0.0);
        }
    }

    fn check_ready(&self, call: &str) -> Result<(), ArmError> {
        if !self.connected {
            return Err(ArmError::NotReady(format!("{call}: not connected")));
        }
        if let Some(f) = &self.fault {
            return Err(ArmError::Fault(f.clone()));
        }
        Ok(())
    }
}

impl Arm for SimArm {
    async fn connect(&mut self) -> Result<ArmInfo, ArmError> {
        self.connected = true;
        Ok(ArmInfo { model: "sim".into(), version: None, joints_rad: self.joints_now() })
    }

    async fn move_joints(&mut self, target_rad: JointsRad, _speed_fraction: f64) -> Result<(), ArmError> {
        self.check_ready("move_joints")?;
        // The sim moves instantly to a commanded joint target (a point-to-point move).
        self.joints = target_rad;
        self.target = target_rad;
        self.at = Instant::now();
        Ok(())
    }

    async fn start_streaming(&mut self, period_s: f64) -> Result<(), ArmError> {
        self.check_ready("start_streaming")?;
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(ArmError::Refused {
                call: "start_streaming".into(),
                message: format!("period {period_s} s"),
            });
        }
        self.streaming = true;
        Ok(())
    }

    async fn stream(&mut self, setpoint_rad: JointsRad) -> Result<(), ArmError> {
        self.check_ready("stream")?;
        if !self.streaming {
            return Err(ArmError::NotReady("stream: streaming not started".into()));
        }
        if setpoint_rad.iter().any(|v| !v.is_finite()) {
            return Err(ArmError::Refused { call: "stream".into(), message: "non-finite setpoint".into() });
        }
        self.streamed += 1;
        if self.faults.disconnect_after_setpoints.is_some_and(|n| self.streamed > n) {
            self.connected = false;
            self.streaming = false;
            return Err(ArmError::Connection("simulated disconnect".into()));
        }
        if self.faults.alarm_after_setpoints.is_some_and(|n| self.streamed > n) {
            self.fault = Some("simulated alarm".into());
            return Err(ArmError::Fault("simulated alarm".into()));
        }
        self.settle_and_retarget(setpoint_rad);
        Ok(())
    }

    async fn stop_streaming(&mut self) -> Result<(), ArmError> {
        self.streaming = false;
        Ok(())
    }

    async fn stop(&mut self) -> Result<(), ArmError> {
        self.streaming = false;
        let here = self.joints_now();
        self.settle_and_retarget(here);
        Ok(())
    }

    fn latest_state(&self) -> Option<ArmState> {
        if !self.connected {
            return None;
        }
        let q = self.joints_now();
        Some(ArmState {
            joints_rad: q,
            base_from_flange: (self.fk)(&q),
            received: Instant::now(),
            servo_on: self.fault.is_none(),
            moving: self.streaming,
            estop: false,
            fault: self.fault.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fk() -> ForwardKinematics {
        Arc::new(|q: &JointsRad| Isometry3::translation(q[0], q[1], q[2]))
    }

    #[tokio::test]
    async fn tracks_setpoints_with_a_first_order_lag() {
        let mut arm = SimArm::new([0.0; 6], 0.01, fk());
        arm.use_simulated_clock();
        arm.connect().await.unwrap();
        arm.start_streaming(0.008).await.unwrap();
        arm.stream([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]).await.unwrap();
        arm.advance(0.01);
        let s = arm.latest_state().unwrap();
        assert!((s.joints_rad[0] - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
        assert!((s.base_from_flange.translation.vector.x - s.joints_rad[0]).abs() < 1e-12);
        arm.advance(1.0);
        assert!((arm.latest_state().unwrap().joints_rad[0] - 1.0).abs() < 1e-9);
    }

    #[tokio::test]
    async fn injected_disconnect_and_refusals() {
        let mut arm = SimArm::new([0.0; 6], 0.0, fk())
            .with_faults(SimArmFaults { disconnect_after_setpoints: Some(1), ..Default::default() });
        assert!(matches!(arm.stream([0.0; 6]).await, Err(ArmError::NotReady(_))));
        arm.connect().await.unwrap();
        arm.start_streaming(0.008).await.unwrap();
        assert!(matches!(arm.stream([f64::NAN; 6]).await, Err(ArmError::Refused { .. })));
        arm.stream([0.0; 6]).await.unwrap();
        assert!(matches!(arm.stream([0.0; 6]).await, Err(ArmError::Connection(_))));
        assert!(arm.latest_state().is_none());
    }
}
