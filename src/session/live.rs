//! The wiring of a live session and its two runners.
//!
//! [`spawn`] (real time): a tracker task (tokio; in simulation it also moves the simulated board)
//! publishes [`BoardEstimate`]s on a `watch`; the control loop runs on its own `std::thread`
//! with absolute deadlines at `robot.control_rate_hz`, reads the latest estimate and arm state
//! without blocking, and `try_send`s each setpoint to the arm task (bounded; never blocks) and
//! each tick record to the recorder thread and the UI telemetry (dropped rather than blocking).
//! The [`SessionHandle`] is what the console drives: arm, start, pause, resume, abort,
//! interrupt, a telemetry receiver and a status snapshot.
//!
//! [`run_simulated`] (simulated clock): the same controller, board simulation, camera, tracker
//! and simulated arm stepped in lockstep on one thread with a simulated clock: deterministic
//! and fast, for tests.

use std::path::PathBuf;
use std::pin::pin;
use std::sync::Arc;
use std::task::{Context, Poll, Waker};
use std::time::{Duration, Instant};

use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use tokio::sync::{mpsc, watch};

use super::control::{ArmFeedback, Controller, OperatorCommand, PenState, TickOutcome};
use super::plan::{Plan, PlanError, SegmentKind};
use super::record::{Header, Log, LogLine, LogWriter, RecordError, Report, TickRecord, report};
use super::safety::{SafetyState, StopCause};
use crate::arm::kinematics::{Kinematics, KinematicsError};
use crate::arm::sim::{SimArm, SimArmFaults};
use crate::arm::{Arm, ArmError, ArmState, JointsRad};
use crate::board::BoardEstimate;
use crate::board::pose::PoseMeasurement;
use crate::board::sim::{BoardSim, BoardSimError, SimCamera, Tracker, WriterContext};
use crate::dmp::Skill;
use crate::profile::{Profile, RobotKind};

/// Errors setting up or running a session.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The arm's kinematics cannot be built from the profile.
    #[error("kinematics: {0}")]
    Kinematics(#[from] KinematicsError),
    /// The plan cannot be made.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The controller cannot run the skill.
    #[error(transparent)]
    Control(#[from] super::control::ControlError),
    /// The board simulation cannot start.
    #[error(transparent)]
    BoardSim(#[from] BoardSimError),
    /// The log cannot be written or read.
    #[error(transparent)]
    Record(#[from] RecordError),
    /// The arm failed to start.
    #[error("arm: {0}")]
    Arm(#[from] ArmError),
    /// This combination is not available (e.g. a real camera without the `opencv` feature).
    #[error("not available: {0}")]
    Unsupported(String),
    /// The rendered camera cannot start (feature `opencv`).
    #[cfg(feature = "opencv")]
    #[error("rendered camera: {0}")]
    Vision(#[from] crate::board::camera::VisionError),
    /// A thread of the session panicked or could not start.
    #[error("session thread failed: {0}")]
    Thread(String),
}

/// Options of a session beyond the profile (CLI flags, tests).
#[derive(Debug, Clone, Default)]
pub struct SessionOptions {
    /// Folder for `session.jsonl` (none: no log).
    pub out_dir: Option<PathBuf>,
    /// Character written (for the header and report).
    pub character: Option<String>,
    /// Profile name (for the header).
    pub profile_name: String,
    /// Arm and start at once (headless `write`); otherwise the operator does.
    pub auto_start: bool,
    /// Operator commands at session times (tests, demos), s.
    pub scripted_commands: Vec<(f64, OperatorCommand)>,
    /// Intervals in which the simulated camera sees no markers, s.
    pub occlusions: Vec<(f64, f64)>,
    /// Faults the simulated arm injects.
    pub arm_faults: SimArmFaults,
    /// Publish the true board pose as the estimate (no camera): perfect tracking.
    pub perfect_tracking: bool,
    /// Give up (abort) after this much session time, s; default: 3 × plan duration + 30 s.
    pub max_duration_s: Option<f64>,
}

/// What a finished session returns.
#[derive(Debug, Clone)]
pub struct SessionResult {
    /// The report (computed from the log when there is one).
    pub report: Report,
    /// The log file, if one was written.
    pub log_path: Option<PathBuf>,
    /// Final safety state.
    pub final_state: SafetyState,
}

/// A snapshot of the session for the console.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StatusSnapshot {
    /// Session time, s.
    pub t_s: f64,
    /// Safety state.
    pub state: SafetyState,
    /// Current segment.
    pub segment: Option<SegmentKind>,
    /// Segment index and count.
    pub progress: (usize, usize),
    /// Pen state.
    pub pen: PenState,
    /// Whether the board is tracked.
    pub tracked: bool,
    /// Ticks so far.
    pub ticks: u64,
}

impl StatusSnapshot {
    fn initial(segments: usize) -> Self {
        Self {
            t_s: 0.0,
            state: SafetyState::Disarmed,
            segment: None,
            progress: (0, segments),
            pen: PenState::Up,
            tracked: false,
            ticks: 0,
        }
    }
}

/// The kinematics of the profile's arm with the pen as TCP.
pub fn kinematics(profile: &Profile) -> Result<Kinematics, LiveError> {
    Ok(Kinematics::for_robot(&profile.robot)?.with_tool(profile.pen.tool_offset_mm))
}

/// The home joints of the profile, rad.
pub fn home_joints(profile: &Profile) -> JointsRad {
    profile.robot.home_joints_deg.map(f64::to_radians)
}

/// The log header of a session: mode, disturbance, arm, tool offset and the intended strokes.
pub fn header(profile: &Profile, skill: &Skill, opts: &SessionOptions) -> Header {
    let s = &profile.session;
    Header {
        version: 1,
        character: opts.character.clone().or_else(|| skill.character.clone()),
        mode: format!("{:?}", s.mode).to_lowercase(),
        predict: profile.tracking.predict,
        disturbance: format!("{:?}", s.disturbance).to_lowercase(),
        seed: s.seed,
        robot: format!("{:?}", profile.robot.kind),
        period_s: profile.control_period_s(),
        tool_offset_mm: profile.pen.tool_offset_mm,
        strokes_mm: skill.strokes.iter().map(|s| s.demo_path_mm.clone()).collect(),
        profile: opts.profile_name.clone(),
    }
}

/// Fraction of the arm's joint speed for the point-to-point move to the approach pose.
pub const APPROACH_JOINT_SPEED_FRACTION: f64 = 0.5;

/// Joints (rad) that put the pen `pen.approach_height_mm` above the first stroke's start on the
/// nominal board, pointing into the board: the IK solution nearest `from` over tool yaws in 15°
/// steps. The session moves there point-to-point before streaming, whatever the home pose is.
pub fn approach_joints(profile: &Profile, skill: &Skill, from: &JointsRad) -> Result<JointsRad, LiveError> {
    let kin = kinematics(profile)?;
    let nominal = profile.board.base_from_board.isometry();
    let first = skill.strokes.first().map(|s| s.start_mm()).ok_or(PlanError::NoStrokes)?;
    let h = profile.pen.approach_height_mm.max(profile.pen.lift_height_mm);
    let p = nominal * Point3::new(first[0], first[1], -h);
    let mut best: Option<(f64, JointsRad)> = None;
    let mut last_err = None;
    for k in 0..24 {
        let yaw = (k as f64 * 15.0).to_radians();
        let rot =
            nominal.rotation * nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw);
        let tcp = nalgebra::Isometry3::from_parts(nalgebra::Translation3::from(p.coords), rot);
        match kin.ik(&tcp, from) {
            Ok(q) => {
                let d: f64 = q.iter().zip(from.iter()).map(|(a, b)| (a - b).powi(2)).sum();
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, q));
                }
            }
            Err(e) => last_err = Some(e),
        }
    }
    match (best, last_err) {
        (Some((_, q)), _) => Ok(q),
        (None, Some(e)) => Err(LiveError::Plan(PlanError::Invalid(format!(
            "the approach pose has no inverse kinematics: {e}"
        )))),
        (None, None) => {
            Err(LiveError::Plan(PlanError::Invalid("the approach pose has no inverse kinematics".into())))
        }
    }
}

