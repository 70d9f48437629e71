//! The console's link to the real live session (`session::live`): starts it on the tokio
//! runtime (connect, approach and arming happen there, never on the UI thread), forwards the
//! operator's commands, and folds the session's telemetry into the Live screen's snapshot.
//! Telemetry is read with `try_recv`: the session drops ticks rather than wait for the console.

use std::collections::VecDeque;

use tokio::runtime::Handle;
use tokio::sync::mpsc;
use tokio::task::JoinHandle;

use super::live_view::{LiveLink, LiveSnapshot};
use crate::dmp::skill::Skill;
use crate::profile::Profile;
use crate::session::live::{self, LiveError, SessionHandle, SessionOptions, SessionResult};
use crate::session::record::{Header, Report, TickRecord, distance_to_path, pen_tip_on_board, percentile};
use crate::session::safety::SafetyState;

/// Ticks of lateness kept for the jitter figure.
const JITTER_WINDOW: usize = 1000;

enum Phase {
    /// Connecting, approaching, arming (on the runtime).
    Starting(JoinHandle<Result<SessionHandle, LiveError>>),
    /// Streaming.
    Running(Box<SessionHandle>),
    /// Stopped; the report is being computed.
    Finishing(JoinHandle<Result<SessionResult, LiveError>>),
    /// A whole session on the simulated clock (tests, demos), on its own thread.
    Simulating(std::thread::JoinHandle<Result<SessionResult, LiveError>>),
    /// Over.
    Done,
}

struct RealLink {
    rt: Handle,
    phase: Phase,
    telemetry: Option<mpsc::Receiver<TickRecord>>,
    header: Header,
    snap: LiveSnapshot,
    lines: Vec<String>,
    late_us: VecDeque<f64>,
    err_sq_sum: f64,
    err_n: usize,
    last_state: String,
    first_tick_s: Option<(f64, u64)>,
    /// A real controller's JSON-RPC address, to send `stop` if the start is cut short.
    stop_addr: Option<(String, std::time::Duration)>,
}

/// Starts a live session for `skill`: the operator has confirmed arming.
pub fn start(profile: &Profile, skill: Skill) -> Result<Box<dyn LiveLink>, String> {
    let rt = Handle::try_current().map_err(|_| "no async runtime for the session".to_string())?;
    let opts = SessionOptions {
        out_dir: Some(profile.session.record_dir.join("console")),
        character: skill.character.clone(),
        profile_name: "console".into(),
        auto_start: false,
        ..SessionOptions::default()
    };
    let header = live::header(profile, &skill, &opts);
    let plan_mm = header.strokes_mm.clone();
    let (p, s, o) = (profile.clone(), skill.clone(), opts.clone());
    let task = rt.spawn(async move { live::spawn(&p, &s, &o).await });
    let snap = LiveSnapshot {
        state: "Starting: connecting and approaching".into(),
        armed: true,
        plan_mm,
        stroke: (0, skill.strokes.len()),
        tracking: "-".into(),
        arm_state: "connecting".into(),
        ..LiveSnapshot::default()
    };
    Ok(Box::new(RealLink {
        rt,
        phase: Phase::Starting(task),
        telemetry: None,
        header,
        snap,
        lines: vec!["session starting: connecting to the arm, approach move".into()],
        late_us: VecDeque::new(),
        err_sq_sum: 0.0,
        err_n: 0,
        last_state: String::new(),
        first_tick_s: None,
        stop_addr: (profile.robot.kind == crate::profile::RobotKind::EliteEc).then(|| {
            (
                format!("{}:{}", profile.robot.host, profile.robot.control_port),
                std::time::Duration::from_millis(profile.robot.rpc_timeout_ms),
            )
        }),
    }))
}

/// Runs the whole session on the simulated clock (deterministic, as fast as the machine allows)
/// and shows it as if it had streamed: the same log, folded through the same telemetry code.
pub fn start_simulated(profile: &Profile, skill: Skill) -> Result<Box<dyn LiveLink>, String> {
    let rt = Handle::try_current().map_err(|_| "no async runtime for the session".to_string())?;
    let opts = SessionOptions {
        out_dir: Some(profile.session.record_dir.join("console-sim")),
        character: skill.character.clone(),
        profile_name: "console (simulated clock)".into(),
        auto_start: true,
        ..SessionOptions::default()
    };
    let header = live::header(profile, &skill, &opts);
    let plan_mm = header.strokes_mm.clone();
    let n = skill.strokes.len();
    let (p, o) = (profile.clone(), opts.clone());
    let thread = std::thread::Builder::new()
        .name("scribe-sim-session".into())
        .spawn(move || live::run_simulated(&p, &skill, &o))
        .map_err(|e| format!("cannot start the simulated session: {e}"))?;
    Ok(Box::new(RealLink {
        rt,
        phase: Phase::Simulating(thread),
        telemetry: None,
        header,
        snap: LiveSnapshot {
            state: "Writing (simulated clock)".into(),
            armed: true,
            plan_mm,
            stroke: (0, n),
            ..LiveSnapshot::default()
        },
        lines: vec!["simulated session started".into()],
        late_us: VecDeque::new(),
        err_sq_sum: 0.0,
        err_n: 0,
        last_state: String::new(),
        first_tick_s: None,
        stop_addr: None,
    }))
}

