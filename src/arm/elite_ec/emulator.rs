//! A loopback emulator of the Elite EC controller: the 8055 JSON-RPC methods the client uses (and
//! the common queries) with the same result-as-string encoding and no-reply semantics, and 8056
//! monitor packets every 8 ms. Tests, the `elite-ec-emulated` profile and `scribe emulate ec` use
//! it.
//!
//! The emulated arm: robot mode, servo, motor sync, alarms, e-stop and collision; `moveByJoint`
//! / `moveByLine` as joint-space moves at a percentage of the joint speed limits; transparent
//! transmission as a FIFO played one point per `t` ms after a look-ahead prefill, each played
//! point averaged with the look-ahead points behind it and followed with the `smoothness` gain;
//! an underrun holds position (and prefills again); a point that needs more than a joint's speed
//! limit raises an alarm, as the real controller does. Behaviour the vendor does not document
//! (underrun, clear-exits-TT) is a guess, listed in the reference notes.
//!
//! Fault injection ([`EmulatorHandle`]): drop connections, delay replies, stop monitor packets,
//! raise an alarm or e-stop, refuse servo-on, send garbage, short (old-firmware) packets.

#![allow(clippy::needless_range_loop)] // joint-indexed math reads better with indices

use std::collections::VecDeque;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tokio::io::{AsyncBufReadExt, AsyncWriteExt, BufReader};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;
use tokio::task::JoinHandle;

use super::monitor::{self, MonitorPacket};
use super::rpc;
use crate::arm::kinematics::{Dh, Kinematics, isometry_to_pose, pose_to_isometry};
use crate::profile::RobotModel;

/// Errors starting the emulator.
#[derive(Debug, thiserror::Error)]
pub enum EmulatorError {
    /// A non-loopback address without `allow_remote`.
    #[error(
        "refusing to bind {0}: not a loopback address (pass --allow-remote to expose the emulator on the network)"
    )]
    NotLoopback(IpAddr),
    /// Binding failed.
    #[error("cannot bind {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// The error.
        source: std::io::Error,
    },
}

/// How the emulator starts.
#[derive(Debug, Clone)]
pub struct EmulatorConfig {
    /// Address to bind (loopback by default).
    pub bind: IpAddr,
    /// JSON-RPC port (0 = any free port).
    pub control_port: u16,
    /// Monitor port (0 = any free port).
    pub monitor_port: u16,
    /// Allow a non-loopback bind.
    pub allow_remote: bool,
    /// Arm model (kinematics, subtype).
    pub model: RobotModel,
    /// Joint angles at start, degrees.
    pub initial_joints_deg: [f64; 6],
    /// Robot mode at start: 0 teach, 1 play, 2 remote.
    pub initial_mode: i32,
    /// Monitor packet period.
    pub monitor_period: Duration,
    /// Joint speed limits, deg/s (a streamed point needing more raises an alarm).
    pub joint_speed_limit_deg_s: [f64; 6],
}

impl Default for EmulatorConfig {
    fn default() -> Self {
        Self {
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            control_port: 8055,
            monitor_port: 8056,
            allow_remote: false,
            model: RobotModel::Ec66,
            initial_joints_deg: [0.0, -90.0, 90.0, -90.0, -90.0, 0.0],
            initial_mode: 2,
            monitor_period: monitor::PERIOD,
            // EC66 URDF velocity limits: 2.62, 2.62, 3.32, 4.54, 4.54, 4.54 rad/s.
            joint_speed_limit_deg_s: [150.0, 150.0, 190.0, 260.0, 260.0, 260.0],
        }
    }
}

impl EmulatorConfig {
    /// Loopback, any free ports: for tests and the in-process `elite-ec-emulated` profile.
    pub fn ephemeral() -> Self {
        Self { control_port: 0, monitor_port: 0, ..Self::default() }
    }
}

#[derive(Debug, Clone)]
struct Tt {
    t_ms: f64,
    lookahead_points: usize,
    smoothness: f64,
    response_enable: bool,
    fifo: VecDeque<[f64; 6]>,
    playing: bool,
    first_queued: Option<Instant>,
    next_play: Instant,
    last_target: Option<[f64; 6]>,
}

#[derive(Debug, Clone)]
enum Motion {
    Idle,
    Joint { target: [f64; 6], speed_deg_s: [f64; 6] },
}

/// Counters of the transparent-transmission FIFO (for tests and the bench).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TtStats {
    /// In transparent-transmission mode.
    pub active: bool,
    /// Points waiting in the FIFO now.
    pub depth: usize,
    /// Largest depth seen since the last init.
    pub max_depth: usize,
    /// Points received since the last init.
    pub received: u64,
    /// Points played.
    pub played: u64,
    /// Ticks that found the FIFO empty while playing (position held).
    pub underruns: u64,
}