/// How long after each control tick's deadline the arm task takes the queued setpoints. The
/// control thread does not wake the arm task (a cross-thread wake-up is a system call, 5–20 µs of
/// the tick here, 30–60 µs at its 99th percentile); the arm task runs on its own timer this far
/// behind the ticks (tokio's timer has 1 ms resolution), and the board prediction looks this much
/// further ahead. A tick later than this leaves its setpoint for the next pick-up, which sends both.
pub const ARM_HANDOFF_OFFSET: Duration = Duration::from_millis(1);

/// The delay from a streamed setpoint to the arm being there, s, for the board prediction:
/// the sim arm's lag, or for the Elite EC the transparent-transmission look-ahead less the
/// averaging window's centre (the controller averages each point with the queued ones after it).
pub fn arm_lag_s(profile: &Profile) -> f64 {
    let r = &profile.robot;
    match r.kind {
        RobotKind::Sim => profile.session.sim_arm_lag_ms / 1000.0,
        RobotKind::EliteEc | RobotKind::EliteEcEmulated => {
            let period = profile.control_period_s();
            let points = (r.tt_lookahead_ms / 1000.0 / period).round().max(1.0);
            let s = r.tt_smoothness.clamp(0.0, 0.99);
            (r.tt_lookahead_ms / 1000.0 - 0.5 * (points - 1.0) * period + period * s / (1.0 - s)).max(0.0)
        }
    }
}

/// Builds the plan and controller for a session starting at joints `start`, with the arm's
/// modelled delay `arm_delay_s` (s) for the prediction until it is measured.
fn controller(
    profile: &Profile,
    skill: &Skill,
    start: JointsRad,
    arm_delay_s: f64,
) -> Result<Controller, LiveError> {
    let kin = kinematics(profile)?;
    let nominal = profile.board.base_from_board.isometry();
    let tip = nominal.inverse() * (kin.fk(&start) * Point3::origin());
    let plan = Plan::new(skill, &profile.pen, [tip.x, tip.y, tip.z])?;
    let mut c = Controller::new(profile, skill.clone(), plan, kin, start)?;
    c.set_lookahead_s(arm_delay_s);
    Ok(c)
}

fn feedback(s: &ArmState, age_s: f64) -> ArmFeedback {
    ArmFeedback {
        joints_rad: s.joints_rad,
        base_from_flange: s.base_from_flange,
        age_s,
        fault: s.fault.clone().or_else(|| s.estop.then(|| "emergency stop".to_string())),
    }
}

#[allow(clippy::too_many_arguments)]
fn record(
    tick: u64,
    late_us: f64,
    compute_us: f64,
    o: TickOutcome,
    estimate: BoardEstimate,
    arm: Option<ArmFeedback>,
    truth: Option<BoardEstimate>,
    sent: bool,
) -> TickRecord {
    TickRecord {
        tick,
        t_s: o.t_s,
        late_us,
        compute_us,
        state: o.state,
        segment: o.segment,
        pen: o.pen,
        estimate,
        used_base_from_board: o.used_base_from_board,
        target_board_mm: o.target_board_mm,
        tool_base_mm: o.tool_base_mm,
        setpoint_rad: o.setpoint_rad,
        sent,
        arm,
        true_base_from_board: truth.map(|t| t.base_from_board),
        true_board: truth,
        transitions: o.transitions,
        arm_delay_ms: o.arm_delay_ms,
        trimmed: o.trimmed,
    }
}

/// Polls a future that never waits (the simulated arm's) to completion.
fn ready<F: std::future::Future>(f: F) -> Option<F::Output> {
    let mut f = pin!(f);
    match f.as_mut().poll(&mut Context::from_waker(Waker::noop())) {
        Poll::Ready(v) => Some(v),
        Poll::Pending => None,
    }
}

