//! Safety limits checked for every setpoint before it reaches an arm: finite values, joint
//! limits, the workspace box (pen tip, base frame), joint step per tick, and tool speed and
//! acceleration computed from consecutive setpoints and the control period.
//!
//! [`Limits`] is the checker (the session calls it with the tool point it already knows);
//! [`Limited`] wraps any [`Arm`] and checks with forward kinematics before every call that moves.

#![allow(clippy::needless_range_loop)] // joint-indexed math reads better with indices

use nalgebra::{Point3, Vector3};

use super::kinematics::Kinematics;
use super::{Arm, ArmError, ArmInfo, ArmState, JointsRad};
use crate::profile::LimitsConfig;

/// A setpoint that breaks a limit: which one and by how much.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitViolation {
    /// A value is NaN or infinite.
    #[error("setpoint not finite: {what}")]
    NonFinite {
        /// `joints` or `tool position`.
        what: &'static str,
    },
    /// A joint outside its range.
    #[error("joint {} at {value_deg:.2}° outside [{min_deg:.1}, {max_deg:.1}]° by {by_deg:.2}°", joint + 1)]
    JointLimit {
        /// Joint index, 0-based.
        joint: usize,
        /// Commanded angle, degrees.
        value_deg: f64,
        /// Lower limit, degrees.
        min_deg: f64,
        /// Upper limit, degrees.
        max_deg: f64,
        /// How far outside, degrees.
        by_deg: f64,
    },
    /// The pen tip outside the workspace box.
    #[error(
        "pen tip {axis} = {value_mm:.1} mm outside the workspace [{min_mm:.1}, {max_mm:.1}] mm by {by_mm:.1} mm"
    )]
    Workspace {
        /// `x`, `y` or `z` (base frame).
        axis: char,
        /// Commanded coordinate, mm.
        value_mm: f64,
        /// Box minimum, mm.
        min_mm: f64,
        /// Box maximum, mm.
        max_mm: f64,
        /// How far outside, mm.
        by_mm: f64,
    },
    /// A joint moves too far in one tick.
    #[error("joint {} steps {step_deg:.3}° in one tick, limit {max_deg:.3}° (over by {:.3}°)", joint + 1, step_deg - max_deg)]
    JointStep {
        /// Joint index, 0-based.
        joint: usize,
        /// |Δq|, degrees.
        step_deg: f64,
        /// The limit, degrees.
        max_deg: f64,
    },
    /// The pen tip moves too fast.
    #[error("pen tip speed {speed_mm_s:.1} mm/s over the limit {max_mm_s:.1} mm/s by {:.1} mm/s", speed_mm_s - max_mm_s)]
    ToolSpeed {
        /// Commanded speed, mm/s.
        speed_mm_s: f64,
        /// The limit, mm/s.
        max_mm_s: f64,
    },
    /// The pen tip accelerates too hard.
    #[error("pen tip acceleration {accel_mm_s2:.0} mm/s² over the limit {max_mm_s2:.0} mm/s² by {:.0} mm/s²", accel_mm_s2 - max_mm_s2)]
    ToolAccel {
        /// Commanded acceleration, mm/s².
        accel_mm_s2: f64,
        /// The limit, mm/s².
        max_mm_s2: f64,
    },
}

/// The checker: holds the limits, the control period and the last accepted setpoints.
#[derive(Debug, Clone)]
pub struct Limits {
    cfg: LimitsConfig,
    period_s: f64,
    last: Option<(Point3<f64>, JointsRad)>,
    last_velocity: Option<Vector3<f64>>,
}

impl Limits {
    /// A checker for setpoints `period_s` seconds apart.
    pub fn new(cfg: LimitsConfig, period_s: f64) -> Self {
        Self { cfg, period_s: period_s.max(1e-6), last: None, last_velocity: None }
    }

    /// The configuration.
    pub fn config(&self) -> &LimitsConfig {
        &self.cfg
    }

    /// The control period, s.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Forgets the history (call when a stream starts or after a point-to-point move): the next
    /// setpoint is checked for position only.
    pub fn reset(&mut self) {
        self.last = None;
        self.last_velocity = None;
    }