#[derive(Debug)]
struct Robot {
    cfg: EmulatorConfig,
    kin: Kinematics,
    mode: i32,
    servo_on: bool,
    motors_synced: bool,
    alarm: Option<(String, bool)>,
    estop: bool,
    collision: bool,
    refuse_servo_on: bool,
    joints: [f64; 6],
    joint_speed: [f64; 6],
    motion: Motion,
    tt: Option<Tt>,
    stats: TtStats,
    speed_pct: f64,
    reply_delay: Duration,
    garbage_replies: u32,
    monitor_stopped: bool,
    monitor_garbage: bool,
    short_packet_len: Option<usize>,
    last_step: Instant,
}

impl Robot {
    fn state(&self) -> i32 {
        if self.estop {
            2
        } else if self.collision {
            5
        } else if self.alarm.is_some() {
            4
        } else if self.moving() {
            3
        } else {
            0
        }
    }

    fn moving(&self) -> bool {
        matches!(self.motion, Motion::Joint { .. })
            || self.tt.as_ref().is_some_and(|t| t.playing || !t.fifo.is_empty())
    }

    fn can_move(&self) -> Result<(), String> {
        if self.mode != 2 {
            return Err(format!("robot not in remote mode (mode {})", self.mode));
        }
        if self.estop {
            return Err("emergency stop".into());
        }
        if let Some((a, _)) = &self.alarm {
            return Err(format!("alarm: {a}"));
        }
        if self.collision {
            return Err("collision".into());
        }
        if !self.servo_on {
            return Err("servo off".into());
        }
        Ok(())
    }

    fn halt(&mut self) {
        self.motion = Motion::Idle;
        self.tt = None;
        self.stats.active = false;
        self.stats.depth = 0;
        self.joint_speed = [0.0; 6];
    }

    fn raise_alarm(&mut self, msg: String, sticky: bool) {
        tracing::warn!("emulator alarm: {msg}");
        self.alarm = Some((msg, sticky));
        self.halt();
    }

    /// Advances the arm to `now`.
    fn step(&mut self, now: Instant) {
        let dt = now.saturating_duration_since(self.last_step).as_secs_f64();
        self.last_step = now;
        if self.estop || self.alarm.is_some() || self.collision || !self.servo_on {
            if self.moving() {
                self.halt();
            }
            self.joint_speed = [0.0; 6];
            return;
        }
        let before = self.joints;
        if let Motion::Joint { target, speed_deg_s } = &self.motion {
            let mut done = true;
            for i in 0..6 {
                let d = target[i] - self.joints[i];
                let max = speed_deg_s[i] * dt;
                if d.abs() <= max.max(1e-9) {
                    self.joints[i] = target[i];
                } else {
                    self.joints[i] += max * d.signum();
                    done = false;
                }
            }
            if done {
                self.motion = Motion::Idle;
            }
        }
        if self.tt.is_some() {
            self.step_tt(now);
        }
        if dt > 0.0 {
            for i in 0..6 {
                self.joint_speed[i] = (self.joints[i] - before[i]) / dt;
            }
        }
    }

    fn step_tt(&mut self, now: Instant) {
        let limits = self.cfg.joint_speed_limit_deg_s;
        let Some(tt) = self.tt.as_mut() else { return };
        let period = Duration::from_secs_f64(tt.t_ms / 1000.0);
        if !tt.playing {
            let prefilled = tt.fifo.len() >= tt.lookahead_points;
            let waited = tt.first_queued.is_some_and(|t| {
                now.duration_since(t).as_secs_f64() * 1000.0 >= tt.t_ms * tt.lookahead_points as f64
            });
            if !tt.fifo.is_empty() && (prefilled || waited) {
                tt.playing = true;
                tt.next_play = now;
            } else {
                return;
            }
        }
        let mut overspeed = None;
        let mut n = 0;
        while now >= tt.next_play && n < 50 {
            n += 1;
            tt.next_play += period;
            let Some(p0) = tt.fifo.pop_front() else {
                self.stats.underruns += 1;
                tt.playing = false;
                tt.first_queued = None;
                break;
            };
            // Look-ahead smoothing: average the played point with the queued ones behind it.
            let m = tt.fifo.len().min(tt.lookahead_points.saturating_sub(1));
            let mut target = p0;
            for q in tt.fifo.iter().take(m) {
                for i in 0..6 {
                    target[i] += q[i];
                }
            }
            for v in target.iter_mut() {
                *v /= (m + 1) as f64;
            }
            if let Some(last) = tt.last_target {
                for i in 0..6 {
                    let v = (target[i] - last[i]).abs() / (tt.t_ms / 1000.0);
                    if v > limits[i] {
                        overspeed = Some((i, v));
                    }
                }
            }
            tt.last_target = Some(target);
            self.stats.played += 1;
            let gain = 1.0 - tt.smoothness.clamp(0.0, 0.99);
            for i in 0..6 {
                self.joints[i] += gain * (target[i] - self.joints[i]);
            }
            if overspeed.is_some() {
                break;
            }
        }
        self.stats.depth = tt.fifo.len();
        if now > tt.next_play + period * 4 {
            tt.next_play = now; // far behind (stalled machine): do not burst
        }
        if let Some((i, v)) = overspeed {
            let lim = limits[i];
            self.raise_alarm(format!("joint {} overspeed: {v:.1} deg/s > {lim:.1} deg/s", i + 1), false);
        }
    }