/// The camera of the simulated world, chosen by `camera.kind`.
enum WorldCamera {
    /// Pose measurements synthesised from the true pose.
    Sim(SimCamera),
    /// Rendered images through the real detector (feature `opencv`; about 15 ms per frame).
    #[cfg(feature = "opencv")]
    Rendered(Box<crate::board::camera::RenderedCamera>),
    /// Measurements from a camera running on its own thread (the real-time session's rendered
    /// camera), drained without blocking.
    #[cfg_attr(not(feature = "opencv"), allow(dead_code))]
    Feed(std::sync::mpsc::Receiver<PoseMeasurement>),
}

/// Refuses the camera kinds the simulated session cannot run.
fn check_camera(profile: &Profile) -> Result<(), LiveError> {
    use crate::profile::CameraKind;
    match profile.camera.kind {
        CameraKind::Sim => Ok(()),
        CameraKind::Rendered if cfg!(feature = "opencv") => Ok(()),
        CameraKind::Rendered => Err(LiveError::Unsupported(
            "camera.kind rendered needs the OpenCV detector: build scribe with `--features opencv`".into(),
        )),
        CameraKind::Opencv => Err(LiveError::Unsupported(
            "camera.kind opencv (a real camera) cannot watch the simulated board of this session: \
             use camera.kind sim or rendered"
                .into(),
        )),
    }
}

/// The simulated world: board, camera and tracker.
struct World {
    board: BoardSim,
    camera: WorldCamera,
    tracker: Tracker,
    perfect: bool,
}

impl World {
    fn new(profile: &Profile, opts: &SessionOptions) -> Result<Self, LiveError> {
        check_camera(profile)?;
        let nominal = profile.board.base_from_board.isometry();
        let camera = match profile.camera.kind {
            #[cfg(feature = "opencv")]
            crate::profile::CameraKind::Rendered => {
                let mut c = crate::board::camera::RenderedCamera::new(
                    &profile.camera,
                    &profile.board,
                    &profile.tracking,
                    profile.session.seed,
                )?;
                for (a, b) in &opts.occlusions {
                    c.add_occlusion(*a, *b);
                }
                WorldCamera::Rendered(Box::new(c))
            }
            _ => {
                let mut c = SimCamera::new(&profile.camera, profile.session.seed);
                for (a, b) in &opts.occlusions {
                    c.add_occlusion(*a, *b);
                }
                WorldCamera::Sim(c)
            }
        };
        Ok(Self {
            board: BoardSim::new(nominal, &profile.session)?,
            camera,
            tracker: Tracker::new(&profile.tracking, nominal),
            perfect: opts.perfect_tracking,
        })
    }

    /// Moves the world to `t_s`; returns the estimate to publish.
    fn step(&mut self, t_s: f64, ctx: &WriterContext) -> BoardEstimate {
        self.board.step_to(t_s, ctx);
        if self.perfect {
            // Perfect tracking still honours occlusions (tracking-loss tests).
            return self.board.truth();
        }
        let pose = self.board.base_from_board();
        let delivered: Vec<PoseMeasurement> = match &mut self.camera {
            WorldCamera::Sim(c) => {
                if t_s >= c.next_frame_s() {
                    c.capture(t_s, &pose);
                }
                c.deliver(t_s)
            }
            #[cfg(feature = "opencv")]
            WorldCamera::Rendered(c) => {
                if t_s >= c.next_frame_s() {
                    c.capture(t_s, &pose);
                }
                c.deliver(t_s)
            }
            WorldCamera::Feed(rx) => rx.try_iter().collect(),
        };
        for m in &delivered {
            self.tracker.update(m);
        }
        self.tracker.estimate()
    }

    /// Moves a CPU-heavy camera (the rendered one) to its own thread, fed with the true pose
    /// from `truth` (session clock from `epoch`); the world then drains its measurements. The
    /// thread ends when `truth`'s sender (the tracker task) is gone. None for the sim camera.
    fn offload_camera(
        &mut self,
        epoch: Instant,
        truth: watch::Receiver<BoardEstimate>,
    ) -> Result<Option<std::thread::JoinHandle<()>>, LiveError> {
        #[cfg(feature = "opencv")]
        if matches!(self.camera, WorldCamera::Rendered(_)) {
            let (tx, rx) = std::sync::mpsc::channel();
            let WorldCamera::Rendered(mut cam) = std::mem::replace(&mut self.camera, WorldCamera::Feed(rx))
            else {
                return Ok(None);
            };
            let thread = std::thread::Builder::new()
                .name("scribe-camera".into())
                .spawn(move || {
                    loop {
                        if truth.has_changed().is_err() {
                            break;
                        }
                        let t = epoch.elapsed().as_secs_f64();
                        if t >= cam.next_frame_s() {
                            let pose = truth.borrow().base_from_board;
                            cam.capture(t, &pose);
                        }
                        let now = epoch.elapsed().as_secs_f64();
                        for m in cam.deliver(now) {
                            if tx.send(m).is_err() {
                                return;
                            }
                        }
                        let wake =
                            cam.next_delivery_s().map_or(cam.next_frame_s(), |d| d.min(cam.next_frame_s()));
                        let wait = (wake - epoch.elapsed().as_secs_f64()).clamp(0.0, 0.05);
                        std::thread::sleep(Duration::from_secs_f64(wait));
                    }
                })
                .map_err(|e| LiveError::Thread(e.to_string()))?;
            return Ok(Some(thread));
        }
        let _ = (epoch, truth);
        Ok(None)
    }
}

fn writer_context(tip: Option<Point3<f64>>, segment: Option<SegmentKind>) -> WriterContext {
    WriterContext {
        pen_tip_base_mm: tip,
        stroke: match segment {
            Some(SegmentKind::Stroke { stroke }) => Some(stroke),
            _ => None,
        },
    }
}

