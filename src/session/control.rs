//! One control tick: the latest board estimate (predicted to the command time) → plan / DMP
//! step → base-frame pen pose (tool ⟂ board) → inverse kinematics → limits → setpoint.
//!
//! [`Controller::tick`] is pure computation with no I/O and no blocking: the live control
//! thread and the simulated-clock runner both call it once per period. Two generalisation modes
//! (`session.mode`):
//! - `board`: the stroke DMP is integrated in board coordinates (identity frame) and the point
//!   is mapped through the current `base_from_board`: exact in the board frame.
//! - `paper`: the paper's eqs 6–9: the DMP runs in the nominal board plane (fixed in the base
//!   frame), its goal moved by R, t and its forcing term by s·R, with R, t the board's in-plane
//!   motion from its nominal pose as measured now (s = 1 for a rigid board). Pen height and tool
//!   orientation still follow the current board.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::arm_delay::ArmDelayEstimator;
use super::plan::{Plan, SegmentKind};
use super::safety::{HoldCause, Safety, SafetyEvent, SafetyState, StopCause, Transition};
use crate::arm::JointsRad;
use crate::arm::kinematics::Kinematics;
use crate::arm::limits::Limits;
use crate::board::BoardEstimate;
use crate::dmp::{DmpState, Frame, Skill};
use crate::profile::{Profile, SessionMode};

/// The arm's feedback as the control loop sees it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmFeedback {
    /// Measured joints, rad.
    pub joints_rad: JointsRad,
    /// Measured flange pose, base frame (mm).
    pub base_from_flange: Isometry3<f64>,
    /// Age of the state at the tick's deadline (since the arm's packet was received), s.
    pub age_s: f64,
    /// Fault the arm reports, if any.
    pub fault: Option<String>,
}

/// An operator command for the control loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OperatorCommand {
    /// Arm (shows what will move; nothing moves yet).
    Arm,
    /// Start writing (from armed; waits for tracking).
    Start,
    /// Pause: the pen lifts and the plan freezes.
    Pause,
    /// Resume after a hold.
    Resume,
    /// Abort / e-stop: stop now.
    Abort,
    /// Ctrl-C: lift the pen, then stop.
    Interrupt,
}

/// Whether the pen is meant to be on the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PenState {
    /// Pressed onto the board (writing).
    Down,
    /// Moving between surface and lift height.
    Moving,
    /// Above the board.
    Up,
}

/// What one tick computed (the recorder's line, minus the runner's timing fields).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickOutcome {
    /// Session time of the tick, s.
    pub t_s: f64,
    /// The joints to send, if the arm is to move.
    pub setpoint_rad: Option<JointsRad>,
    /// The commanded pen tip, base frame (mm).
    pub tool_base_mm: Option<[f64; 3]>,
    /// The commanded pen tip, board frame (mm; z into the board).
    pub target_board_mm: [f64; 3],
    /// The board pose used for this tick (predicted or not), base frame.
    pub used_base_from_board: Isometry3<f64>,
    /// The segment of the plan.
    pub segment: Option<SegmentKind>,
    /// Pen state.
    pub pen: PenState,
    /// Safety state after the tick.
    pub state: SafetyState,
    /// Transitions during this tick.
    pub transitions: Vec<Transition>,
    /// The arm's delay as measured so far, ms (`None`: not measured yet, the model's is used).
    pub arm_delay_ms: Option<f64>,
    /// This tick's setpoint was left unsent to shorten the arm's queue.
    pub trimmed: bool,
}

/// Errors setting up a controller.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// The skill has a stroke the loop cannot run (wrong dimension).
    #[error("stroke {0}: the DMP must be 2-D (board x, y)")]
    Dimension(usize),
    /// A frame could not be built.
    #[error("DMP frame: {0}")]
    Dmp(#[from] crate::dmp::DmpError),
}

/// Most setpoints left unsent in a session to shorten the arm's queue (below the Elite EC's
/// 3-point prefill at the 24 ms look-ahead, so trims alone never empty it).
pub const MAX_BUFFER_TRIMS: u32 = 2;