    fn packet(&self) -> MonitorPacket {
        let pose = isometry_to_pose(&self.kin.fk(&self.joints.map(f64::to_radians)));
        let mut jd = [0.0; 8];
        jd[..6].copy_from_slice(&self.joints);
        let mut js = [0.0; 8];
        js[..6].copy_from_slice(&self.joint_speed);
        let now_ms = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_millis() as u64)
            .unwrap_or(0);
        MonitorPacket {
            timestamp_ms: now_ms,
            autorun_cycle_mode: 2,
            joints_deg: jd,
            tcp_pose: pose,
            user_pose: pose,
            robot_state: self.state(),
            servo_ready: self.servo_on as i32,
            can_motor_run: self.motors_synced as i32,
            robot_mode: self.mode,
            collision: Some(self.collision as u8),
            flange_pose: Some(pose),
            user_flange_pose: Some(pose),
            emergency_stop: Some(self.estop as u8),
            joint_speed_deg_s: Some(js),
            tcp_speed: Some(0.0),
            ..Default::default()
        }
    }
}

fn arr6(v: Option<&Value>) -> Result<[f64; 6], String> {
    let a = v.and_then(Value::as_array).ok_or("expected an array")?;
    if a.len() != 6 && a.len() != 8 {
        return Err(format!("expected 6 or 8 values, got {}", a.len()));
    }
    let mut out = [0.0; 6];
    for (o, x) in out.iter_mut().zip(a.iter()) {
        *o = x.as_f64().filter(|f| f.is_finite()).ok_or("values must be finite numbers")?;
    }
    Ok(out)
}

fn num_param(p: &Value, k: &str) -> Option<f64> {
    p.get(k).and_then(Value::as_f64)
}

/// What a request produces: a result, an error, or (no-reply variants) nothing.
enum Answer {
    Result(Value),
    Error(String),
    Silent,
}