fn initial_commands(opts: &SessionOptions) -> Vec<(f64, OperatorCommand)> {
    let mut c = Vec::new();
    if opts.auto_start {
        c.push((0.0, OperatorCommand::Arm));
        c.push((0.0, OperatorCommand::Start));
    }
    c.extend(opts.scripted_commands.iter().copied());
    c.sort_by(|a, b| a.0.total_cmp(&b.0));
    c
}

fn open_log(opts: &SessionOptions, h: &Header) -> Result<Option<(LogWriter, PathBuf)>, LiveError> {
    match &opts.out_dir {
        None => Ok(None),
        Some(dir) => {
            let path = dir.join("session.jsonl");
            let mut w = LogWriter::create(&path)?;
            w.write(&LogLine::Header(h.clone()))?;
            Ok(Some((w, path)))
        }
    }
}

fn finish_report(log_path: Option<PathBuf>, mem: Option<Log>) -> Result<SessionResult, LiveError> {
    let log = match (&log_path, mem) {
        (Some(p), _) => Log::read(p)?,
        (None, Some(l)) => l,
        (None, None) => return Err(LiveError::Thread("no log".into())),
    };
    let r = report(&log);
    Ok(SessionResult { final_state: r.final_state.clone(), report: r, log_path })
}

/// Runs a whole session on a simulated clock (in-process sim arm, simulated board and camera),
/// deterministically and as fast as the machine allows. Used by tests; the log and report are
/// the same format as a live session's.
pub fn run_simulated(
    profile: &Profile,
    skill: &Skill,
    opts: &SessionOptions,
) -> Result<SessionResult, LiveError> {
    let kin = kinematics(profile)?;
    let home = home_joints(profile);
    let fk_kin = kin.clone();
    let mut arm = SimArm::new(
        home,
        profile.session.sim_arm_lag_ms / 1000.0,
        Arc::new(move |q: &JointsRad| fk_kin.base_from_flange(q)),
    )
    .with_faults(opts.arm_faults);
    arm.use_simulated_clock();
    let period = profile.control_period_s();
    ready(arm.connect()).ok_or_else(|| LiveError::Thread("sim arm pending".into()))??;
    let start = approach_joints(profile, skill, &home)?;
    ready(arm.move_joints(start, APPROACH_JOINT_SPEED_FRACTION))
        .ok_or_else(|| LiveError::Thread("sim arm pending".into()))??;
    ready(arm.start_streaming(period)).ok_or_else(|| LiveError::Thread("sim arm pending".into()))??;
    let mut ctrl = controller(profile, skill, start, arm_lag_s(profile))?;
    let mut world = World::new(profile, opts)?;
    let h = header(profile, skill, opts);
    let mut log = open_log(opts, &h)?;
    let mut mem = Log { header: h, ticks: Vec::new(), end: None };
    let mut commands = initial_commands(opts);
    let max_t = opts.max_duration_s.unwrap_or(3.0 * ctrl.plan().duration_s() + 30.0);
    let mut segment = None;
    let mut tick = 0u64;
    loop {
        let t = tick as f64 * period;
        let state = arm.latest_state();
        let tip = state.as_ref().map(|s| s.base_from_flange * kin.flange_from_tcp * Point3::origin());
        let mut estimate = world.step(t, &writer_context(tip, segment));
        if world.perfect && opts.occlusions.iter().any(|(a, b)| (*a..*b).contains(&t)) {
            estimate = BoardEstimate {
                stamp_s: opts.occlusions.iter().map(|o| o.0).fold(0.0, f64::max),
                ..estimate
            };
        }
        let fb = state.as_ref().map(|s| feedback(s, 0.0));
        let due: Vec<OperatorCommand> = {
            let n = commands.partition_point(|(at, _)| *at <= t);
            commands.drain(..n).map(|(_, c)| c).collect()
        };
        let due = if t > max_t { vec![OperatorCommand::Abort] } else { due };
        let t0 = Instant::now();
        let out = ctrl.tick(t, &estimate, fb.as_ref(), &due);
        let mut sent = false;
        if let Some(sp) = out.setpoint_rad {
            match ready(arm.stream(sp)) {
                Some(Ok(())) => sent = true,
                Some(Err(e)) => ctrl.external_stop(t, Controller::stop_cause_of(&e)),
                None => {}
            }
        }
        let compute_us = t0.elapsed().as_secs_f64() * 1e6;
        segment = out.segment;
        let stopped = out.state.is_stopped();
        let rec = record(tick, 0.0, compute_us, out, estimate, fb, Some(world.board.truth()), sent);
        if let Some((w, _)) = log.as_mut() {
            w.write(&LogLine::Tick(Box::new(rec)))?;
        } else {
            mem.ticks.push(rec);
        }
        arm.advance(period);
        tick += 1;
        if stopped && ctrl.state().is_stopped() {
            break;
        }
    }
    let _ = ready(arm.stop_streaming());
    let _ = ready(arm.stop());
    let end = LogLine::End { state: ctrl.state().clone(), dropped_ticks: 0 };
    mem.end = Some((ctrl.state().clone(), 0));
    let path = match log {
        Some((mut w, p)) => {
            w.write(&end)?;
            Some(p)
        }
        None => None,
    };
    finish_report(path, Some(mem))
}

/// What the arm task shares with the control thread.
#[derive(Debug, Clone, Default)]
struct ArmLink {
    state: Option<ArmState>,
    failure: Option<StopCause>,
}

/// The handle of a running live session.
pub struct SessionHandle {
    commands: mpsc::Sender<OperatorCommand>,
    status: watch::Receiver<StatusSnapshot>,
    telemetry: Option<mpsc::Receiver<TickRecord>>,
    control: Option<std::thread::JoinHandle<Result<(SafetyState, u64), LiveError>>>,
    recorder: Option<std::thread::JoinHandle<Result<(), RecordError>>>,
    tasks: Vec<tokio::task::JoinHandle<()>>,
    arm_task: Option<tokio::task::JoinHandle<()>>,
    log_path: Option<PathBuf>,
    header: Header,
    emulator: Option<EmulatorGuard>,
    camera: Option<std::thread::JoinHandle<()>>,
}