/// A setpoint is left unsent only while the pen tip's speed (base frame) is under this fraction
/// of the acceleration limit times a period: the skipped sample then adds at most this fraction
/// of the limit to the commanded acceleration.
pub const TRIM_ACCEL_FRACTION: f64 = 0.05;

/// State of the queue trimming (see [`Controller::set_buffer_trim`]).
#[derive(Debug, Clone)]
struct BufferTrim {
    /// The arm's delay with its queue at the prefill depth, s.
    expected_delay_s: f64,
    /// Session time of the last trim, s.
    last_s: f64,
    /// Trims so far.
    count: u32,
    /// The measured delay before the last trim, s, until a fresh measurement checks it.
    before_s: Option<f64>,
    /// A trim did not shorten the delay: no more trims.
    disabled: bool,
}

/// The control loop's state between ticks. A clone is cheap (the skill is shared) and
/// independent of the original: [`Controller::rehearse`] runs ticks on one.
#[derive(Clone)]
pub struct Controller {
    /// Read-only after construction, so shared by clones.
    skill: Arc<Skill>,
    plan: Plan,
    mode: SessionMode,
    predict: bool,
    /// The prediction's look-ahead from the model: period + arm lag + smoother lag, s.
    lookahead_s: f64,
    /// The arm's delay measured from its feedback, when the profile asks for it.
    arm_delay: Option<ArmDelayEstimator>,
    /// Keeping a buffering controller's queue short, when the arm has one.
    trim: Option<BufferTrim>,
    /// The previous tick's commanded pen tip, base frame (mm), if it computed one.
    prev_tool_base_mm: Option<Point3<f64>>,
    period_s: f64,
    loss_timeout_s: f64,
    max_speed_mm_s: f64,
    max_rate_deg_s: f64,
    /// Tool yaw about the board normal, chosen to match the arm's start orientation.
    board_from_tool_rot: UnitQuaternion<f64>,
    nominal_base_from_board: Isometry3<f64>,
    kin: Kinematics,
    limits: Limits,
    last_joints: JointsRad,
    safety: Safety,
    start_requested: bool,
    pending_stop: Option<(StopCause, f64)>,
    segment: usize,
    segment_t_s: f64,
    dmp_state: Option<DmpState>,
    identity2: Frame,
    /// 0 = pen where the plan says, 1 = fully lifted by a hold.
    hold_lift: f64,
    /// Plan speed (0..1): ramps down over `lift_time_s` when a hold begins and up again after
    /// the pen is back down, so the pen never stops dead.
    rate: f64,
    /// Blend from the previous estimate's prediction to the newest over `blend_s` after each
    /// new measurement (spreads the correction instead of a jump): (previous, blend start time).
    blend_from: Option<(BoardEstimate, f64)>,
    /// The estimate seen last tick.
    last_estimate: Option<BoardEstimate>,
    /// Duration of the blend, s (profile `tracking.blend_ms`; 0 = none).
    blend_s: f64,
    /// Time constant of the velocity decay assumed by the prediction, s (0 = constant twist).
    velocity_decay_s: f64,
    /// Critically damped smoother of the board pose: natural frequency, rad/s.
    smooth_omega: f64,
    /// Largest pen-tip acceleration the smoother may add, mm/s² (half the tool limit).
    smooth_accel_budget_mm_s2: f64,
    /// Smoothed pose and its twist (base frame: mm/s, rad/s).
    smoothed: Option<(Isometry3<f64>, Vector3<f64>, Vector3<f64>)>,
    /// Transitions caused between ticks (arm failures), emitted with the next tick.
    pending_transitions: Vec<Transition>,
    /// Last commanded board point (for holds: lift from here), board mm.
    last_board_mm: [f64; 3],
    /// A rehearsal's copy: its transitions are not logged (they are not the session's).
    rehearsal: bool,
}

impl std::fmt::Debug for Controller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Controller")
            .field("mode", &self.mode)
            .field("segment", &self.segment)
            .field("state", self.safety.state())
            .finish_non_exhaustive()
    }
}

/// Share of `max_tool_accel_mm_s2` the setpoint shaper lets through (the rest is margin).
const ACCEL_SHAPING_FRACTION: f64 = 0.95;