fn handle(r: &mut Robot, method: &str, p: &Value) -> Answer {
    use Answer::{Error as E, Result as R};
    let unit_deg = |p: &Value| num_param(p, "unit_type").map(|u| u == 0.0).unwrap_or(false);
    match method {
        "getRobotMode" => R(json!(r.mode)),
        "getRobotState" => R(json!(r.state())),
        "get_estop_status" => R(json!(r.estop as i32)),
        "getServoStatus" => R(json!(r.servo_on)),
        "getMotorStatus" => R(json!(r.motors_synced)),
        "syncMotorStatus" => {
            r.motors_synced = true;
            R(json!(true))
        }
        "clearAlarm" => {
            if !r.estop {
                if let Some((_, false)) = r.alarm {
                    r.alarm = None;
                }
                r.collision = false;
            }
            R(json!(true))
        }
        "set_servo_status" => {
            let on = num_param(p, "status").unwrap_or(0.0) == 1.0;
            if !on {
                r.servo_on = false;
                r.halt();
                return R(json!(true));
            }
            if r.refuse_servo_on || r.estop || r.alarm.is_some() || !r.motors_synced || r.mode != 2 {
                return R(json!(false));
            }
            r.servo_on = true;
            R(json!(true))
        }
        "getRobotType" => R(json!(1)),
        "getRobotSubtype" => R(json!(match r.cfg.model {
            RobotModel::Ec63 => 3,
            RobotModel::Ec66 => 6,
            RobotModel::Ec612 => 12,
        })),
        "getSoftVersion" => R(json!("3.8.2-scribe-emulator")),
        "getRobotPos" | "get_joint_pos" | "get_motor_pos" => {
            let mut v = r.joints.to_vec();
            v.extend([0.0, 0.0]);
            R(json!(v))
        }
        "get_joint_speed" => {
            let mut v = r.joint_speed.to_vec();
            v.extend([0.0, 0.0]);
            R(json!(v))
        }
        "getRobotPose" | "get_tcp_pose" | "get_base_flange_pose" => {
            let mut pose = isometry_to_pose(&r.kin.fk(&r.joints.map(f64::to_radians)));
            if unit_deg(p) {
                for a in &mut pose[3..] {
                    *a = a.to_degrees();
                }
            }
            R(json!(pose))
        }
        "positiveKinematic" => match arr6(p.get("targetPos")) {
            Ok(q) => {
                let mut pose = isometry_to_pose(&r.kin.fk(&q.map(f64::to_radians)));
                if unit_deg(p) {
                    for a in &mut pose[3..] {
                        *a = a.to_degrees();
                    }
                }
                R(json!(pose))
            }
            Err(e) => E(format!("targetPos: {e}")),
        },
        "inverseKinematic" => {
            let mut pose = match arr6(p.get("targetPose")) {
                Ok(v) => v,
                Err(e) => return E(format!("targetPose: {e}")),
            };
            if unit_deg(p) {
                for a in &mut pose[3..] {
                    *a = a.to_radians();
                }
            }
            let near = arr6(p.get("referencePos")).unwrap_or(r.joints).map(f64::to_radians);
            match r.kin.ik(&pose_to_isometry(&pose), &near) {
                Ok(q) => R(json!(q.map(f64::to_degrees).to_vec())),
                Err(e) => E(e.to_string()),
            }
        }
        "getSpeed" => R(json!(r.speed_pct)),
        "setSpeed" => match num_param(p, "value") {
            Some(v) if (0.05..=100.0).contains(&v) => {
                r.speed_pct = v;
                R(json!(true))
            }
            _ => E("value must be 0.05..100".into()),
        },
        "getCollisionState" => R(json!(r.collision as i32)),
        "resetCollisionState" => {
            r.collision = false;
            R(json!(true))
        }
        "moveByJoint" | "moveByLine" => {
            let target = match arr6(p.get("targetPos")) {
                Ok(t) => t,
                Err(e) => return E(format!("targetPos: {e}")),
            };
            if r.can_move().is_err() || r.tt.is_some() {
                return R(json!(false));
            }
            let pct = num_param(p, "speed").unwrap_or(10.0).clamp(0.1, 100.0) / 100.0 * r.speed_pct / 100.0;
            // Joint move: all joints arrive together at pct of the slowest joint's limit.
            let d: Vec<f64> = (0..6).map(|i| (target[i] - r.joints[i]).abs()).collect();
            let t =
                (0..6).map(|i| d[i] / (r.cfg.joint_speed_limit_deg_s[i] * pct)).fold(0.0, f64::max).max(1e-3);
            let speed_deg_s = std::array::from_fn(|i| (d[i] / t).max(1e-6));
            r.motion = Motion::Joint { target, speed_deg_s };
            R(json!(true))
        }
        "stop" | "pause" => {
            r.halt();
            R(json!(true))
        }
        "run" => R(json!(true)),
        "transparent_transmission_init" => {
            let look = num_param(p, "lookahead").unwrap_or(400.0);
            let t = num_param(p, "t").unwrap_or(10.0);
            let smooth = num_param(p, "smoothness").unwrap_or(0.1);
            let resp = num_param(p, "response_enable").unwrap_or(1.0) != 0.0;
            if !(10.0..=1000.0).contains(&look)
                || !(2.0..=100.0).contains(&t)
                || !(0.0..=1.0).contains(&smooth)
            {
                return E("lookahead 10..1000, t 2..100, smoothness 0..1".into());
            }
            if let Err(e) = r.can_move() {
                return E(e);
            }
            if matches!(r.motion, Motion::Joint { .. }) {
                return E("robot is moving".into());
            }
            r.tt = Some(Tt {
                t_ms: t,
                lookahead_points: ((look / t).round() as usize).max(1),
                smoothness: smooth,
                response_enable: resp,
                fifo: VecDeque::new(),
                playing: false,
                first_queued: None,
                next_play: Instant::now(),
                last_target: None,
            });
            r.stats = TtStats { active: true, ..Default::default() };
            R(json!(true))
        }
        "tt_put_servo_joint_to_buf" | "tt_set_current_servo_joint" => {
            let Some(tt) = r.tt.as_mut() else {
                // Not in TT: the real controller's answer is not documented; answer an error.
                return E("not in transparent transmission".into());
            };
            let resp = tt.response_enable;
            let target = if let Some(pose) = p.get("targetPose") {
                match arr6(Some(pose)) {
                    Ok(pose) => {
                        let near = tt.fifo.back().copied().unwrap_or(r.joints).map(f64::to_radians);
                        match r.kin.ik(&pose_to_isometry(&pose), &near) {
                            Ok(q) => q.map(f64::to_degrees),
                            Err(e) => return if resp { E(e.to_string()) } else { Answer::Silent },
                        }
                    }
                    Err(e) => return if resp { E(e) } else { Answer::Silent },
                }
            } else {
                match arr6(p.get("targetPos")) {
                    Ok(t) => t,
                    Err(e) => return if resp { E(format!("targetPos: {e}")) } else { Answer::Silent },
                }
            };
            let Some(tt) = r.tt.as_mut() else { return Answer::Silent };
            if tt.fifo.is_empty() && !tt.playing {
                tt.first_queued = Some(Instant::now());
            }
            tt.fifo.push_back(target);
            r.stats.received += 1;
            r.stats.depth = tt.fifo.len();
            r.stats.max_depth = r.stats.max_depth.max(tt.fifo.len());
            if resp { R(json!(true)) } else { Answer::Silent }
        }
        "tt_clear_servo_joint_buf" => {
            r.tt = None;
            r.stats.active = false;
            r.stats.depth = 0;
            R(json!(true))
        }
        "get_transparent_transmission_state" => R(json!(r.tt.is_some() as i32)),
        _ => Answer::Error("Method not found".into()),
    }
}