fn state_label(s: &SafetyState) -> String {
    match s {
        SafetyState::Holding { cause } => format!("Holding: {}", cause.name()),
        SafetyState::Stopped { cause } => format!("Stopped: {cause:?}"),
        other => {
            let n = other.name();
            let mut c = n.chars();
            c.next().map(|f| f.to_uppercase().collect::<String>() + c.as_str()).unwrap_or_default()
        }
    }
}

impl RealLink {
    fn handle(&self) -> Option<&SessionHandle> {
        match &self.phase {
            Phase::Running(h) => Some(h),
            _ => None,
        }
    }

    fn fold_tick(&mut self, t: &TickRecord) {
        self.late_us.push_back(t.late_us);
        if self.late_us.len() > JITTER_WINDOW {
            self.late_us.pop_front();
        }
        let (t0, n0) = *self.first_tick_s.get_or_insert((t.t_s, t.tick));
        if t.t_s > t0 {
            self.snap.rate_hz = (t.tick - n0) as f64 / (t.t_s - t0);
        }
        let b = t.estimate.base_from_board;
        let (_, _, yaw) = b.rotation.euler_angles();
        self.snap.board_xy_theta = Some([b.translation.x, b.translation.y, yaw.to_degrees()]);
        self.snap.board_age_ms = (t.t_s - t.estimate.stamp_s).max(0.0) * 1e3;
        self.snap.tracking = if t.estimate.tracked { "tracked".into() } else { "lost".into() };
        if let Some(a) = &t.arm {
            self.snap.joints_deg = Some(a.joints_rad.map(f64::to_degrees));
            self.snap.arm_state = match &a.fault {
                Some(f) => format!("fault: {f}"),
                None => format!("streaming (state age {:.1} ms)", a.age_s * 1e3),
            };
        }
        if let Some(k) = t.segment.and_then(|s| s.stroke()) {
            self.snap.stroke.0 = k;
        }
        // The real pen tip on the board (true board in simulation): inked when pressed in.
        if let Some(p) = pen_tip_on_board(&self.header, t)
            && p[2] > 0.0
        {
            let k = self.snap.stroke.0;
            if self.snap.trace_mm.len() <= k {
                self.snap.trace_mm.resize(k + 1, Vec::new());
            }
            self.snap.trace_mm[k].push([p[0], p[1]]);
            if let Some(path) = self.snap.plan_mm.get(k) {
                let e = distance_to_path([p[0], p[1]], path);
                self.snap.error_plan_mm = e;
                self.err_sq_sum += e * e;
                self.err_n += 1;
                self.snap.rms_mm = (self.err_sq_sum / self.err_n as f64).sqrt();
            }
        }
        if let Some(tb) = &t.true_board {
            let d = (tb.base_from_board.translation.vector - b.translation.vector).norm();
            self.snap.error_truth_mm = Some(d);
        }
        let label = state_label(&t.state);
        if label != self.last_state {
            self.lines.push(format!("{:8.3} s  {label}", t.t_s));
            self.last_state = label.clone();
        }
        self.snap.state = label;
        self.snap.armed = !t.state.is_stopped() && t.state != SafetyState::Disarmed;
    }

    /// Cancels a start in progress. The connect/approach future is dropped (the in-process
    /// emulator and sim arm stop with it); a real controller may still be executing the approach
    /// move, so it is sent `stop` on a fresh connection.
    fn cancel_start(&mut self, t: &JoinHandle<Result<SessionHandle, LiveError>>) {
        t.abort();
        if let Some((addr, timeout)) = self.stop_addr.clone() {
            self.rt.spawn(async move {
                match crate::arm::elite_ec::client::RpcConn::connect(&addr, timeout).await {
                    Ok(mut c) => {
                        if let Err(e) = c.call("stop", None).await {
                            tracing::error!("stop after a cancelled start failed: {e}");
                        }
                    }
                    Err(e) => tracing::error!("cannot reach {addr} to stop after a cancelled start: {e}"),
                }
            });
        }
    }

    fn report_lines(r: &Report) -> Vec<String> {
        let mut out = vec![format!(
            "report: rms {:.3} mm, max {:.3} mm, pen down {:.1} s, {} holds, jitter p99 {:.0} µs",
            r.rms_mm,
            r.max_mm,
            r.pen_down_s,
            r.holds.len(),
            r.jitter_p99_us
        )];
        for s in &r.strokes {
            out.push(format!("  stroke {}: rms {:.3} mm, max {:.3} mm", s.stroke + 1, s.rms_mm, s.max_mm));
        }
        out
    }
}

impl LiveLink for RealLink {
    fn pause(&mut self) -> Result<(), String> {
        self.handle()
            .map(|h| h.pause())
            .filter(|ok| *ok)
            .map(|_| ())
            .ok_or("the session is not running".into())
    }