fn smooth(x: f64) -> f64 {
    super::plan::min_jerk(x)
}

impl Controller {
    /// A controller for `skill` with `plan`, starting from joints `start_joints` (rad).
    /// `kin` must carry the pen as its TCP (`Kinematics::with_tool(pen.tool_offset_mm)`).
    pub fn new(
        profile: &Profile,
        skill: Skill,
        plan: Plan,
        kin: Kinematics,
        start_joints: JointsRad,
    ) -> Result<Self, ControlError> {
        for (i, s) in skill.strokes.iter().enumerate() {
            if s.dmp.dim() != 2 {
                return Err(ControlError::Dimension(i));
            }
        }
        let period_s = profile.control_period_s();
        let start_board_mm = plan.segments.first().map_or([0.0; 3], |s| s.from_board_mm);
        let nominal = profile.board.base_from_board.isometry();
        // Keep the tool's yaw about the board normal where the arm starts (least wrist motion).
        let start_tcp = kin.fk(&start_joints);
        let rel = nominal.rotation.inverse() * start_tcp.rotation;
        let x = rel * Vector3::x();
        let yaw = x.y.atan2(x.x);
        let mut limits = Limits::new(profile.robot.limits.clone(), period_s);
        limits.start_from(&(start_tcp * Point3::origin()), &start_joints);
        Ok(Self {
            skill: Arc::new(skill),
            plan,
            mode: profile.session.mode,
            predict: profile.tracking.predict,
            lookahead_s: period_s + 2.0 / (std::f64::consts::TAU * profile.tracking.smoothing_hz),
            arm_delay: profile
                .tracking
                .measure_arm_delay
                .then(|| ArmDelayEstimator::new(period_s, 2.0 * period_s + 0.05)),
            trim: None,
            prev_tool_base_mm: None,
            period_s,
            loss_timeout_s: profile.tracking.loss_timeout_ms / 1000.0,
            max_speed_mm_s: profile.tracking.max_board_speed_mm_s,
            max_rate_deg_s: profile.tracking.max_board_rate_deg_s,
            board_from_tool_rot: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            nominal_base_from_board: nominal,
            kin,
            limits,
            last_joints: start_joints,
            safety: Safety::new(profile.session.auto_resume),
            start_requested: false,
            pending_stop: None,
            segment: 0,
            segment_t_s: 0.0,
            dmp_state: None,
            identity2: Frame::identity(2),
            hold_lift: 0.0,
            rate: 1.0,
            pending_transitions: Vec::new(),
            blend_from: None,
            last_estimate: None,
            blend_s: profile.tracking.blend_ms / 1000.0,
            velocity_decay_s: profile.tracking.velocity_decay_ms / 1000.0,
            smooth_omega: std::f64::consts::TAU * profile.tracking.smoothing_hz,
            smooth_accel_budget_mm_s2: 0.5 * profile.robot.limits.max_tool_accel_mm_s2,
            smoothed: None,
            last_board_mm: start_board_mm,
            rehearsal: false,
        })
    }

    /// Extra time the board estimate is predicted beyond the command time, s (the arm's lag, as
    /// modelled); used until the arm's delay has been measured, if the profile measures it.
    /// The measured delay is searched up to twice the modelled one plus two periods.
    pub fn set_lookahead_s(&mut self, lookahead_s: f64) {
        self.lookahead_s = self.period_s + lookahead_s.max(0.0) + 2.0 / self.smooth_omega;
        if self.arm_delay.is_some() {
            let max_s = (2.0 * (lookahead_s.max(0.0) + self.period_s)).max(0.04);
            self.arm_delay = Some(ArmDelayEstimator::new(self.period_s, max_s));
        }
    }