/// Shared emulator state.
#[derive(Debug)]
struct Shared {
    robot: Mutex<Robot>,
    drop_tx: watch::Sender<u64>,
    /// Duplicates of the open connections' sockets, to shut them down at once on a drop.
    conns: Mutex<std::collections::HashMap<u64, socket2::Socket>>,
    next_conn: std::sync::atomic::AtomicU64,
}

/// Registers a connection for `drop_connections`; unregisters it when dropped.
struct ConnGuard {
    shared: Arc<Shared>,
    id: u64,
}

impl ConnGuard {
    fn new(shared: &Arc<Shared>, sock: &TcpStream) -> Self {
        let id = shared.next_conn.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        if let Ok(dup) = socket2::SockRef::from(sock).try_clone() {
            shared.conns().insert(id, dup);
        }
        Self { shared: shared.clone(), id }
    }
}

impl Drop for ConnGuard {
    fn drop(&mut self) {
        self.shared.conns().remove(&self.id);
    }
}

impl Shared {
    fn conns(&self) -> MutexGuard<'_, std::collections::HashMap<u64, socket2::Socket>> {
        self.conns.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn robot(&self) -> MutexGuard<'_, Robot> {
        // A panic while holding the lock poisons it; the state is still usable for an emulator.
        self.robot.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// A running emulator. Dropping the handle stops it.
#[derive(Debug)]
pub struct EmulatorHandle {
    shared: Arc<Shared>,
    control_addr: SocketAddr,
    monitor_addr: SocketAddr,
    tasks: Vec<JoinHandle<()>>,
}

/// The emulator's entry point.
pub struct Emulator;

impl Emulator {
    /// Binds both ports and starts the emulator on the current tokio runtime.
    pub async fn spawn(cfg: EmulatorConfig) -> Result<EmulatorHandle, EmulatorError> {
        if !cfg.bind.is_loopback() {
            if !cfg.allow_remote {
                return Err(EmulatorError::NotLoopback(cfg.bind));
            }
            tracing::warn!(
                "Elite EC emulator bound to non-loopback {}: reachable from the network",
                cfg.bind
            );
            eprintln!(
                "warning: the Elite EC emulator listens on {} — anyone on the network can drive it",
                cfg.bind
            );
        }
        let bind = |port| async move {
            let addr = SocketAddr::new(cfg.bind, port);
            TcpListener::bind(addr).await.map_err(|source| EmulatorError::Bind { addr, source })
        };
        let control = bind(cfg.control_port).await?;
        let mon = bind(cfg.monitor_port).await?;
        let control_addr = control.local_addr().map_err(|source| EmulatorError::Bind {
            addr: SocketAddr::new(cfg.bind, cfg.control_port),
            source,
        })?;
        let monitor_addr = mon.local_addr().map_err(|source| EmulatorError::Bind {
            addr: SocketAddr::new(cfg.bind, cfg.monitor_port),
            source,
        })?;
        let kin = Kinematics::new(Dh::elite(cfg.model)).unwrap_or_else(|_| unreachable_kin());
        let (drop_tx, _) = watch::channel(0u64);
        let now = Instant::now();
        let robot = Robot {
            kin,
            mode: cfg.initial_mode,
            servo_on: false,
            motors_synced: false,
            alarm: None,
            estop: false,
            collision: false,
            refuse_servo_on: false,
            joints: cfg.initial_joints_deg,
            joint_speed: [0.0; 6],
            motion: Motion::Idle,
            tt: None,
            stats: TtStats::default(),
            speed_pct: 100.0,
            reply_delay: Duration::ZERO,
            garbage_replies: 0,
            monitor_stopped: false,
            monitor_garbage: false,
            short_packet_len: None,
            last_step: now,
            cfg: cfg.clone(),
        };
        let shared = Arc::new(Shared {
            robot: Mutex::new(robot),
            drop_tx,
            conns: Mutex::new(Default::default()),
            next_conn: Default::default(),
        });
        let mut tasks = Vec::new();
        // Physics: 1 ms steps.
        let s = shared.clone();
        tasks.push(tokio::spawn(async move {
            let mut iv = tokio::time::interval(Duration::from_millis(1));
            iv.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
            loop {
                iv.tick().await;
                s.robot().step(Instant::now());
            }
        }));
        let s = shared.clone();
        tasks.push(tokio::spawn(async move {
            loop {
                let Ok((sock, _)) = control.accept().await else { continue };
                let _ = sock.set_nodelay(true);
                tokio::spawn(serve_control(sock, s.clone()));
            }
        }));
        let s = shared.clone();
        let period = cfg.monitor_period;
        tasks.push(tokio::spawn(async move {
            loop {
                let Ok((sock, _)) = mon.accept().await else { continue };
                let _ = sock.set_nodelay(true);
                tokio::spawn(serve_monitor(sock, s.clone(), period));
            }
        }));
        Ok(EmulatorHandle { shared, control_addr, monitor_addr, tasks })
    }
}

fn unreachable_kin() -> Kinematics {
    // Dh::elite always has the UR structure; this is never reached.
    Kinematics::new(Dh::elite(RobotModel::Ec66)).unwrap_or_else(|_| std::process::abort())
}

async fn serve_control(sock: TcpStream, shared: Arc<Shared>) {
    let _guard = ConnGuard::new(&shared, &sock);
    let mut drop_rx = shared.drop_tx.subscribe();
    let (rd, mut wr) = sock.into_split();
    let mut rd = BufReader::new(rd);
    let mut line = Vec::new();
    loop {
        line.clear();
        let n = tokio::select! {
            r = rd.read_until(b'\n', &mut line) => match r { Ok(0) | Err(_) => return, Ok(n) => n },
            _ = drop_rx.changed() => return,
        };
        if n > 1 << 20 {
            return;
        }
        let text = String::from_utf8_lossy(&line);
        if text.trim().is_empty() {
            continue;
        }
        let (reply, delay) = {
            let mut r = shared.robot();
            let delay = r.reply_delay;
            let reply = match rpc::parse_request(&text) {
                Err(e) => Some(rpc::encode_error(&Value::Null, -32700, &e.to_string())),
                Ok(req) => match handle(&mut r, &req.method, &req.params) {
                    Answer::Result(v) => Some(rpc::encode_result(&req.id, &v)),
                    Answer::Error(m) => Some(rpc::encode_error(&req.id, -32000, &m)),
                    Answer::Silent => None,
                },
            };
            let reply = match reply {
                Some(_) if r.garbage_replies > 0 => {
                    r.garbage_replies -= 1;
                    Some("{\"jsonrpc\":\"2.0\",\"result\":\u{1}garbage[[\n".to_string())
                }
                other => other,
            };
            (reply, delay)
        };
        if let Some(reply) = reply {
            if !delay.is_zero() {
                tokio::select! {
                    _ = tokio::time::sleep(delay) => {}
                    _ = drop_rx.changed() => return,
                }
            }
            if wr.write_all(reply.as_bytes()).await.is_err() {
                return;
            }
        }
    }
}

async fn serve_monitor(mut sock: TcpStream, shared: Arc<Shared>, period: Duration) {
    let _guard = ConnGuard::new(&shared, &sock);
    let mut drop_rx = shared.drop_tx.subscribe();
    let mut iv = tokio::time::interval(period);
    iv.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        tokio::select! {
            _ = iv.tick() => {}
            _ = drop_rx.changed() => return,
        }
        let bytes = {
            let r = shared.robot();
            if r.monitor_stopped {
                continue;
            }
            if r.monitor_garbage {
                let mut b = monitor::encode(&r.packet(), monitor::FULL_LEN);
                let n = b.len();
                b[n - 4..].copy_from_slice(&[0xDE, 0xAD, 0xBE, 0xEF]);
                b
            } else {
                monitor::encode(&r.packet(), r.short_packet_len.unwrap_or(monitor::FULL_LEN))
            }
        };
        if sock.write_all(&bytes).await.is_err() {
            return;
        }
    }
}