impl std::fmt::Debug for SessionHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SessionHandle").field("status", &*self.status.borrow()).finish_non_exhaustive()
    }
}

impl SessionHandle {
    /// Sends an operator command (dropped if the session has ended or the queue is full).
    pub fn send(&self, c: OperatorCommand) -> bool {
        self.commands.try_send(c).is_ok()
    }
    /// Arms the session.
    pub fn arm(&self) -> bool {
        self.send(OperatorCommand::Arm)
    }
    /// Starts writing (after arming).
    pub fn start(&self) -> bool {
        self.send(OperatorCommand::Start)
    }
    /// Pauses (pen lifts, plan freezes).
    pub fn pause(&self) -> bool {
        self.send(OperatorCommand::Pause)
    }
    /// Resumes after a hold.
    pub fn resume(&self) -> bool {
        self.send(OperatorCommand::Resume)
    }
    /// Aborts / e-stop: stops now.
    pub fn abort(&self) -> bool {
        self.send(OperatorCommand::Abort)
    }
    /// Ctrl-C: lifts the pen, then stops.
    pub fn interrupt(&self) -> bool {
        self.send(OperatorCommand::Interrupt)
    }
    /// The latest status.
    pub fn status(&self) -> StatusSnapshot {
        self.status.borrow().clone()
    }
    /// A receiver of status changes.
    pub fn status_receiver(&self) -> watch::Receiver<StatusSnapshot> {
        self.status.clone()
    }
    /// Takes the telemetry receiver (tick records; dropped when the UI is slow).
    pub fn take_telemetry(&mut self) -> Option<mpsc::Receiver<TickRecord>> {
        self.telemetry.take()
    }
    /// The in-process emulator, when `robot.kind` is `elite-ec-emulated`.
    pub fn emulator(&self) -> Option<&EmulatorGuard> {
        self.emulator.as_ref()
    }
    /// The log file, if any.
    pub fn log_path(&self) -> Option<&PathBuf> {
        self.log_path.as_ref()
    }

    /// Waits for the session to end (stopped), shuts the tasks down, flushes the log and returns
    /// the report.
    pub async fn finish(mut self) -> Result<SessionResult, LiveError> {
        let control = self.control.take();
        let joined = tokio::task::spawn_blocking(move || control.map(|h| h.join()))
            .await
            .map_err(|e| LiveError::Thread(e.to_string()))?;
        let (state, dropped) = match joined {
            Some(Ok(r)) => r?,
            Some(Err(_)) => return Err(LiveError::Thread("the control thread panicked".into())),
            None => (SafetyState::Disarmed, 0),
        };
        // The control thread dropped the setpoint sender: the arm task stops the arm and ends.
        if let Some(t) = self.arm_task.take() {
            let _ = tokio::time::timeout(Duration::from_secs(2), t).await;
        }
        for t in self.tasks.drain(..) {
            t.abort();
        }
        // The camera thread ends once the tracker task (its truth feed) is gone.
        if let Some(c) = self.camera.take() {
            let _ = tokio::task::spawn_blocking(move || c.join()).await;
        }
        let recorder = self.recorder.take();
        let rec = tokio::task::spawn_blocking(move || recorder.map(|h| h.join()))
            .await
            .map_err(|e| LiveError::Thread(e.to_string()))?;
        if let Some(Ok(Err(e))) = rec {
            return Err(e.into());
        }
        let mem = Log { header: self.header.clone(), ticks: Vec::new(), end: Some((state, dropped)) };
        if let Some(emu) = self.emulator.take() {
            let _ = tokio::task::spawn_blocking(move || drop(emu)).await;
        }
        finish_report(self.log_path.clone(), Some(mem))
    }
}

/// Starts a live (real-time) session with the profile's arm (`sim`: the in-process sim arm) and
/// the simulated board and camera. Must be called inside a tokio runtime.
pub async fn spawn(
    profile: &Profile,
    skill: &Skill,
    opts: &SessionOptions,
) -> Result<SessionHandle, LiveError> {
    check_camera(profile)?;
    let kin = kinematics(profile)?;
    let home = home_joints(profile);
    match profile.robot.kind {
        RobotKind::Sim => {
            let fk_kin = kin.clone();
            let arm = SimArm::new(
                home,
                profile.session.sim_arm_lag_ms / 1000.0,
                Arc::new(move |q: &JointsRad| fk_kin.base_from_flange(q)),
            )
            .with_faults(opts.arm_faults);
            spawn_with_arm(profile, skill, opts, arm).await
        }
        RobotKind::EliteEc => {
            let arm = crate::arm::elite_ec::EliteEc::new(
                crate::arm::elite_ec::EliteEcConfig::from_robot(&profile.robot),
                Kinematics::for_robot(&profile.robot)?,
            );
            spawn_with_arm(profile, skill, opts, arm).await
        }
        RobotKind::EliteEcEmulated => {
            let emu = EmulatorGuard::start(profile)?;
            let arm = crate::arm::elite_ec::EliteEc::new(
                crate::arm::elite_ec::EliteEcConfig::with_addrs(
                    &profile.robot,
                    emu.handle().control_addr().to_string(),
                    emu.handle().monitor_addr().to_string(),
                ),
                Kinematics::for_robot(&profile.robot)?,
            );
            let mut h = spawn_with_arm(profile, skill, opts, arm).await?;
            h.emulator = Some(emu);
            Ok(h)
        }
    }
}

/// The in-process Elite EC emulator (`robot.kind: elite-ec-emulated`) on its own thread and
/// runtime, so its timing does not depend on the session's tasks; stopped when dropped.
#[derive(Debug)]
pub struct EmulatorGuard(crate::arm::elite_ec::EmulatorThread);

impl EmulatorGuard {
    /// Starts the emulator on loopback, free ports, the profile's arm model and home joints.
    pub fn start(profile: &Profile) -> Result<Self, LiveError> {
        use crate::arm::elite_ec::{EmulatorConfig, EmulatorThread};
        let cfg = EmulatorConfig {
            model: profile.robot.model,
            initial_joints_deg: profile.robot.home_joints_deg,
            ..EmulatorConfig::ephemeral()
        };
        EmulatorThread::start(cfg, true).map(Self).map_err(LiveError::Thread)
    }