    /// For an arm that queues the streamed points (the Elite EC's transparent transmission):
    /// `expected_delay_s` is its delay with the queue at its prefill depth, s (the modelled lag
    /// and the hand-off, without the model look-ahead's extra period). When the measured delay
    /// is over it by more than 0.6 of a period, the queue holds a point too many (a late tick or
    /// a burst at the start sent two at once, and the controller plays one per period, so the
    /// extra point stays and delays everything after it by a period): one setpoint is then left
    /// unsent, while writing with the pen up and the pen tip nearly at rest in the base frame
    /// (under [`TRIM_ACCEL_FRACTION`] of the acceleration limit times a period, so the skipped
    /// sample is a step of a few hundredths of a mm). At most [`MAX_BUFFER_TRIMS`] per session,
    /// at least a second apart; after a trim the delay is measured afresh, and if it did not fall
    /// by half a period there is no further trim. Needs `tracking.measure_arm_delay`.
    pub fn set_buffer_trim(&mut self, expected_delay_s: f64) {
        self.trim = Some(BufferTrim {
            expected_delay_s,
            last_s: f64::NEG_INFINITY,
            count: 0,
            before_s: None,
            disabled: false,
        });
    }

    /// Whether this tick's setpoint is to be left unsent to shorten the arm's queue; `tool_speed_mm_s`
    /// is the pen tip's commanded speed in the base frame, mm/s.
    fn trim_now(&mut self, t_s: f64, pen: PenState, tool_speed_mm_s: f64) -> bool {
        let writing = matches!(self.safety.state(), SafetyState::Writing) && self.pending_stop.is_none();
        let period = self.period_s;
        let max_speed = TRIM_ACCEL_FRACTION * self.limits.config().max_tool_accel_mm_s2 * period;
        let (Some(trim), Some(est)) = (self.trim.as_mut(), self.arm_delay.as_mut()) else { return false };
        let Some(d) = est.delay_s().filter(|_| est.is_measured()) else { return false };
        if let Some(before) = trim.before_s.take()
            && before - d < 0.5 * period
        {
            trim.disabled = true; // the excess was not a queued point
        }
        if trim.disabled
            || !writing
            || pen != PenState::Up
            || tool_speed_mm_s > max_speed
            || trim.count >= MAX_BUFFER_TRIMS
            || t_s - trim.last_s < 1.0
            || d <= trim.expected_delay_s + 0.6 * period
        {
            return false;
        }
        trim.count += 1;
        trim.last_s = t_s;
        trim.before_s = Some(d);
        est.restart(period);
        true
    }

    /// The arm's delay measured from its feedback (setpoint's tick → joints there), s, if the
    /// profile measures it and the arm has moved enough to tell.
    pub fn measured_arm_delay_s(&self) -> Option<f64> {
        self.arm_delay.as_ref().and_then(ArmDelayEstimator::delay_s)
    }

    /// How far ahead of the tick the board pose is predicted, s: the measured arm delay plus the
    /// smoother's lag, else the model's look-ahead.
    fn horizon_s(&self) -> f64 {
        match self.measured_arm_delay_s() {
            Some(d) => d + 2.0 / self.smooth_omega,
            None => self.lookahead_s,
        }
    }

    /// The safety state.
    pub fn state(&self) -> &SafetyState {
        self.safety.state()
    }

    /// The plan being followed.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The skill being written.
    pub fn skill(&self) -> &Skill {
        &self.skill
    }

    /// The current segment index.
    pub fn segment_index(&self) -> usize {
        self.segment
    }

    /// Stops the session from outside a tick (arm task failure); the transition is reported
    /// with the next tick.
    pub fn external_stop(&mut self, t_s: f64, cause: StopCause) {
        let mut tr = Vec::new();
        self.stop(t_s, cause, &mut tr);
        self.pending_transitions.extend(tr);
    }

    /// Maps an arm error to its stop cause.
    pub fn stop_cause_of(e: &crate::arm::ArmError) -> StopCause {
        use crate::arm::ArmError as E;
        match e {
            E::Connection(_) | E::Timeout { .. } => StopCause::Disconnected(e.to_string()),
            E::Limit(v) => StopCause::LimitViolation(v.to_string()),
            // The stop cause's own text says "arm fault: ".
            E::Fault(m) => StopCause::ArmFault(m.clone()),
            _ => StopCause::ArmFault(e.to_string()),
        }
    }