impl EmulatorHandle {
    /// The JSON-RPC address.
    pub fn control_addr(&self) -> SocketAddr {
        self.control_addr
    }

    /// The monitor address.
    pub fn monitor_addr(&self) -> SocketAddr {
        self.monitor_addr
    }

    /// Emulated joint angles, degrees.
    pub fn joints_deg(&self) -> [f64; 6] {
        self.shared.robot().joints
    }

    /// Transparent-transmission counters.
    pub fn tt_stats(&self) -> TtStats {
        self.shared.robot().stats
    }

    /// The robot state as `getRobotState` reports it.
    pub fn robot_state(&self) -> i32 {
        self.shared.robot().state()
    }

    /// Closes every open control and monitor connection now (the listeners stay up): the
    /// sockets are shut down before this returns.
    pub fn drop_connections(&self) {
        for (_, s) in self.shared.conns().drain() {
            let _ = s.shutdown(std::net::Shutdown::Both);
        }
        self.shared.drop_tx.send_modify(|g| *g += 1);
    }

    /// Delays every reply by `d`.
    pub fn delay_replies(&self, d: Duration) {
        self.shared.robot().reply_delay = d;
    }

    /// Stops (or resumes) monitor packets.
    pub fn stop_monitor(&self, stopped: bool) {
        self.shared.robot().monitor_stopped = stopped;
    }