    fn resume(&mut self) -> Result<(), String> {
        self.handle()
            .map(|h| h.resume())
            .filter(|ok| *ok)
            .map(|_| ())
            .ok_or("the session is not running".into())
    }

    fn abort(&mut self) -> Result<(), String> {
        match &self.phase {
            Phase::Running(h) => {
                h.interrupt();
                Ok(())
            }
            Phase::Starting(_) => {
                if let Phase::Starting(t) = std::mem::replace(&mut self.phase, Phase::Done) {
                    self.cancel_start(&t);
                }
                self.snap.armed = false;
                self.snap.state = "Stopped: aborted while starting".into();
                Ok(())
            }
            _ => Err("the session has ended".into()),
        }
    }

    fn emergency_stop(&mut self) {
        match &self.phase {
            Phase::Running(h) => {
                h.abort();
            }
            Phase::Starting(_) => {
                if let Phase::Starting(t) = std::mem::replace(&mut self.phase, Phase::Done) {
                    self.cancel_start(&t);
                }
                self.snap.state = "Stopped: emergency stop while starting".into();
            }
            _ => {}
        }
        self.snap.armed = false;
        self.lines.push("EMERGENCY STOP".into());
    }

    fn poll(&mut self) -> (Vec<String>, LiveSnapshot) {
        let phase = std::mem::replace(&mut self.phase, Phase::Done);
        self.phase = match phase {
            Phase::Starting(t) if t.is_finished() => match self.rt.block_on(t) {
                Ok(Ok(mut h)) => {
                    self.telemetry = h.take_telemetry();
                    h.arm();
                    h.start();
                    self.lines.push("connected; armed and writing".into());
                    Phase::Running(Box::new(h))
                }
                Ok(Err(e)) => {
                    self.lines.push(format!("session failed to start: {e}"));
                    self.snap.state = format!("Stopped: {e}");
                    self.snap.armed = false;
                    Phase::Done
                }
                Err(e) => {
                    self.lines.push(format!("session start cancelled: {e}"));
                    self.snap.armed = false;
                    Phase::Done
                }
            },
            Phase::Running(h) => {
                if h.status().state.is_stopped() {
                    let task = self.rt.spawn((*h).finish());
                    Phase::Finishing(task)
                } else {
                    Phase::Running(h)
                }
            }
            Phase::Simulating(t) if t.is_finished() => {
                match t.join() {
                    Ok(Ok(r)) => {
                        if let Some(path) = &r.log_path {
                            match crate::session::record::Log::read(path) {
                                Ok(log) => {
                                    for tick in &log.ticks {
                                        self.fold_tick(tick);
                                    }
                                }
                                Err(e) => self.lines.push(format!("cannot read the session log: {e}")),
                            }
                            self.lines.push(format!("log written to {}", path.display()));
                        }
                        self.snap.report = Self::report_lines(&r.report);
                    }
                    Ok(Err(e)) => self.lines.push(format!("simulated session failed: {e}")),
                    Err(_) => self.lines.push("simulated session thread panicked".into()),
                }
                self.snap.armed = false;
                self.snap.finished = true;
                Phase::Done
            }
            Phase::Finishing(t) if t.is_finished() => {
                match self.rt.block_on(t) {
                    Ok(Ok(r)) => {
                        self.snap.report = Self::report_lines(&r.report);
                        self.snap.jitter_p99_ms = r.report.jitter_p99_us / 1e3;
                        if let Some(p) = r.log_path {
                            self.lines.push(format!("log written to {}", p.display()));
                        }
                    }
                    Ok(Err(e)) => self.lines.push(format!("session ended with an error: {e}")),
                    Err(e) => self.lines.push(format!("session task failed: {e}")),
                }
                self.snap.armed = false;
                self.snap.finished = true;
                Phase::Done
            }
            other => other,
        };
        let mut ticks = Vec::new();
        if let Some(rx) = &mut self.telemetry {
            while ticks.len() < 4096 {
                match rx.try_recv() {
                    Ok(t) => ticks.push(t),
                    Err(_) => break,
                }
            }
        }
        for t in &ticks {
            self.fold_tick(t);
        }
        let late: Vec<f64> = self.late_us.iter().copied().collect();
        if !late.is_empty() {
            self.snap.jitter_p99_ms = percentile(&late, 0.99) / 1e3;
        }
        (std::mem::take(&mut self.lines), self.snap.clone())
    }

    fn shutdown(&mut self) {
        match std::mem::replace(&mut self.phase, Phase::Done) {
            Phase::Running(h) => {
                h.interrupt();
                // Wait for the session to lift the pen, stop the arm and flush its log.
                let _ = self.rt.block_on(async {
                    tokio::time::timeout(std::time::Duration::from_secs(10), h.finish()).await
                });
            }
            Phase::Starting(t) => self.cancel_start(&t),
            Phase::Finishing(t) => {
                let _ = self.rt.block_on(t);
            }
            Phase::Simulating(t) => {
                let _ = t.join();
            }
            Phase::Done => {}
        }
        self.snap.armed = false;
    }
}