    fn event(&mut self, t_s: f64, e: SafetyEvent, out: &mut Vec<Transition>) {
        if let Ok(Some(tr)) = self.safety.handle(t_s, e) {
            if !self.rehearsal {
                tracing::info!(t_s, from = tr.from.name(), to = ?tr.to, "safety transition");
            }
            out.push(tr);
        }
    }

    fn stop(&mut self, t_s: f64, cause: StopCause, out: &mut Vec<Transition>) {
        self.event(t_s, SafetyEvent::Stop(cause), out);
    }

    /// Runs the tick at session time `t_s` on a copy of the controller and throws the copy
    /// away: the controller is unchanged and nothing is logged. The real-time loop calls this
    /// just before a tick's deadline with the latest inputs, so that the tick itself runs from
    /// warm caches (code, skill, plan and estimator state) instead of paying their misses after
    /// the deadline. Unlike [`Self::tick`] it allocates (the copy's plan, estimator and DMP
    /// state; the skill is shared): call it before the deadline, not in the tick.
    pub fn rehearse(&self, t_s: f64, estimate: &BoardEstimate, arm: Option<&ArmFeedback>) {
        let mut copy = self.clone();
        copy.rehearsal = true;
        std::hint::black_box(copy.tick(t_s, estimate, arm, &[]));
    }