    /// Sends monitor packets with a bad tail.
    pub fn garble_monitor(&self, on: bool) {
        self.shared.robot().monitor_garbage = on;
    }

    /// Sends monitor packets of `len` bytes (old firmware), or full ones with `None`.
    pub fn short_packets(&self, len: Option<usize>) {
        self.shared.robot().short_packet_len = len;
    }

    /// Replaces the next `n` replies with garbage.
    pub fn garbage_replies(&self, n: u32) {
        self.shared.robot().garbage_replies = n;
    }

    /// Raises an alarm; a sticky one does not clear with `clearAlarm`.
    pub fn raise_alarm(&self, message: &str, sticky: bool) {
        self.shared.robot().raise_alarm(message.to_string(), sticky);
    }

    /// Clears any alarm (an operator fixing the cause).
    pub fn clear_alarm(&self) {
        self.shared.robot().alarm = None;
    }

    /// Presses or releases the emergency stop (pressing turns the servos off).
    pub fn set_estop(&self, pressed: bool) {
        let mut r = self.shared.robot();
        r.estop = pressed;
        if pressed {
            r.servo_on = false;
            r.halt();
        }
    }

    /// Reports a collision (stops the arm).
    pub fn collide(&self) {
        let mut r = self.shared.robot();
        r.collision = true;
        r.halt();
    }

    /// Makes `set_servo_status {"status":1}` fail.
    pub fn refuse_servo_on(&self, refuse: bool) {
        self.shared.robot().refuse_servo_on = refuse;
    }

    /// Sets the robot mode (0 teach, 1 play, 2 remote).
    pub fn set_mode(&self, mode: i32) {
        self.shared.robot().mode = mode;
    }

    /// Marks the motors as not synchronised (as after power-up).
    pub fn unsync_motors(&self) {
        self.shared.robot().motors_synced = false;
    }
}

impl Drop for EmulatorHandle {
    fn drop(&mut self) {
        self.drop_connections();
        for t in &self.tasks {
            t.abort();
        }
    }
}

/// Reads one 8056 packet from `addr` (diagnostics).
pub async fn probe_monitor(addr: SocketAddr) -> Result<MonitorPacket, monitor::MonitorError> {
    let mut s = TcpStream::connect(addr).await.map_err(|e| monitor::MonitorError::Io(e.to_string()))?;
    let mut buf = Vec::new();
    monitor::read_packet(&mut s, &mut buf).await
}

/// The emulator on its own thread and current-thread runtime (optionally SCHED_FIFO), so its
/// 8 ms timing does not depend on the caller's tasks; stopped and joined when dropped.
pub struct EmulatorThread {
    handle: EmulatorHandle,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
    /// Why the thread stayed on the normal scheduler, if real time was asked for and refused.
    pub realtime_refused: Option<String>,
}

