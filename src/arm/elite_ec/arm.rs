//! [`EliteEc`]: the Elite EC controller as an [`Arm`]: start-up sequence, joint moves polled to
//! completion, transparent-transmission streaming with fault checks on every tick, stop.

use std::time::{Duration, Instant};

use serde_json::{Value, json};

use super::client::{RpcConn, as_bool, as_f64s, as_i64};
use super::monitor::{Monitor, MonitorPacket, PERIOD};
use super::rpc::num;
use super::stream::{StreamStats, TtParams, TtStream};
use crate::arm::kinematics::{Kinematics, pose_to_isometry};
use crate::arm::{Arm, ArmError, ArmInfo, ArmState, JointsRad};
use crate::profile::RobotConfig;

/// How long a stale-looking monitor gets to deliver a packet before streaming calls it a
/// fault, when the streaming task itself has just run late (over two packet periods since its
/// previous point): one packet period. A stall of this process, not of the controller, delays
/// the monitor's reader too; the controller's packets are then waiting in the socket.
pub const STALE_RECHECK: Duration = PERIOD;

/// How the client connects and behaves.
#[derive(Debug, Clone)]
pub struct EliteEcConfig {
    /// JSON-RPC address, `host:port`.
    pub control_addr: String,
    /// Monitor address, `host:port`.
    pub monitor_addr: String,
    /// Timeout of every call (and of connecting).
    pub rpc_timeout: Duration,
    /// Transparent-transmission look-ahead, ms.
    pub tt_lookahead_ms: f64,
    /// Transparent-transmission smoothness (0..1).
    pub tt_smoothness: f64,
    /// Ask for a reply to every streamed point.
    pub tt_response_enable: bool,
    /// Monitor state older than this is a fault while streaming (3 packet periods); right after
    /// a stall of the streaming task itself, only if no packet arrives within [`STALE_RECHECK`].
    pub monitor_stale: Duration,
    /// `clearAlarm` attempts before giving up (the vendor's driver: 5, 0.2 s apart).
    pub alarm_clear_tries: u32,
    /// How long to wait for the servos after `set_servo_status`.
    pub servo_on_timeout: Duration,
}

impl EliteEcConfig {
    /// From the profile's robot section (host and ports).
    pub fn from_robot(r: &RobotConfig) -> Self {
        Self::with_addrs(
            r,
            format!("{}:{}", r.host, r.control_port),
            format!("{}:{}", r.host, r.monitor_port),
        )
    }

    /// From the profile's robot section with explicit addresses (an in-process emulator).
    pub fn with_addrs(r: &RobotConfig, control_addr: String, monitor_addr: String) -> Self {
        Self {
            control_addr,
            monitor_addr,
            rpc_timeout: Duration::from_millis(r.rpc_timeout_ms),
            tt_lookahead_ms: r.tt_lookahead_ms,
            tt_smoothness: r.tt_smoothness,
            tt_response_enable: r.tt_response_enable,
            monitor_stale: PERIOD * 3,
            alarm_clear_tries: 5,
            servo_on_timeout: Duration::from_secs(2),
        }
    }
}

/// The Elite EC client.
#[derive(Debug)]
pub struct EliteEc {
    cfg: EliteEcConfig,
    kin: Kinematics,
    rpc: Option<RpcConn>,
    monitor: Option<Monitor>,
    stream: Option<TtStream>,
    last_stream: StreamStats,
    kinematics_mismatch_mm: Option<f64>,
    /// When `stream` was last called (the gap tells whether this task itself ran late).
    last_stream_call: Option<Instant>,
}

/// What is wrong with the monitor.
enum MonitorFault {
    /// Its latest state is older than `monitor_stale`.
    Stale(ArmError),
    /// Anything else: no connection or state, connection lost, a controller fault.
    Other(ArmError),
}

fn robot_state_name(s: i32) -> &'static str {
    match s {
        0 => "stop",
        1 => "pause",
        2 => "emergency stop",
        3 => "running",
        4 => "error (alarm)",
        5 => "collision",
        _ => "unknown",
    }
}