    /// The emulator's handle (fault injection in tests).
    pub fn handle(&self) -> &crate::arm::elite_ec::EmulatorHandle {
        self.0.handle()
    }
}

/// Starts a live session driving `arm` (connected here).
pub async fn spawn_with_arm<A: Arm + 'static>(
    profile: &Profile,
    skill: &Skill,
    opts: &SessionOptions,
    mut arm: A,
) -> Result<SessionHandle, LiveError> {
    let period = profile.control_period_s();
    let info = arm.connect().await?;
    let here = arm.latest_state().map_or(info.joints_rad, |s| s.joints_rad);
    let target = approach_joints(profile, skill, &here)?;
    arm.move_joints(target, APPROACH_JOINT_SPEED_FRACTION).await?;
    arm.start_streaming(period).await?;
    let start = arm.latest_state().map_or(target, |s| s.joints_rad);
    let arm_delay_s = arm_lag_s(profile) + ARM_HANDOFF_OFFSET.as_secs_f64();
    let mut ctrl = controller(profile, skill, start, arm_delay_s)?;
    if matches!(profile.robot.kind, RobotKind::EliteEc | RobotKind::EliteEcEmulated) {
        ctrl.set_buffer_trim(arm_delay_s);
    }
    let kin = kinematics(profile)?;
    let mut world = World::new(profile, opts)?;
    let h = header(profile, skill, opts);
    let log = open_log(opts, &h)?;
    let log_path = log.as_ref().map(|(_, p)| p.clone());

    let epoch = Instant::now();
    let nominal = profile.board.base_from_board.isometry();
    let (est_tx, est_rx) = watch::channel(BoardEstimate::untracked(nominal, 0.0));
    let (truth_tx, truth_rx) = watch::channel(world.board.truth());
    // The rendered camera (about 15 ms a frame) runs on its own thread, never in the tracker tick.
    let camera_thread = world.offload_camera(epoch, truth_rx.clone())?;
    let (arm_tx, arm_rx) = watch::channel(ArmLink::default());
    let (sp_tx, mut sp_rx) = mpsc::channel::<JointsRad>(4);
    // Dropped by the control thread when it ends (or panics): the arm task stops at once
    // instead of at its next pick-up, and leaves what is still queued unsent.
    let (done_tx, mut done_rx) = tokio::sync::oneshot::channel::<()>();
    let (cmd_tx, mut cmd_rx) = mpsc::channel::<OperatorCommand>(64);
    let (tele_tx, tele_rx) = mpsc::channel::<TickRecord>(256);
    let (status_tx, status_rx) = watch::channel(StatusSnapshot::initial(ctrl.plan().segments.len()));
    let (rec_tx, rec_rx) = std::sync::mpsc::sync_channel::<LogLine>(8192);

    // Arm task: owns the arm; streams setpoints; shares its state; stops the arm at the end.
    let arm_task = tokio::spawn(async move {
        let publish = |arm: &A, failure: Option<StopCause>| {
            arm_tx.send_modify(|l| {
                if let Some(s) = arm.latest_state() {
                    l.state = Some(s);
                }
                if failure.is_some() && l.failure.is_none() {
                    l.failure = failure;
                }
            });
        };
        publish(&arm, None);
        // The control thread only queues its setpoints (no waker is registered, so its tick never
        // pays for waking this task); they are taken on this task's own timer, a fixed offset after
        // each control tick, and sent in order.
        let first = tokio::time::Instant::from_std(epoch + ARM_HANDOFF_OFFSET);
        let mut poll = tokio::time::interval_at(first, Duration::from_secs_f64(period));
        poll.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        'session: loop {
            tokio::select! {
                _ = poll.tick() => {}
                _ = &mut done_rx => break 'session,
            }
            loop {
                match sp_rx.try_recv() {
                    Ok(q) => {
                        if let Err(e) = arm.stream(q).await {
                            tracing::warn!(error = %e, "arm stream failed");
                            publish(&arm, Some(Controller::stop_cause_of(&e)));
                            break 'session;
                        }
                    }
                    Err(mpsc::error::TryRecvError::Empty) => break,
                    Err(mpsc::error::TryRecvError::Disconnected) => break 'session,
                }
            }
            publish(&arm, None);
        }
        let _ = arm.stop_streaming().await;
        let _ = arm.stop().await;
    });

    // Tracker task (simulation: it also moves the board): 2 ms steps on the session clock.
    let flange_from_tcp = kin.flange_from_tcp;
    let arm_rx_w = arm_rx.clone();
    let status_rx_w = status_rx.clone();
    let tracker_task = tokio::spawn(async move {
        let mut iv = tokio::time::interval(Duration::from_millis(2));
        iv.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            iv.tick().await;
            let t = epoch.elapsed().as_secs_f64();
            let tip = arm_rx_w
                .borrow()
                .state
                .as_ref()
                .map(|s| s.base_from_flange * flange_from_tcp * Point3::origin());
            let seg = status_rx_w.borrow().segment;
            let e = world.step(t, &writer_context(tip, seg));
            truth_tx.send_replace(world.board.truth());
            est_tx.send_if_modified(|cur| {
                if *cur != e {
                    *cur = e;
                    true
                } else {
                    false
                }
            });
        }
    });

    // Recorder thread: writes and flushes each line.
    let recorder = match log {
        Some((mut w, _)) => Some(
            std::thread::Builder::new()
                .name("scribe-recorder".into())
                .spawn(move || {
                    while let Ok(line) = rec_rx.recv() {
                        w.write(&line)?;
                    }
                    Ok(())
                })
                .map_err(|e| LiveError::Thread(e.to_string()))?,
        ),
        None => None,
    };

    // Control thread.
    let mut commands = initial_commands(opts);
    let max_t = opts.max_duration_s.unwrap_or(3.0 * ctrl.plan().duration_s() + 30.0);
    let has_recorder = recorder.is_some();
    let control = std::thread::Builder::new()
        .name("scribe-control".into())
        .spawn(move || -> Result<(SafetyState, u64), LiveError> {
            let _done = done_tx;
            if let Err(e) = crate::arm::rt::make_current_thread_realtime(50) {
                tracing::info!("control thread stays on the normal scheduler: {e}");
            }
            let mut tick: u64 = 0;
            let mut dropped: u64 = 0;
            let segments = ctrl.plan().segments.len();
            loop {
                let deadline = epoch + Duration::from_secs_f64(tick as f64 * period);
                let t = tick as f64 * period;
                sleep_coarse(deadline);
                if Instant::now() + REHEARSAL_MARGIN < deadline {
                    // Warm the caches for the tick (the OS sleep leaves them to other threads);
                    // skipped when the tick is (nearly) late already.
                    let estimate = *est_rx.borrow();
                    let fb =
                        arm_rx.borrow().state.as_ref().map(|s| {
                            feedback(s, deadline.saturating_duration_since(s.received).as_secs_f64())
                        });
                    ctrl.rehearse(t, &estimate, fb.as_ref());
                }
                spin_until(deadline);
                let woke = Instant::now();
                let late_us = woke.saturating_duration_since(deadline).as_secs_f64() * 1e6;
                let estimate = *est_rx.borrow();
                let truth = *truth_rx.borrow();
                let (fb, failure) = {
                    let l = arm_rx.borrow();
                    (
                        l.state.as_ref().map(|s| {
                            feedback(s, deadline.saturating_duration_since(s.received).as_secs_f64())
                        }),
                        l.failure.clone(),
                    )
                };
                if let Some(cause) = failure
                    && !ctrl.state().is_stopped()
                {
                    ctrl.external_stop(t, cause);
                }
                let mut due: Vec<OperatorCommand> = {
                    let n = commands.partition_point(|(at, _)| *at <= t);
                    commands.drain(..n).map(|(_, c)| c).collect()
                };
                while let Ok(c) = cmd_rx.try_recv() {
                    due.push(c);
                }
                if t > max_t {
                    due.push(OperatorCommand::Abort);
                }
                let out = ctrl.tick(t, &estimate, fb.as_ref(), &due);
                let mut sent = false;
                if let Some(sp) = out.setpoint_rad {
                    match sp_tx.try_send(sp) {
                        Ok(()) => sent = true,
                        Err(mpsc::error::TrySendError::Full(_)) => {}
                        Err(mpsc::error::TrySendError::Closed(_)) => {
                            ctrl.external_stop(t, StopCause::Disconnected("the arm task ended".into()))
                        }
                    }
                }
                let compute_us = woke.elapsed().as_secs_f64() * 1e6;
                let stopped = out.state.is_stopped();
                status_tx.send_replace(StatusSnapshot {
                    t_s: t,
                    state: out.state.clone(),
                    segment: out.segment,
                    progress: (ctrl.segment_index().min(segments), segments),
                    pen: out.pen,
                    tracked: estimate.tracked,
                    ticks: tick + 1,
                });
                let rec = record(tick, late_us, compute_us, out, estimate, fb, Some(truth), sent);
                if tele_tx.try_send(rec.clone()).is_err() {
                    // The UI is slow or gone: telemetry is best effort.
                }
                if has_recorder && rec_tx.try_send(LogLine::Tick(Box::new(rec))).is_err() {
                    dropped += 1;
                }
                tick += 1;
                if stopped && ctrl.state().is_stopped() {
                    break;
                }
            }
            drop(sp_tx);
            let state = ctrl.state().clone();
            if has_recorder {
                let _ = rec_tx.send(LogLine::End { state: state.clone(), dropped_ticks: dropped });
            }
            Ok((state, dropped))
        })
        .map_err(|e| LiveError::Thread(e.to_string()))?;

    Ok(SessionHandle {
        commands: cmd_tx,
        status: status_rx,
        telemetry: Some(tele_rx),
        control: Some(control),
        recorder,
        tasks: vec![tracker_task],
        arm_task: Some(arm_task),
        log_path,
        header: h,
        emulator: None,
        camera: camera_thread,
    })
}