    /// Forgets the history and starts from a measured state at rest: the next setpoint's step,
    /// speed and acceleration are checked against it.
    pub fn start_from(&mut self, tool_base_mm: &Point3<f64>, joints: &JointsRad) {
        self.last = Some((*tool_base_mm, *joints));
        self.last_velocity = Some(Vector3::zeros());
    }

    /// Checks a static target (no history, no speed): finite, joint limits, workspace.
    pub fn check_position(
        &self,
        tool_base_mm: &Point3<f64>,
        joints: &JointsRad,
    ) -> Result<(), LimitViolation> {
        if joints.iter().any(|v| !v.is_finite()) {
            return Err(LimitViolation::NonFinite { what: "joints" });
        }
        if tool_base_mm.iter().any(|v| !v.is_finite()) {
            return Err(LimitViolation::NonFinite { what: "tool position" });
        }
        for (i, q) in joints.iter().enumerate() {
            let deg = q.to_degrees();
            let (lo, hi) = (self.cfg.joint_min_deg[i], self.cfg.joint_max_deg[i]);
            if deg < lo || deg > hi {
                let by_deg = if deg < lo { lo - deg } else { deg - hi };
                return Err(LimitViolation::JointLimit {
                    joint: i,
                    value_deg: deg,
                    min_deg: lo,
                    max_deg: hi,
                    by_deg,
                });
            }
        }
        for (i, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
            let v = tool_base_mm[i];
            let (lo, hi) = (self.cfg.workspace_min_mm[i], self.cfg.workspace_max_mm[i]);
            if v < lo || v > hi {
                let by_mm = if v < lo { lo - v } else { v - hi };
                return Err(LimitViolation::Workspace { axis, value_mm: v, min_mm: lo, max_mm: hi, by_mm });
            }
        }
        Ok(())
    }

    /// The tool point (base, mm) nearest to `tool_base_mm` whose acceleration from the accepted
    /// history stays within `fraction` of `max_tool_accel_mm_s2`: the point itself when it is
    /// within already, when there is no history yet or when it is not finite (the check then
    /// reports it). A stream shaper for sums of accelerations that are each within budget (the
    /// stroke's own and the board's): it only ever removes acceleration; [`Limits::check`] still
    /// guards every other limit.
    pub fn accel_bounded(&self, tool_base_mm: &Point3<f64>, fraction: f64) -> Point3<f64> {
        let (Some((p0, _)), Some(v0)) = (&self.last, &self.last_velocity) else {
            return *tool_base_mm;
        };
        let constant_velocity = p0 + v0 * self.period_s;
        let excess = tool_base_mm - constant_velocity;
        let accel = excess.norm() / (self.period_s * self.period_s);
        let max = fraction.clamp(0.0, 1.0) * self.cfg.max_tool_accel_mm_s2;
        if !accel.is_finite() || accel <= max {
            return *tool_base_mm;
        }
        constant_velocity + excess * (max / accel)
    }

    /// Checks the next streamed setpoint (tool point in base mm, joints rad) against every limit;
    /// it becomes the reference for the next one only if it passes.
    pub fn check(&mut self, tool_base_mm: &Point3<f64>, joints: &JointsRad) -> Result<(), LimitViolation> {
        self.check_position(tool_base_mm, joints)?;
        let mut velocity = None;
        if let Some((p0, q0)) = &self.last {
            for i in 0..6 {
                let step_deg = (joints[i] - q0[i]).abs().to_degrees();
                if step_deg > self.cfg.max_joint_step_deg {
                    return Err(LimitViolation::JointStep {
                        joint: i,
                        step_deg,
                        max_deg: self.cfg.max_joint_step_deg,
                    });
                }
            }
            let v = (tool_base_mm - p0) / self.period_s;
            let speed = v.norm();
            if speed > self.cfg.max_tool_speed_mm_s {
                return Err(LimitViolation::ToolSpeed {
                    speed_mm_s: speed,
                    max_mm_s: self.cfg.max_tool_speed_mm_s,
                });
            }
            if let Some(v0) = &self.last_velocity {
                let acc = ((v - v0) / self.period_s).norm();
                if acc > self.cfg.max_tool_accel_mm_s2 {
                    return Err(LimitViolation::ToolAccel {
                        accel_mm_s2: acc,
                        max_mm_s2: self.cfg.max_tool_accel_mm_s2,
                    });
                }
            }
            velocity = Some(v);
        }
        self.last = Some((*tool_base_mm, *joints));
        self.last_velocity = velocity;
        Ok(())
    }
}