impl std::fmt::Debug for EmulatorThread {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EmulatorThread").field("control", &self.handle.control_addr()).finish_non_exhaustive()
    }
}

impl EmulatorThread {
    /// Starts the emulator with `cfg` on a thread named `scribe-emulator`; with `realtime`, the
    /// thread asks for SCHED_FIFO priority 40 (refusal is reported, not an error).
    pub fn start(cfg: EmulatorConfig, realtime: bool) -> Result<Self, String> {
        let (tx, rx) = std::sync::mpsc::channel::<Result<(EmulatorHandle, Option<String>), String>>();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("scribe-emulator".into())
            .spawn(move || {
                let refused = if realtime {
                    crate::arm::rt::make_current_thread_realtime(40).err().map(|e| e.to_string())
                } else {
                    None
                };
                let rt = match tokio::runtime::Builder::new_current_thread().enable_all().build() {
                    Ok(rt) => rt,
                    Err(e) => {
                        let _ = tx.send(Err(e.to_string()));
                        return;
                    }
                };
                rt.block_on(async move {
                    match Emulator::spawn(cfg).await {
                        Ok(h) => {
                            let _ = tx.send(Ok((h, refused)));
                            let _ = stop_rx.await;
                        }
                        Err(e) => {
                            let _ = tx.send(Err(e.to_string()));
                        }
                    }
                });
            })
            .map_err(|e| format!("cannot start the emulator thread: {e}"))?;
        let (handle, realtime_refused) = rx
            .recv()
            .map_err(|e| format!("emulator thread ended: {e}"))?
            .map_err(|e| format!("emulator: {e}"))?;
        Ok(Self { handle, stop: Some(stop_tx), thread: Some(thread), realtime_refused })
    }

    /// The emulator's handle (addresses, fault injection).
    pub fn handle(&self) -> &EmulatorHandle {
        &self.handle
    }
}

impl Drop for EmulatorThread {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> Robot {
        let cfg = EmulatorConfig::ephemeral();
        Robot {
            kin: Kinematics::new(Dh::elite(cfg.model)).unwrap(),
            mode: 2,
            servo_on: true,
            motors_synced: true,
            alarm: None,
            estop: false,
            collision: false,
            refuse_servo_on: false,
            joints: cfg.initial_joints_deg,
            joint_speed: [0.0; 6],
            motion: Motion::Idle,
            tt: None,
            stats: TtStats::default(),
            speed_pct: 100.0,
            reply_delay: Duration::ZERO,
            garbage_replies: 0,
            monitor_stopped: false,
            monitor_garbage: false,
            short_packet_len: None,
            last_step: Instant::now(),
            cfg,
        }
    }

    #[test]
    fn tt_plays_after_prefill_and_alarms_on_overspeed() {
        let mut r = robot();
        let init = json!({"lookahead": 24, "t": 8, "smoothness": 0.0, "response_enable": 0});
        assert!(matches!(handle(&mut r, "transparent_transmission_init", &init), Answer::Result(_)));
        let start = r.joints;
        let t0 = Instant::now();
        r.last_step = t0;
        for k in 1..=3 {
            let mut q = start;
            q[0] += 0.5 * k as f64;
            assert!(matches!(
                handle(&mut r, "tt_put_servo_joint_to_buf", &json!({"targetPos": q})),
                Answer::Silent
            ));
        }
        r.step(t0 + Duration::from_millis(1));
        assert!(r.stats.played >= 1 && r.state() == 3);
        // Play them all and run dry: underrun holds.
        r.step(t0 + Duration::from_millis(40));
        assert!(r.stats.underruns >= 1);
        let held = r.joints;
        r.step(t0 + Duration::from_millis(60));
        assert_eq!(r.joints, held);
        assert!((held[0] - (start[0] + 1.5)).abs() < 1e-9);
        // A 10° jump in 8 ms is 1250 °/s: alarm.
        let mut q = held;
        q[1] += 10.0;
        for _ in 0..3 {
            handle(&mut r, "tt_put_servo_joint_to_buf", &json!({"targetPos": q}));
        }
        r.step(t0 + Duration::from_millis(100));
        assert_eq!(r.state(), 4);
        assert!(r.tt.is_none());
    }

    #[test]
    fn refuses_motion_when_not_ready() {
        let mut r = robot();
        r.mode = 0;
        let q = json!({"targetPos": [0, -90, 90, -90, -90, 0], "speed": 10});
        assert!(matches!(handle(&mut r, "moveByJoint", &q), Answer::Result(Value::Bool(false))));
        assert!(matches!(handle(&mut r, "noSuchMethod", &json!({})), Answer::Error(_)));
    }
}