/// How long before a deadline the OS sleep ends: the rest is the rehearsal and a spin.
const SPIN_BEFORE_DEADLINE: Duration = Duration::from_micros(1000);

/// Time left before a deadline that a rehearsal needs (measured on the 2-core VM: median 25–27 µs,
/// p99 44–120 µs, at most 590 µs in six runs, once over this margin; it usually starts about
/// [`SPIN_BEFORE_DEADLINE`] before); with less, the tick runs cold rather than late.
const REHEARSAL_MARGIN: Duration = Duration::from_micros(500);

/// The OS sleep to about [`SPIN_BEFORE_DEADLINE`] before `deadline` (none when that is near).
fn sleep_coarse(deadline: Instant) {
    let now = Instant::now();
    if deadline > now + SPIN_BEFORE_DEADLINE + Duration::from_micros(500) {
        std::thread::sleep(deadline - now - SPIN_BEFORE_DEADLINE);
    }
}

/// Spins until `deadline`.
fn spin_until(deadline: Instant) {
    while Instant::now() < deadline {
        std::hint::spin_loop();
    }
}

#[cfg(test)]
mod tests {
    use std::collections::VecDeque;

    use super::*;

    /// A tick as the queue tests see it: pen, trimmed, measured arm delay (ms).
    type TickSummary = (PenState, bool, Option<f64>);

    /// A 2-stroke skill (一, 丨) in a 100 px box.
    fn skill(p: &Profile) -> Skill {
        let strokes = vec![
            vec![[10.0, 20.0], [50.0, 22.0], [90.0, 20.0]],
            vec![[50.0, 5.0], [51.0, 50.0], [50.0, 95.0]],
        ];
        Skill::from_strokes_px(&strokes, &[], [0.0, 0.0, 100.0, 100.0], p).expect("a skill")
    }