/// Any [`Arm`] behind the limits: every streamed setpoint and every move target is checked
/// (tool point by forward kinematics with the pen offset) before the inner arm sees it. A
/// violation stops streaming on the inner arm and returns [`ArmError::Limit`].
pub struct Limited<A: Arm> {
    inner: A,
    limits: Limits,
    kinematics: Kinematics,
    streaming: bool,
}

impl<A: Arm> Limited<A> {
    /// Wraps `inner`; `kinematics` must include the tool offset (see `Kinematics::with_tool`).
    pub fn new(inner: A, limits: Limits, kinematics: Kinematics) -> Self {
        Self { inner, limits, kinematics, streaming: false }
    }

    /// The wrapped arm.
    pub fn inner(&self) -> &A {
        &self.inner
    }

    /// The wrapped arm, mutably (bypasses the checks: for queries only).
    pub fn inner_mut(&mut self) -> &mut A {
        &mut self.inner
    }

    /// The checker.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }
}

impl<A: Arm> Arm for Limited<A> {
    async fn connect(&mut self) -> Result<ArmInfo, ArmError> {
        self.inner.connect().await
    }

    async fn move_joints(&mut self, target_rad: JointsRad, speed_fraction: f64) -> Result<(), ArmError> {
        let tool = self.kinematics.tcp_point(&target_rad);
        self.limits.check_position(&tool, &target_rad)?;
        if !(speed_fraction.is_finite() && speed_fraction > 0.0 && speed_fraction <= 1.0) {
            return Err(ArmError::Limit(LimitViolation::NonFinite { what: "speed fraction" }));
        }
        self.limits.reset();
        self.inner.move_joints(target_rad, speed_fraction).await
    }

    async fn start_streaming(&mut self, period_s: f64) -> Result<(), ArmError> {
        self.limits.period_s = period_s.max(1e-6);
        match self.inner.latest_state() {
            Some(s) => {
                let tool = self.kinematics.tcp_point(&s.joints_rad);
                self.limits.start_from(&tool, &s.joints_rad);
            }
            None => self.limits.reset(),
        }
        self.inner.start_streaming(period_s).await?;
        self.streaming = true;
        Ok(())
    }

    async fn stream(&mut self, setpoint_rad: JointsRad) -> Result<(), ArmError> {
        let tool = self.kinematics.tcp_point(&setpoint_rad);
        if let Err(v) = self.limits.check(&tool, &setpoint_rad) {
            if self.streaming {
                self.streaming = false;
                // Best effort: the limit error is what the caller needs to see.
                let _ = self.inner.stop_streaming().await;
            }
            return Err(ArmError::Limit(v));
        }
        self.inner.stream(setpoint_rad).await
    }

    async fn stop_streaming(&mut self) -> Result<(), ArmError> {
        self.streaming = false;
        self.inner.stop_streaming().await
    }

    async fn stop(&mut self) -> Result<(), ArmError> {
        self.streaming = false;
        self.inner.stop().await
    }

    fn latest_state(&self) -> Option<ArmState> {
        self.inner.latest_state()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Limits {
        Limits::new(LimitsConfig::default(), 0.008)
    }

    fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
        Point3::new(x, y, z)
    }

    const Q: JointsRad = [0.0, -1.5, 1.5, -1.5, -1.5, 0.0];

    #[test]
    fn accepts_a_slow_line() {
        let mut l = limits();
        for i in 0..100 {
            let x = i as f64 * 0.5; // 0.5 mm per 8 ms = 62.5 mm/s
            l.check(&p(x, -400.0, 100.0), &Q).unwrap();
        }
    }

    #[test]
    fn non_finite() {
        let mut l = limits();
        let mut q = Q;
        q[2] = f64::NAN;
        assert_eq!(l.check(&p(0.0, 0.0, 0.0), &q), Err(LimitViolation::NonFinite { what: "joints" }));
        assert_eq!(
            l.check(&p(f64::INFINITY, 0.0, 0.0), &Q),
            Err(LimitViolation::NonFinite { what: "tool position" })
        );
    }