    /// Runs one tick at session time `t_s` with the latest estimate, arm feedback and operator
    /// commands. Never blocks; allocation is limited to the DMP frame and the transitions list.
    pub fn tick(
        &mut self,
        t_s: f64,
        estimate: &BoardEstimate,
        arm: Option<&ArmFeedback>,
        commands: &[OperatorCommand],
    ) -> TickOutcome {
        let mut tr = std::mem::take(&mut self.pending_transitions);
        for c in commands {
            match c {
                OperatorCommand::Arm => self.event(t_s, SafetyEvent::Arm, &mut tr),
                OperatorCommand::Start => self.start_requested = true,
                OperatorCommand::Pause => self.event(t_s, SafetyEvent::Hold(HoldCause::Operator), &mut tr),
                OperatorCommand::Resume => self.event(t_s, SafetyEvent::OperatorResume, &mut tr),
                OperatorCommand::Abort => self.stop(t_s, StopCause::Abort, &mut tr),
                OperatorCommand::Interrupt => {
                    if self.pending_stop.is_none() && !self.safety.state().is_stopped() {
                        self.pending_stop = Some((StopCause::Interrupted, t_s));
                    }
                }
            }
        }
        if let Some(fault) = arm.and_then(|a| a.fault.clone()) {
            self.stop(t_s, StopCause::ArmFault(fault), &mut tr);
        }
        if let (Some(est), Some(fb)) = (self.arm_delay.as_mut(), arm) {
            est.observe(t_s - fb.age_s, &fb.joints_rad);
        }

        // Tracking health.
        let age_s = if estimate.tracked { estimate.age_s(t_s) } else { f64::INFINITY };
        let tracking_hold = if age_s > self.loss_timeout_s {
            Some(HoldCause::TrackingLost { age_ms: if age_s.is_finite() { age_s * 1000.0 } else { -1.0 } })
        } else if estimate.speed_mm_s() > self.max_speed_mm_s || estimate.rate_deg_s() > self.max_rate_deg_s {
            Some(HoldCause::BoardTooFast {
                speed_mm_s: estimate.speed_mm_s(),
                rate_deg_s: estimate.rate_deg_s(),
            })
        } else {
            None
        };
        if self.start_requested
            && matches!(self.safety.state(), SafetyState::Armed)
            && tracking_hold.is_none()
        {
            self.start_requested = false;
            self.event(t_s, SafetyEvent::Start, &mut tr);
        }
        if matches!(self.safety.state(), SafetyState::Writing | SafetyState::Holding { .. }) {
            match &tracking_hold {
                Some(c) => self.event(t_s, SafetyEvent::Hold(c.clone()), &mut tr),
                None => self.event(t_s, SafetyEvent::TrackingOk, &mut tr),
            }
        }

        let state = self.safety.state().clone();
        let holding = matches!(state, SafetyState::Holding { .. }) || self.pending_stop.is_some();
        let pose = self.board_pose(t_s, estimate, holding);
        if tr.iter().any(|x| matches!(x.to, SafetyState::Writing) && matches!(x.from, SafetyState::Armed)) {
            // Anchor the approach at where the pen really is on the board as seen now.
            let tip = pose.inverse() * (self.kin.fk(&self.last_joints) * Point3::origin());
            if let Some(first) = self.plan.segments.first_mut() {
                first.from_board_mm = [tip.x, tip.y, tip.z];
            }
        }

        // Pen lift of holds: up while holding, down again before the plan continues.
        let lift_rate = self.period_s / self.plan.lift_time_s;
        let moving = matches!(state, SafetyState::Writing | SafetyState::Holding { .. });
        if moving {
            if holding {
                self.hold_lift = (self.hold_lift + lift_rate).min(1.0);
            } else {
                self.hold_lift = (self.hold_lift - lift_rate).max(0.0);
            }
        }
        if let Some((cause, _)) = self.pending_stop.clone()
            && (self.hold_lift >= 1.0 || !moving)
        {
            self.pending_stop = None;
            self.stop(t_s, cause, &mut tr);
        }

        let writing = matches!(self.safety.state(), SafetyState::Writing) && self.pending_stop.is_none();
        if writing && self.hold_lift == 0.0 {
            self.rate = (self.rate + lift_rate).min(1.0);
        } else if !writing {
            self.rate = (self.rate - lift_rate).max(0.0);
        }
        let advance_s = if writing || holding { self.rate * self.period_s } else { 0.0 };
        let (mut board_pt, seg_kind) = match self.advance_plan(advance_s, &pose, arm) {
            Ok(v) => v,
            Err(e) => {
                self.stop(t_s, StopCause::LimitViolation(format!("DMP step failed: {e}")), &mut tr);
                (self.last_board_mm, None)
            }
        };
        if seg_kind.is_none() && matches!(self.safety.state(), SafetyState::Writing) {
            self.stop(t_s, StopCause::Completed, &mut tr);
        }
        // Hold overlay: lift to lift height (never push the pen lower than planned).
        let lift_z = -self.plan.lift_height_mm;
        if self.hold_lift > 0.0 && board_pt[2] > lift_z {
            board_pt[2] += (lift_z - board_pt[2]) * smooth(self.hold_lift);
        }

        let state = self.safety.state().clone();
        let pen = if board_pt[2] >= self.plan.write_z_mm - 1e-9 {
            PenState::Down
        } else if board_pt[2] <= lift_z + 1e-9 {
            PenState::Up
        } else {
            PenState::Moving
        };
        let mut out = TickOutcome {
            t_s,
            setpoint_rad: None,
            tool_base_mm: None,
            target_board_mm: board_pt,
            used_base_from_board: pose,
            segment: seg_kind,
            pen,
            state: state.clone(),
            transitions: Vec::new(),
            arm_delay_ms: None,
            trimmed: false,
        };
        let mut computed = None;
        if matches!(state, SafetyState::Writing | SafetyState::Holding { .. }) {
            // The stroke's acceleration and the board correction's are each within budget, but
            // their sum may not be: shape the pen point to stay under the limit (95 %) rather
            // than stop the session; every other limit is still checked below.
            let wanted = pose * Point3::from(board_pt);
            let tool = self.limits.accel_bounded(&wanted, ACCEL_SHAPING_FRACTION);
            let tcp = Isometry3::from_parts(
                Translation3::from(tool.coords),
                pose.rotation * self.board_from_tool_rot,
            );
            out.tool_base_mm = Some([tool.x, tool.y, tool.z]);
            let tool_speed_mm_s =
                self.prev_tool_base_mm.map_or(f64::INFINITY, |p| (tool - p).norm() / self.period_s);
            self.prev_tool_base_mm = Some(tool);
            match self.kin.ik(&tcp, &self.last_joints) {
                Err(e) => {
                    self.stop(t_s, StopCause::LimitViolation(format!("no inverse kinematics: {e}")), &mut tr)
                }
                Ok(q) => match self.limits.check(&tool, &q) {
                    Err(v) => self.stop(t_s, StopCause::LimitViolation(v.to_string()), &mut tr),
                    Ok(()) => {
                        self.last_joints = q;
                        self.last_board_mm = board_pt;
                        computed = Some(q);
                        out.trimmed = self.trim_now(t_s, pen, tool_speed_mm_s);
                        if !out.trimmed {
                            out.setpoint_rad = Some(q);
                        }
                    }
                },
            }
        }
        if computed.is_none() {
            self.prev_tool_base_mm = None;
        }
        if let Some(est) = self.arm_delay.as_mut() {
            est.record_setpoint(t_s, computed.as_ref());
        }
        out.arm_delay_ms = self.measured_arm_delay_s().map(|d| d * 1000.0);
        out.state = self.safety.state().clone();
        out.transitions = tr;
        out
    }