/// A fault the controller reports in a monitor packet, if any.
pub fn packet_fault(p: &MonitorPacket) -> Option<String> {
    if p.emergency_stop == Some(1) || p.robot_state == 2 {
        return Some("emergency stop".into());
    }
    if p.collision == Some(1) || p.robot_state == 5 {
        return Some("collision".into());
    }
    if p.robot_state == 4 {
        return Some("controller alarm (state 4)".into());
    }
    None
}

impl EliteEc {
    /// A client; `kin` is the arm's kinematics without tool (used to check the controller's
    /// `positiveKinematic` at connect).
    pub fn new(cfg: EliteEcConfig, kin: Kinematics) -> Self {
        Self {
            cfg,
            kin,
            rpc: None,
            monitor: None,
            stream: None,
            last_stream: StreamStats::default(),
            kinematics_mismatch_mm: None,
            last_stream_call: None,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &EliteEcConfig {
        &self.cfg
    }

    /// The configuration, to change before `connect` (e.g. `monitor_stale` for an emulator on
    /// a loaded machine).
    pub fn config_mut(&mut self) -> &mut EliteEcConfig {
        &mut self.cfg
    }

    /// How far the controller's forward kinematics was from ours at connect, mm (flange
    /// position), if the controller answered `positiveKinematic`.
    pub fn kinematics_mismatch_mm(&self) -> Option<f64> {
        self.kinematics_mismatch_mm
    }

    /// Counters of the current (or last) stream.
    pub fn stream_stats(&self) -> StreamStats {
        self.stream.as_ref().map(TtStream::stats).unwrap_or(self.last_stream)
    }

    /// The latest monitor packet and its age.
    pub fn latest_packet(&self) -> Option<(MonitorPacket, Duration)> {
        self.monitor.as_ref().and_then(Monitor::latest)
    }

    /// A raw JSON-RPC call (diagnostics, bench).
    pub async fn call(&mut self, method: &str, params: Option<Value>) -> Result<Value, ArmError> {
        self.rpc_mut()?.call(method, params).await
    }

    fn rpc_mut(&mut self) -> Result<&mut RpcConn, ArmError> {
        self.rpc.as_mut().ok_or_else(|| ArmError::NotReady("not connected".into()))
    }

    async fn int(&mut self, method: &str) -> Result<i64, ArmError> {
        let v = self.rpc_mut()?.call(method, None).await?;
        as_i64(method, &v)
    }

    async fn boolean(&mut self, method: &str, params: Option<Value>) -> Result<bool, ArmError> {
        let v = self.rpc_mut()?.call(method, params).await?;
        as_bool(method, &v)
    }

    async fn startup(&mut self) -> Result<ArmInfo, ArmError> {
        // 1. Remote mode.
        let mode = self.int("getRobotMode").await?;
        if mode != 2 {
            let name = match mode {
                0 => "teach",
                1 => "play",
                _ => "unknown",
            };
            return Err(ArmError::NotReady(format!(
                "the robot is in {name} mode ({mode}); switch the teach pendant to remote mode"
            )));
        }
        // 2. E-stop.
        if self.int("get_estop_status").await? != 0 {
            return Err(ArmError::NotReady("the emergency stop is pressed; release it and try again".into()));
        }
        // 3. Alarms: clearAlarm until the state is 0.
        let mut state = self.int("getRobotState").await?;
        if state == 3 {
            // Moving (a program runs): stop first, as the vendor's ROS driver does.
            self.boolean("stop", None).await?;
        }
        let mut tries = 0;
        while state != 0 {
            if tries >= self.cfg.alarm_clear_tries {
                return Err(ArmError::NotReady(format!(
                    "the controller stays in state {state} ({}) after {tries} clearAlarm attempts; clear the alarm on the teach pendant",
                    robot_state_name(state as i32)
                )));
            }
            tries += 1;
            self.rpc_mut()?.call("clearAlarm", None).await?;
            tokio::time::sleep(Duration::from_millis(200)).await;
            state = self.int("getRobotState").await?;
        }
        // 4. Motors.
        if !self.boolean("getMotorStatus", None).await? && !self.boolean("syncMotorStatus", None).await? {
            return Err(ArmError::NotReady("syncMotorStatus failed: motor encoders not synchronised".into()));
        }
        // 5. Servo on.
        if !self.boolean("getServoStatus", None).await? {
            let ok = self.boolean("set_servo_status", Some(json!({"status": 1}))).await?;
            if !ok {
                return Err(ArmError::NotReady(
                    "the controller refused servo-on (set_servo_status returned false)".into(),
                ));
            }
            let until = Instant::now() + self.cfg.servo_on_timeout;
            while !self.boolean("getServoStatus", None).await? {
                if Instant::now() > until {
                    return Err(ArmError::NotReady(format!(
                        "servos not on {} ms after set_servo_status",
                        self.cfg.servo_on_timeout.as_millis()
                    )));
                }
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        }
        // 6. Model, version, joints, pose.
        let subtype = self.int("getRobotSubtype").await.ok();
        let model = match subtype {
            Some(3) => "EC63".to_string(),
            Some(6) => "EC66".to_string(),
            Some(12) => "EC612".to_string(),
            Some(n) => format!("EC subtype {n}"),
            None => "EC (unknown subtype)".to_string(),
        };
        let version = match self.rpc_mut()?.call("getSoftVersion", None).await {
            Ok(Value::String(s)) => Some(s),
            Ok(v) => Some(v.to_string()),
            Err(_) => None,
        };
        let joints_v = match self.rpc_mut()?.call("get_joint_pos", None).await {
            Ok(v) => v,
            // Firmware before 2.19.2 only has getRobotPos.
            Err(ArmError::Refused { .. }) => self.rpc_mut()?.call("getRobotPos", None).await?,
            Err(e) => return Err(e),
        };
        let j = as_f64s("get_joint_pos", &joints_v, 6)?;
        let joints_rad: JointsRad = std::array::from_fn(|i| j[i].to_radians());
        // 7. Our kinematics against the controller's.
        let deg: Vec<Value> = j[..6].iter().map(|v| num(*v)).collect();
        match self.rpc_mut()?.call("positiveKinematic", Some(json!({"targetPos": deg, "unit_type": 1}))).await
        {
            Ok(v) => {
                if let Ok(p) = as_f64s("positiveKinematic", &v, 6) {
                    let ours = self.kin.base_from_flange(&joints_rad).translation.vector;
                    let d = (ours - nalgebra::Vector3::new(p[0], p[1], p[2])).norm();
                    self.kinematics_mismatch_mm = Some(d);
                    if d > 1.0 {
                        tracing::warn!(
                            "controller forward kinematics differ from the profile's by {d:.1} mm (a TCP set on the controller, or robot.dh is wrong)"
                        );
                    }
                }
            }
            Err(e) => tracing::info!("positiveKinematic not available: {e}"),
        }
        // 8. Monitor state: a packet received after all of the above that shows the servos on.
        // Packets queued in the socket before servo-on still count as new when the reader is
        // behind (a loaded machine), so a new packet alone is not enough.
        let mark = self.monitor.as_ref().map(Monitor::packets).unwrap_or(0);
        let until = Instant::now() + self.cfg.rpc_timeout.max(Duration::from_millis(500));
        loop {
            let current = self
                .monitor
                .as_ref()
                .filter(|m| m.packets() > mark)
                .and_then(Monitor::latest)
                .is_some_and(|(p, _)| p.servo_ready == 1);
            if current {
                break;
            }
            if let Some(e) = self.monitor.as_ref().and_then(Monitor::error) {
                return Err(ArmError::Protocol(format!("monitor: {e}")));
            }
            if Instant::now() > until {
                let why = if self.monitor.as_ref().is_some_and(|m| m.packets() > mark) {
                    "the monitor port's state packets do not show the servos on"
                } else {
                    "no state packet on the monitor port"
                };
                return Err(ArmError::NotReady(why.into()));
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        Ok(ArmInfo { model, version, joints_rad })
    }

    /// The current fault of the monitor, if any: stale, ended or a controller fault.
    fn monitor_fault(&self) -> Option<ArmError> {
        self.monitor_check().map(|f| match f {
            MonitorFault::Stale(e) | MonitorFault::Other(e) => e,
        })
    }

    /// [`Self::monitor_fault`], telling a stale state from the other faults.
    fn monitor_check(&self) -> Option<MonitorFault> {
        let Some(m) = &self.monitor else {
            return Some(MonitorFault::Other(ArmError::NotReady("no monitor connection".into())));
        };
        if m.ended() {
            let e = m.error().map(|e| e.to_string()).unwrap_or_else(|| "ended".into());
            return Some(MonitorFault::Other(ArmError::Fault(format!("monitor connection lost: {e}"))));
        }
        match m.latest() {
            None => Some(MonitorFault::Other(ArmError::Fault("no monitor state".into()))),
            Some((_, age)) if age > self.cfg.monitor_stale => {
                Some(MonitorFault::Stale(ArmError::Fault(format!(
                    "monitor state stale: last packet {} ms ago (limit {} ms)",
                    age.as_millis(),
                    self.cfg.monitor_stale.as_millis()
                ))))
            }
            Some((p, _)) => packet_fault(&p).map(|f| MonitorFault::Other(ArmError::Fault(f))),
        }
    }

    /// [`Self::monitor_fault`] for a stream point; `own_gap` is the time since this task's
    /// previous point. When that gap is over two packet periods, this task itself ran late (the
    /// process was not scheduled), so the monitor's reader did not run either and the
    /// controller's packets may be waiting in the socket: a stale state then gets up to
    /// [`STALE_RECHECK`] more (looked at after each 1 ms sleep) to turn fresh. Otherwise, and for
    /// every other fault, the answer is immediate.
    async fn settled_monitor_fault(&self, own_gap: Option<Duration>) -> Option<ArmError> {
        let stale = match self.monitor_check()? {
            MonitorFault::Other(e) => return Some(e),
            MonitorFault::Stale(e) => e,
        };
        if own_gap.is_none_or(|g| g <= 2 * PERIOD) {
            return Some(stale);
        }
        let until = Instant::now() + STALE_RECHECK;
        while Instant::now() < until {
            tokio::time::sleep(Duration::from_millis(1)).await;
            match self.monitor_check() {
                None => {
                    tracing::warn!(
                        gap_ms = own_gap.map_or(0, |g| g.as_millis()),
                        "{stale} after this task ran late; fresh again within the recheck"
                    );
                    return None;
                }
                Some(MonitorFault::Other(e)) => return Some(e),
                Some(MonitorFault::Stale(_)) => {}
            }
        }
        self.monitor_fault()
    }

    /// Ends a stream after a fault: best-effort clear and stop (errors ignored: the fault is
    /// what gets reported).
    async fn abort_stream(&mut self) {
        if let Some(s) = self.stream.take() {
            self.last_stream = s.stats();
        }
        if let Some(rpc) = self.rpc.as_mut()
            && rpc.alive()
        {
            let _ = TtStream::finish(rpc).await;
        }
    }
}

impl Arm for EliteEc {
    async fn connect(&mut self) -> Result<ArmInfo, ArmError> {
        self.stream = None;
        self.rpc = Some(RpcConn::connect(&self.cfg.control_addr, self.cfg.rpc_timeout).await?);
        self.monitor = Some(
            Monitor::connect(&self.cfg.monitor_addr, self.cfg.rpc_timeout)
                .await
                .map_err(|e| ArmError::Connection(format!("monitor {}: {e}", self.cfg.monitor_addr)))?,
        );
        match self.startup().await {
            Ok(info) => Ok(info),
            Err(e) => {
                self.rpc = None;
                self.monitor = None;
                Err(e)
            }
        }
    }

    async fn move_joints(&mut self, target_rad: JointsRad, speed_fraction: f64) -> Result<(), ArmError> {
        if self.stream.is_some() {
            return Err(ArmError::NotReady("streaming: stop streaming before a joint move".into()));
        }
        if target_rad.iter().any(|v| !v.is_finite()) || !(speed_fraction > 0.0 && speed_fraction <= 1.0) {
            return Err(ArmError::NotReady("joint move target or speed not valid".into()));
        }
        let deg: [f64; 6] = target_rad.map(f64::to_degrees);
        let speed = (speed_fraction * 100.0).clamp(1.0, 100.0);
        let p = json!({"targetPos": deg.to_vec(), "speed": num(speed.round()), "acc": 10, "dec": 10});
        if !self.boolean("moveByJoint", Some(p)).await? {
            return Err(ArmError::Refused { call: "moveByJoint".into(), message: "returned false".into() });
        }
        // Poll until the controller is no longer running and the arm is at the target.
        let start_joints = self.latest_packet().map(|(p, _)| p.joints_deg).unwrap_or_default();
        let dist = (0..6).map(|i| (deg[i] - start_joints[i]).abs()).fold(0.0, f64::max);
        let budget = Duration::from_secs_f64(10.0 + dist / (10.0 * speed_fraction));
        let until = Instant::now() + budget;
        loop {
            tokio::time::sleep(Duration::from_millis(20)).await;
            let state = self.int("getRobotState").await?;
            match state {
                2 | 4 | 5 => {
                    return Err(ArmError::Fault(format!(
                        "joint move ended in state {state} ({})",
                        robot_state_name(state as i32)
                    )));
                }
                3 => {}
                _ => {
                    let at = self
                        .latest_packet()
                        .map(|(p, _)| (0..6).all(|i| (p.joints_deg[i] - deg[i]).abs() < 0.05))
                        .unwrap_or(false);
                    if at {
                        return Ok(());
                    }
                }
            }
            if Instant::now() > until {
                let _ = self.rpc_mut()?.call("stop", None).await;
                return Err(ArmError::Timeout {
                    call: "moveByJoint".into(),
                    timeout_ms: budget.as_millis() as u64,
                });
            }
        }
    }

    async fn start_streaming(&mut self, period_s: f64) -> Result<(), ArmError> {
        if let Some(e) = self.monitor_fault() {
            return Err(e);
        }
        let params = TtParams {
            lookahead_ms: self.cfg.tt_lookahead_ms,
            t_ms: (period_s * 1000.0).clamp(2.0, 100.0),
            smoothness: self.cfg.tt_smoothness,
            response_enable: self.cfg.tt_response_enable,
        };
        self.last_stream_call = None;
        let rpc = self.rpc_mut()?;
        self.stream = Some(TtStream::start(rpc, params).await?);
        Ok(())
    }

    async fn stream(&mut self, setpoint_rad: JointsRad) -> Result<(), ArmError> {
        if self.stream.is_none() {
            return Err(ArmError::NotReady("not streaming".into()));
        }
        let alive = self.rpc.as_ref().is_some_and(RpcConn::alive);
        if !alive {
            self.abort_stream().await;
            return Err(ArmError::Connection("control connection lost while streaming".into()));
        }
        let now = Instant::now();
        let own_gap = self.last_stream_call.replace(now).map(|t| now - t);
        if let Some(e) = self.settled_monitor_fault(own_gap).await {
            self.abort_stream().await;
            return Err(e);
        }
        let (Some(rpc), Some(s)) = (self.rpc.as_mut(), self.stream.as_mut()) else {
            return Err(ArmError::NotReady("not streaming".into()));
        };
        if let Err(e) = s.put(rpc, &setpoint_rad).await {
            self.abort_stream().await;
            return Err(e);
        }
        Ok(())
    }

    async fn stop_streaming(&mut self) -> Result<(), ArmError> {
        if let Some(s) = self.stream.take() {
            self.last_stream = s.stats();
        }
        let rpc = self.rpc_mut()?;
        TtStream::finish(rpc).await
    }

    async fn stop(&mut self) -> Result<(), ArmError> {
        if let Some(s) = self.stream.take() {
            self.last_stream = s.stats();
        }
        let rpc = self.rpc_mut()?;
        let ok = rpc.call("stop", None).await?;
        if !as_bool("stop", &ok)? {
            return Err(ArmError::Refused { call: "stop".into(), message: "returned false".into() });
        }
        Ok(())
    }

    fn latest_state(&self) -> Option<ArmState> {
        let m = self.monitor.as_ref()?;
        let (p, age) = m.latest()?;
        let received = Instant::now().checked_sub(age).unwrap_or_else(Instant::now);
        Some(ArmState {
            joints_rad: std::array::from_fn(|i| p.joints_deg[i].to_radians()),
            base_from_flange: pose_to_isometry(&p.flange_pose.unwrap_or(p.tcp_pose)),
            received,
            servo_on: p.servo_ready == 1,
            moving: p.robot_state == 3,
            estop: p.emergency_stop == Some(1) || p.robot_state == 2,
            fault: packet_fault(&p),
        })
    }
}