    #[test]
    fn joint_limit_says_which_and_by_how_much() {
        let mut l = limits();
        let mut q = Q;
        q[2] = 170f64.to_radians();
        match l.check(&p(0.0, -400.0, 100.0), &q) {
            Err(LimitViolation::JointLimit { joint: 2, by_deg, .. }) => assert!((by_deg - 5.0).abs() < 1e-9),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn workspace_box() {
        let mut l = limits();
        match l.check(&p(0.0, -400.0, -60.0), &Q) {
            Err(LimitViolation::Workspace { axis: 'z', by_mm, .. }) => assert!((by_mm - 10.0).abs() < 1e-9),
            other => panic!("{other:?}"),
        }
        match l.check(&p(720.0, 0.0, 100.0), &Q) {
            Err(e @ LimitViolation::Workspace { axis: 'x', .. }) => {
                assert!(e.to_string().contains("by 20.0 mm"))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn joint_step() {
        let mut l = limits();
        l.check(&p(0.0, -400.0, 100.0), &Q).unwrap();
        let mut q = Q;
        q[4] += 2f64.to_radians();
        match l.check(&p(0.0, -400.0, 100.0), &q) {
            Err(LimitViolation::JointStep { joint: 4, step_deg, max_deg }) => {
                assert!((step_deg - 2.0).abs() < 1e-9 && max_deg == 1.5)
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn tool_speed() {
        let mut l = limits();
        l.check(&p(0.0, -400.0, 100.0), &Q).unwrap();
        // 4 mm in 8 ms = 500 mm/s > 400.
        match l.check(&p(4.0, -400.0, 100.0), &Q) {
            Err(LimitViolation::ToolSpeed { speed_mm_s, .. }) => assert!((speed_mm_s - 500.0).abs() < 1e-6),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn tool_accel() {
        let mut l = limits();
        l.check(&p(0.0, -400.0, 100.0), &Q).unwrap();
        l.check(&p(0.0, -400.0, 100.0), &Q).unwrap();
        // From rest to 1 mm/tick = 125 mm/s in one tick: 15625 mm/s² > 5000.
        match l.check(&p(1.0, -400.0, 100.0), &Q) {
            Err(LimitViolation::ToolAccel { accel_mm_s2, .. }) => {
                assert!((accel_mm_s2 - 15625.0).abs() < 1e-6)
            }
            other => panic!("{other:?}"),
        }
        // A rejected setpoint does not become the reference.
        l.check(&p(0.0, -400.0, 100.0), &Q).unwrap();
    }

    #[test]
    fn accel_bounded_only_removes_acceleration_beyond_the_budget() {
        let mut l = limits();
        let max = l.config().max_tool_accel_mm_s2;
        let dt = l.period_s();
        l.start_from(&p(0.0, 0.0, 300.0), &[0.0; 6]);
        // Within the budget: unchanged.
        let gentle = p(0.5 * max * dt * dt, 0.0, 300.0);
        assert_eq!(l.accel_bounded(&gentle, 0.9), gentle);
        // Beyond it: pulled back along the same direction to exactly the budget, and accepted.
        let sharp = p(3.0 * max * dt * dt, 0.0, 300.0);
        let b = l.accel_bounded(&sharp, 0.9);
        assert!((b.x - 0.9 * max * dt * dt).abs() < 1e-9 && b.y == 0.0 && b.z == 300.0, "{b:?}");
        assert!(l.check(&sharp, &[0.0; 6]).is_err());
        assert!(l.check(&b, &[0.0; 6]).is_ok());
        // Without history nothing is changed; non-finite points are left for the check.
        let fresh = limits();
        assert_eq!(fresh.accel_bounded(&sharp, 0.9), sharp);
        let nan = p(f64::NAN, 0.0, 0.0);
        assert!(l.accel_bounded(&nan, 0.9).x.is_nan());
    }

    #[test]
    fn start_from_checks_the_first_step() {
        let mut l = limits();
        l.start_from(&p(0.0, -400.0, 100.0), &Q);
        assert!(matches!(l.check(&p(0.5, -400.0, 100.0), &Q), Err(LimitViolation::ToolAccel { .. })));
        l.reset();
        l.check(&p(50.0, -400.0, 100.0), &Q).unwrap();
    }
}