    /// The board pose for this tick: predicted to the command time (unless holding or
    /// prediction is off), blended smoothly from the previous estimate after a new one.
    fn board_pose(&mut self, t_s: f64, estimate: &BoardEstimate, holding: bool) -> Isometry3<f64> {
        let horizon_s = self.horizon_s();
        let at = |e: &BoardEstimate| {
            if holding || !self.predict {
                e.base_from_board
            } else {
                e.predict_decaying(t_s + horizon_s, self.velocity_decay_s)
            }
        };
        if self.blend_s > 0.0
            && let Some(prev) = self.last_estimate
            && prev.stamp_s != estimate.stamp_s
            && prev.tracked
            && estimate.tracked
        {
            // Start the blend from the pose this tick would have used with the old estimate
            // (itself possibly mid-blend).
            let from = match self.blend_from {
                Some((old, t0)) => {
                    let w = smooth((t_s - t0) / self.blend_s);
                    let (a, b) = (at(&old), at(&prev));
                    let mut e = prev;
                    e.base_from_board = a.lerp_slerp(&b, w);
                    e.stamp_s = if holding || !self.predict { prev.stamp_s } else { t_s + horizon_s };
                    // The origin's velocity as the twist has turned it by the new stamp.
                    e.linear_velocity_mm_s = prev.predicted(e.stamp_s).linear_velocity_mm_s;
                    e.angular_velocity_rad_s = prev.angular_velocity_rad_s;
                    e
                }
                None => prev,
            };
            self.blend_from = Some((from, t_s));
        }
        self.last_estimate = Some(*estimate);
        let target = at(estimate);
        let blended = match self.blend_from {
            Some((old, t0)) if t_s - t0 < self.blend_s => {
                let w = smooth((t_s - t0) / self.blend_s);
                at(&old).lerp_slerp(&target, w)
            }
            _ => target,
        };
        self.smooth(blended)
    }

    /// One tick of the critically damped second-order smoother (x'' = ω²(u − x) − 2ωx').
    fn smooth(&mut self, u: Isometry3<f64>) -> Isometry3<f64> {
        let Some((x, v, w)) = self.smoothed else {
            self.smoothed = Some((u, Vector3::zeros(), Vector3::zeros()));
            return u;
        };
        let (om, dt) = (self.smooth_omega, self.period_s);
        // The pen point relative to the board origin, base frame: where the acceleration counts.
        let lever = x.rotation * Vector3::new(self.last_board_mm[0], self.last_board_mm[1], 0.0);
        // Exact enough for ω·dt < 1: semi-implicit Euler with sub-steps.
        let n = ((om * dt) / 0.2).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        let (mut x, mut v, mut w) = (x, v, w);
        for _ in 0..n {
            let et = u.translation.vector - x.translation.vector;
            let er = (u.rotation * x.rotation.inverse()).scaled_axis();
            let mut at = et * (om * om) - v * (2.0 * om);
            let mut ar = er * (om * om) - w * (2.0 * om);
            // Saturate: the board motion may take at most `smooth_accel_budget_mm_s2` of the
            // pen's acceleration (the rest is the stroke's own), so a sharp camera correction
            // is spread out instead of tripping the tool limits.
            let pen_accel = (at + ar.cross(&lever)).norm();
            if pen_accel > self.smooth_accel_budget_mm_s2 {
                let k = self.smooth_accel_budget_mm_s2 / pen_accel;
                at *= k;
                ar *= k;
            }
            v += at * h;
            w += ar * h;
            x = Isometry3::from_parts(
                Translation3::from(x.translation.vector + v * h),
                UnitQuaternion::from_scaled_axis(w * h) * x.rotation,
            );
        }
        self.smoothed = Some((x, v, w));
        x
    }