    /// Feedback of an arm at `joints`, read just now.
    fn fresh_feedback(kin: &Kinematics, joints: &JointsRad) -> ArmFeedback {
        ArmFeedback {
            joints_rad: *joints,
            base_from_flange: kin.base_from_flange(joints),
            age_s: 0.0,
            fault: None,
        }
    }

    /// The operator's commands of a tick: arm and start at the first.
    fn start_commands(tick: usize) -> Vec<OperatorCommand> {
        if tick == 0 { vec![OperatorCommand::Arm, OperatorCommand::Start] } else { vec![] }
    }

    /// Runs a controller against an arm that queues the sent setpoints behind `queue` points and
    /// plays one per tick (a setpoint shows in the feedback `queue + 1` ticks after its own),
    /// perfect tracking; returns the ticks' (pen, trimmed, measured delay ms).
    fn run_queue(queue: usize, expected_delay_s: f64) -> (Vec<TickSummary>, Vec<Point3<f64>>) {
        let p = Profile::sim();
        let sk = skill(&p);
        let start = approach_joints(&p, &sk, &home_joints(&p)).expect("approach");
        let mut ctrl = controller(&p, &sk, start, arm_lag_s(&p)).expect("controller");
        ctrl.set_buffer_trim(expected_delay_s);
        let nominal = p.board.base_from_board.isometry();
        let kin = kinematics(&p).expect("kinematics");
        let period = p.control_period_s();
        let mut fifo: VecDeque<JointsRad> = std::iter::repeat_n(start, queue).collect();
        let mut joints = start;
        let mut out = Vec::new();
        let mut played = Vec::new();
        for tick in 0..4000 {
            let t = tick as f64 * period;
            let (fb, cmds) = (fresh_feedback(&kin, &joints), start_commands(tick));
            let o = ctrl.tick(t, &BoardEstimate::exact(nominal, t), Some(&fb), &cmds);
            out.push((o.pen, o.trimmed, o.arm_delay_ms));
            if let Some(q) = o.setpoint_rad {
                fifo.push_back(q);
            }
            // One point played per period; an empty queue holds.
            if let Some(q) = fifo.pop_front() {
                joints = q;
                played.push(kin.fk(&q) * Point3::origin());
            }
            if o.state.is_stopped() {
                break;
            }
        }
        (out, played)
    }

    #[test]
    fn a_queue_a_point_too_long_is_trimmed_once_with_the_pen_up() {
        let period = Profile::sim().control_period_s();
        // Four points queued where three were expected.
        let (ticks, played) = run_queue(4, 4.0 * period);
        let trims: Vec<_> = ticks.iter().filter(|t| t.1).collect();
        assert_eq!(trims.len(), 1, "one trim");
        assert!(trims.iter().all(|t| t.0 == PenState::Up), "trimmed only with the pen up");
        let last = ticks.iter().rev().find_map(|t| t.2).expect("a measured delay");
        assert!((last - 4.0 * period * 1000.0).abs() < 1.5, "delay after the trim {last} ms");
        // The stream the arm played, skipped sample included, stays within the acceleration limit.
        let limit = Profile::sim().robot.limits.max_tool_accel_mm_s2;
        let worst = played
            .windows(3)
            .map(|w| (w[2].coords - 2.0 * w[1].coords + w[0].coords).norm() / (period * period))
            .fold(0.0, f64::max);
        assert!(worst <= limit, "played acceleration {worst:.0} mm/s² over {limit}");
    }

    #[test]
    fn a_rehearsal_leaves_the_controller_unchanged() {
        let p = Profile::sim();
        let period = p.control_period_s();
        let sk = skill(&p);
        let start = approach_joints(&p, &sk, &home_joints(&p)).expect("approach");
        let mut plain = controller(&p, &sk, start, arm_lag_s(&p)).expect("controller");
        // The queue one point too long (as in the trim test), so the trim path runs too.
        plain.set_buffer_trim(4.0 * period);
        let mut rehearsed = plain.clone();
        let nominal = p.board.base_from_board.isometry();
        let moved = nominal * nalgebra::Isometry3::translation(3.0, -2.0, 0.0);
        let kin = kinematics(&p).expect("kinematics");
        let mut fifo: VecDeque<JointsRad> = std::iter::repeat_n(start, 4).collect();
        let mut joints = start;
        let (mut ticks, mut trims) = (0, 0);
        for tick in 0..4000 {
            let t = tick as f64 * period;
            let (fb, cmds) = (fresh_feedback(&kin, &joints), start_commands(tick));
            // Rehearsed with other inputs than the tick gets: nothing of it may carry over.
            rehearsed.rehearse(t, &BoardEstimate::exact(moved, t), None);
            let est = BoardEstimate::exact(nominal, t);
            let a = plain.tick(t, &est, Some(&fb), &cmds);
            let b = rehearsed.tick(t, &est, Some(&fb), &cmds);
            assert_eq!(a, b, "tick {tick}");
            if let Some(q) = a.setpoint_rad {
                fifo.push_back(q);
            }
            if let Some(q) = fifo.pop_front() {
                joints = q;
            }
            ticks += 1;
            trims += usize::from(a.trimmed);
            if a.state.is_stopped() {
                break;
            }
        }
        assert!(ticks > 500, "{ticks} ticks compared");
        assert_eq!(trims, 1, "the trim path ran");
        assert!(
            matches!(plain.state(), SafetyState::Stopped { cause: StopCause::Completed }),
            "{:?}",
            plain.state()
        );
    }

    #[test]
    fn a_queue_at_its_expected_depth_is_left_alone() {
        let period = Profile::sim().control_period_s();
        let (ticks, _) = run_queue(3, 4.0 * period);
        assert!(ticks.iter().all(|t| !t.1), "no trim");
        let last = ticks.iter().rev().find_map(|t| t.2).expect("a measured delay");
        assert!((last - 4.0 * period * 1000.0).abs() < 1.5, "measured {last} ms");
    }
}