    /// The board point of the plan now (advancing one period if `advance`).
    fn advance_plan(
        &mut self,
        advance_s: f64,
        pose: &Isometry3<f64>,
        arm: Option<&ArmFeedback>,
    ) -> Result<([f64; 3], Option<SegmentKind>), crate::dmp::DmpError> {
        loop {
            let Some(seg) = self.plan.segments.get(self.segment).copied() else {
                return Ok((self.last_board_mm, None));
            };
            match seg.kind {
                SegmentKind::Stroke { stroke } => {
                    let s = &self.skill.strokes[stroke];
                    let z = seg.from_board_mm[2];
                    let paper_frame = match self.mode {
                        SessionMode::Board => None,
                        SessionMode::Paper => Some(self.paper_frame(pose)?),
                    };
                    let frame = paper_frame.as_ref().unwrap_or(&self.identity2);
                    if self.dmp_state.is_none() {
                        self.dmp_state = Some(s.dmp.initial_state_in(frame)?);
                    }
                    let Some(state) = self.dmp_state.as_mut() else { unreachable!() };
                    if advance_s > 0.0 {
                        if s.dmp.is_done(state) {
                            self.dmp_state = None;
                            self.segment += 1;
                            self.segment_t_s = 0.0;
                            continue;
                        }
                        let measured = arm.map(|a| {
                            let tip = self.kin.flange_from_tcp;
                            let p = match self.mode {
                                SessionMode::Board => {
                                    pose.inverse() * (a.base_from_flange * tip) * Point3::origin()
                                }
                                SessionMode::Paper => {
                                    self.nominal_base_from_board.inverse()
                                        * (a.base_from_flange * tip)
                                        * Point3::origin()
                                }
                            };
                            [p.x, p.y]
                        });
                        s.dmp.step(state, advance_s, frame, measured.as_ref().map(|m| &m[..]))?;
                    }
                    let y = state.position();
                    let pt = match self.mode {
                        SessionMode::Board => [y[0], y[1], z],
                        SessionMode::Paper => {
                            // The DMP point lives in the nominal board plane; express it on the
                            // current board and set the pen height there.
                            let base = self.nominal_base_from_board * Point3::new(y[0], y[1], 0.0);
                            let b = pose.inverse() * base;
                            [b.x, b.y, z]
                        }
                    };
                    return Ok((pt, Some(seg.kind)));
                }
                _ => {
                    if advance_s > 0.0 {
                        if self.segment_t_s >= seg.duration_s {
                            self.segment += 1;
                            self.segment_t_s = 0.0;
                            continue;
                        }
                        self.segment_t_s = (self.segment_t_s + advance_s).min(seg.duration_s);
                    }
                    return Ok((seg.line_point(self.segment_t_s), Some(seg.kind)));
                }
            }
        }
    }

    /// The paper's R, t: the board's in-plane motion from its nominal pose, as a 2-D frame.
    fn paper_frame(&self, pose: &Isometry3<f64>) -> Result<Frame, crate::dmp::DmpError> {
        let rel = self.nominal_base_from_board.inverse() * pose;
        let x = rel.rotation * Vector3::x();
        let theta = x.y.atan2(x.x);
        let t = rel.translation.vector;
        Frame::from_angle_2d(theta, [t.x, t.y], 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::Controller;
    use crate::arm::ArmError;
    use crate::session::record::state_text;
    use crate::session::safety::{SafetyState, StopCause};

    #[test]
    fn an_arm_fault_is_named_once() {
        let cause = Controller::stop_cause_of(&ArmError::Fault("monitor state stale".into()));
        assert_eq!(cause, StopCause::ArmFault("monitor state stale".into()));
        let text = state_text(&SafetyState::Stopped { cause });
        assert_eq!(text.matches("arm fault").count(), 1, "{text}");
    }
}
