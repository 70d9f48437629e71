//! The Elite EC client against the in-process loopback emulator: start-up and its refusals, a
//! streamed circle, faults mid-stream, malformed input, safety limits, golden vectors.
//!
//! Timing margins are generous where the test does not measure a requirement (the machine is
//! shared with other builds); the monitor staleness limit is raised to 100 ms except in the test
//! that checks it.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use scribe::arm::elite_ec::emulator::TtStats;
use scribe::arm::elite_ec::monitor::{self, MonitorPacket};
use scribe::arm::elite_ec::{
    EliteEc, EliteEcConfig, Emulator, EmulatorConfig, EmulatorHandle, client::RpcConn, stream,
};
use scribe::arm::kinematics::Kinematics;
use scribe::arm::limits::{LimitViolation, Limited, Limits};
use scribe::arm::{Arm, ArmError, JointsRad};
use scribe::profile::{LimitsConfig, RobotConfig};
use tokio::io::{AsyncBufReadExt, AsyncWriteExt, BufReader};

const PERIOD: Duration = Duration::from_millis(8);
const TOOL_MM: [f64; 3] = [0.0, 0.0, 150.0];

async fn emulator() -> EmulatorHandle {
    Emulator::spawn(EmulatorConfig::ephemeral()).await.unwrap()
}

fn client(h: &EmulatorHandle) -> EliteEc {
    let robot = RobotConfig::default();
    let mut cfg =
        EliteEcConfig::with_addrs(&robot, h.control_addr().to_string(), h.monitor_addr().to_string());
    cfg.monitor_stale = Duration::from_millis(100);
    EliteEc::new(cfg, Kinematics::for_robot(&robot).unwrap())
}

fn tool_kin() -> Kinematics {
    Kinematics::for_robot(&RobotConfig::default()).unwrap().with_tool(TOOL_MM)
}

/// Pen pointing straight down at `p` (base mm).
fn pen_down_at(p: Point3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(p.coords),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

fn home() -> JointsRad {
    RobotConfig::default().home_joints_deg.map(f64::to_radians)
}

/// A joint setpoint with the pen down at `p`, nearest to `near`.
fn joints_at(k: &Kinematics, p: Point3<f64>, near: &JointsRad) -> JointsRad {
    k.ik(&pen_down_at(p), near).unwrap()
}

async fn connected() -> (EmulatorHandle, EliteEc) {
    let h = emulator().await;
    let mut arm = client(&h);
    arm.connect().await.unwrap();
    (h, arm)
}

/// Moves to a pen-down pose near the circle and starts streaming; returns the joints there.
async fn stream_ready(arm: &mut EliteEc) -> JointsRad {
    let k = tool_kin();
    let q = joints_at(&k, Point3::new(0.0, -450.0, 200.0), &home());
    arm.move_joints(q, 1.0).await.unwrap();
    arm.start_streaming(PERIOD.as_secs_f64()).await.unwrap();
    q
}

/// Streams `q` every tick until `stop(tick)` returns true or an error; returns the tick of the
/// error (if any) and the error.
async fn stream_hold(
    arm: &mut EliteEc,
    q: JointsRad,
    ticks: usize,
    mut at_tick: impl FnMut(usize),
) -> Option<(usize, ArmError)> {
    let mut iv = tokio::time::interval(PERIOD);
    for t in 0..ticks {
        iv.tick().await;
        at_tick(t);
        if let Err(e) = arm.stream(q).await {
            return Some((t, e));
        }
    }
    None
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn startup_sequence_succeeds_and_reads_the_arm() {
    let h = emulator().await;
    h.unsync_motors();
    let mut arm = client(&h);
    let info = arm.connect().await.unwrap();
    assert_eq!(info.model, "EC66");
    assert!(info.version.is_some());
    for i in 0..6 {
        assert!((info.joints_rad[i] - home()[i]).abs() < 1e-9);
    }
    let s = arm.latest_state().unwrap();
    assert!(s.servo_on && !s.estop && s.fault.is_none());
    // Our kinematics agree with the (emulated) controller's positiveKinematic.
    assert!(arm.kinematics_mismatch_mm().unwrap() < 1e-6);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn startup_clears_a_transient_alarm() {
    let h = emulator().await;
    h.raise_alarm("transient", false);
    let mut arm = client(&h);
    arm.connect().await.unwrap();
    assert_eq!(h.robot_state(), 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn startup_refusals_name_the_cause() {
    type Setup = fn(&EmulatorHandle);
    let cases: [(&str, Setup, &str); 4] = [
        ("teach mode", |h| h.set_mode(0), "teach mode"),
        ("e-stop", |h| h.set_estop(true), "emergency stop"),
        ("sticky alarm", |h| h.raise_alarm("joint 3 encoder", true), "clearAlarm"),
        ("servo-on refused", |h| h.refuse_servo_on(true), "servo-on"),
    ];
    for (name, setup, want) in cases {
        let h = emulator().await;
        setup(&h);
        let mut arm = client(&h);
        match arm.connect().await {
            Err(ArmError::NotReady(msg)) => assert!(msg.contains(want), "{name}: {msg}"),
            other => panic!("{name}: {other:?}"),
        }
        // Nothing moves after a refusal.
        assert!(arm.stream([0.0; 6]).await.is_err(), "{name}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn streamed_circle_is_followed_within_half_a_millimetre() {
    let (h, mut arm) = connected().await;
    let k = tool_kin();
    let center = Point3::new(0.0, -450.0, 200.0);
    let radius = 100.0;
    let start = center + Vector3::new(radius, 0.0, 0.0);
    let q0 = joints_at(&k, start, &home());
    arm.move_joints(q0, 1.0).await.unwrap();
    let limits = Limits::new(LimitsConfig::default(), PERIOD.as_secs_f64());
    let mut arm = Limited::new(arm, limits, k.clone());
    arm.start_streaming(PERIOD.as_secs_f64()).await.unwrap();

    // Angular speed ramps up over 1 s to one turn per 4 s (157 mm/s), holds for 1 s to settle,
    // then one full turn is measured; then it ramps down.
    let w_max = 2.0 * std::f64::consts::PI / 4.0;
    let (ramp, settle, measure) = (1.0, 1.0, 4.0);
    let total = ramp + settle + measure + ramp;
    let mut iv = tokio::time::interval(PERIOD);
    let (mut phase, mut q) = (0.0, q0);
    let mut worst: f64 = 0.0;
    let mut samples = 0;
    let dt = PERIOD.as_secs_f64();
    let ticks = (total / dt) as usize;
    for i in 0..ticks {
        iv.tick().await;
        let t = i as f64 * dt;
        let w = if t < ramp {
            w_max * t / ramp
        } else if t > total - ramp {
            w_max * ((total - t) / ramp).max(0.0)
        } else {
            w_max
        };
        phase += w * dt;
        let p = center + Vector3::new(radius * phase.cos(), radius * phase.sin(), 0.0);
        q = joints_at(&k, p, &q);
        arm.stream(q).await.unwrap();
        if t > ramp + settle && t < ramp + settle + measure {
            let s = arm.latest_state().unwrap();
            let tip = s.base_from_flange * Point3::from(Vector3::from(TOOL_MM));
            let d = tip - center;
            let err = ((d.x.hypot(d.y) - radius).powi(2) + d.z.powi(2)).sqrt();
            worst = worst.max(err);
            samples += 1;
        }
    }
    arm.stop_streaming().await.unwrap();
    let stats: TtStats = h.tt_stats();
    assert!(samples > 300, "only {samples} samples");
    assert!(worst < 0.5, "worst path error {worst:.3} mm");
    assert_eq!(h.robot_state(), 0, "stopped at the end");
    assert!(!stats.active, "buffer cleared");
    eprintln!("circle: worst path error {worst:.4} mm over {samples} samples; TT {stats:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn connection_drop_mid_stream_is_detected_within_two_periods() {
    let (h, mut arm) = connected().await;
    let q = stream_ready(&mut arm).await;
    let mut dropped_at = None;
    let r = stream_hold(&mut arm, q, 500, |t| {
        if t == 50 {
            h.drop_connections();
            dropped_at = Some(Instant::now());
        }
    })
    .await;
    let (tick, err) = r.expect("the drop was not detected");
    let waited = dropped_at.unwrap().elapsed();
    // The drop happens before tick 50's setpoint; the error must come by tick 52.
    assert!(tick <= 52, "detected at tick {tick} ({} ms after the drop): {err}", waited.as_millis());
    eprintln!(
        "drop detected at tick {tick} (dropped before tick 50), {} µs after the drop: {err}",
        waited.as_micros()
    );
    assert!(matches!(err, ArmError::Connection(_) | ArmError::Fault(_)), "{err}");
    // Streaming stopped: no more setpoints go out.
    assert!(matches!(arm.stream(q).await, Err(ArmError::NotReady(_))));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn alarm_estop_and_collision_mid_stream_stop_streaming() {
    for case in ["alarm", "emergency stop", "collision"] {
        let (h, mut arm) = connected().await;
        let q = stream_ready(&mut arm).await;
        let r = stream_hold(&mut arm, q, 500, |t| {
            if t == 30 {
                match case {
                    "alarm" => h.raise_alarm("joint 2 overcurrent", false),
                    "emergency stop" => h.set_estop(true),
                    _ => h.collide(),
                }
            }
        })
        .await;
        let (tick, err) = r.expect("fault not reported");
        assert!(tick < 60, "{case} reported at tick {tick}");
        let want = case;
        assert!(matches!(&err, ArmError::Fault(m) if m.contains(want)), "{err}");
        assert!(!h.tt_stats().active);
        assert!(matches!(arm.stream(q).await, Err(ArmError::NotReady(_))));
        assert!(arm.latest_state().unwrap().fault.is_some());
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stale_monitor_is_a_fault_while_streaming() {
    let h = emulator().await;
    let robot = RobotConfig::default();
    let cfg = EliteEcConfig::with_addrs(&robot, h.control_addr().to_string(), h.monitor_addr().to_string());
    assert_eq!(cfg.monitor_stale, Duration::from_millis(24), "3 cycles of 8 ms");
    let mut arm = client(&h);
    arm.connect().await.unwrap();
    let q = stream_ready(&mut arm).await;
    let r = stream_hold(&mut arm, q, 500, |t| {
        if t == 20 {
            h.stop_monitor(true);
        }
    })
    .await;
    let (_, err) = r.expect("stale state not reported");
    assert!(matches!(&err, ArmError::Fault(m) if m.contains("stale")), "{err}");
}

/// The client's own runtime stalls (here: its only thread blocked for 60 ms) while the
/// controller keeps sending: the packets wait in the socket, and the state is fresh again as
/// soon as the reader runs. That is not a silent controller, so streaming goes on.
#[tokio::test(flavor = "current_thread")]
async fn a_stall_of_the_client_itself_is_not_a_stale_monitor() {
    let emu = scribe::arm::elite_ec::EmulatorThread::start(EmulatorConfig::ephemeral(), false).unwrap();
    let h = emu.handle();
    let robot = RobotConfig::default();
    let cfg = EliteEcConfig::with_addrs(&robot, h.control_addr().to_string(), h.monitor_addr().to_string());
    assert_eq!(cfg.monitor_stale, Duration::from_millis(24));
    let mut arm = EliteEc::new(cfg, Kinematics::for_robot(&robot).unwrap());
    arm.connect().await.unwrap();
    let q = stream_ready(&mut arm).await;
    for _ in 0..3 {
        arm.stream(q).await.unwrap();
        tokio::time::sleep(PERIOD).await;
    }
    std::thread::sleep(Duration::from_millis(60));
    arm.stream(q).await.expect("a stall of this runtime is not the controller's silence");
    // A controller that really is silent, while this task keeps its pace, is still a fault.
    h.stop_monitor(true);
    let mut err = None;
    for _ in 0..250 {
        if let Err(e) = arm.stream(q).await {
            err = Some(e);
            break;
        }
        tokio::time::sleep(PERIOD).await;
    }
    let err = err.expect("silent monitor not reported");
    assert!(matches!(&err, ArmError::Fault(m) if m.contains("stale")), "{err}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn garbled_monitor_packet_is_an_error_not_a_panic() {
    let (h, mut arm) = connected().await;
    let q = stream_ready(&mut arm).await;
    let r = stream_hold(&mut arm, q, 500, |t| {
        if t == 20 {
            h.garble_monitor(true);
        }
    })
    .await;
    let (_, err) = r.expect("garbled packet not reported");
    assert!(matches!(&err, ArmError::Fault(m) if m.contains("tail")), "{err}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn short_old_firmware_packets_are_accepted() {
    let h = emulator().await;
    h.short_packets(Some(611));
    let mut arm = client(&h);
    arm.connect().await.unwrap();
    let (p, _) = arm.latest_packet().unwrap();
    assert_eq!(p.robot_mode, 2);
    assert!(p.joint_acc.is_some() && p.joint_temperature.is_none());
    assert!(arm.latest_state().is_some());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_json_reply_is_an_error_not_a_panic() {
    let (h, mut arm) = connected().await;
    h.garbage_replies(1);
    match arm.call("getRobotState", None).await {
        Err(ArmError::Protocol(m)) => assert!(m.contains("getRobotState"), "{m}"),
        other => panic!("{other:?}"),
    }
    // The connection is still usable afterwards.
    assert_eq!(arm.call("getRobotMode", None).await.unwrap(), serde_json::json!(2));
    // Garbage during start-up fails the connect cleanly.
    let h2 = emulator().await;
    h2.garbage_replies(1);
    let mut arm2 = client(&h2);
    assert!(matches!(arm2.connect().await, Err(ArmError::Protocol(_))));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_reply_times_out_and_late_reply_is_dropped() {
    let (h, mut arm) = connected().await;
    h.delay_replies(Duration::from_millis(700)); // rpc timeout is 500 ms
    assert!(matches!(arm.call("getRobotMode", None).await, Err(ArmError::Timeout { .. })));
    h.delay_replies(Duration::ZERO);
    tokio::time::sleep(Duration::from_millis(400)).await; // the late reply arrives now
    assert_eq!(arm.call("getRobotState", None).await.unwrap(), serde_json::json!(0));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn setpoint_outside_the_workspace_is_never_sent() {
    let (h, mut arm) = connected().await;
    let k = tool_kin();
    let q0 = joints_at(&k, Point3::new(0.0, -450.0, 200.0), &home());
    arm.move_joints(q0, 1.0).await.unwrap();
    let cfg = LimitsConfig { workspace_max_mm: [700.0, 700.0, 200.5], ..LimitsConfig::default() };
    let mut arm = Limited::new(arm, Limits::new(cfg, PERIOD.as_secs_f64()), k.clone());
    arm.start_streaming(PERIOD.as_secs_f64()).await.unwrap();
    arm.stream(q0).await.unwrap();
    tokio::time::sleep(Duration::from_millis(50)).await;
    let before = h.tt_stats().received;
    assert_eq!(before, 1);
    // 1 mm above the box's top.
    let q = joints_at(&k, Point3::new(0.0, -450.0, 201.5), &q0);
    match arm.stream(q).await {
        Err(ArmError::Limit(LimitViolation::Workspace { axis: 'z', by_mm, .. })) => {
            assert!((by_mm - 1.0).abs() < 1e-6)
        }
        other => panic!("{other:?}"),
    }
    tokio::time::sleep(Duration::from_millis(50)).await;
    assert_eq!(h.tt_stats().received, before, "the violating setpoint reached the controller");
    assert!(!h.tt_stats().active, "streaming stopped on the violation");
}

/// A stand-in controller that records request lines and answers `0`/`true`.
async fn recording_server() -> (std::net::SocketAddr, tokio::sync::mpsc::UnboundedReceiver<String>) {
    let l = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = l.local_addr().unwrap();
    let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
    tokio::spawn(async move {
        let (s, _) = l.accept().await.unwrap();
        let (r, mut w) = s.into_split();
        let mut lines = BufReader::new(r).lines();
        while let Ok(Some(line)) = lines.next_line().await {
            let v: serde_json::Value = serde_json::from_str(&line).unwrap();
            let method = v["method"].as_str().unwrap().to_string();
            tx.send(format!("{line}\n")).unwrap();
            if method == "tt_put_servo_joint_to_buf" {
                continue; // response_enable 0: no reply
            }
            let result = if method == "get_transparent_transmission_state" { "0" } else { "true" };
            let reply = format!("{{\"jsonrpc\":\"2.0\",\"result\":\"{result}\",\"id\":{}}}\n", v["id"]);
            w.write_all(reply.as_bytes()).await.unwrap();
        }
    });
    (addr, rx)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn golden_request_lines() {
    let (addr, mut rx) = recording_server().await;
    let mut rpc = RpcConn::connect(&addr.to_string(), Duration::from_secs(2)).await.unwrap();
    rpc.call("getRobotMode", None).await.unwrap();
    rpc.call("set_servo_status", Some(serde_json::json!({"status": 1}))).await.unwrap();
    let params = stream::TtParams { lookahead_ms: 40.0, t_ms: 8.0, smoothness: 0.1, response_enable: false };
    let mut tt = stream::TtStream::start(&mut rpc, params).await.unwrap();
    tt.put(&mut rpc, &[0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, std::f64::consts::PI])
        .await
        .unwrap();
    stream::TtStream::finish(&mut rpc).await.unwrap();
    let want = [
        r#"{"jsonrpc":"2.0","method":"getRobotMode","id":1}"#,
        r#"{"jsonrpc":"2.0","method":"set_servo_status","params":{"status":1},"id":2}"#,
        r#"{"jsonrpc":"2.0","method":"get_transparent_transmission_state","id":3}"#,
        r#"{"jsonrpc":"2.0","method":"transparent_transmission_init","params":{"lookahead":40,"response_enable":0,"smoothness":0.1,"t":8},"id":4}"#,
        r#"{"jsonrpc":"2.0","method":"tt_put_servo_joint_to_buf","params":{"targetPos":[0.0,-90.0,0.0,0.0,0.0,180.0]},"id":5}"#,
        r#"{"jsonrpc":"2.0","method":"tt_clear_servo_joint_buf","params":{"clear":0},"id":6}"#,
        r#"{"jsonrpc":"2.0","method":"stop","id":7}"#,
    ];
    for w in want {
        let got = tokio::time::timeout(Duration::from_secs(2), rx.recv()).await.unwrap().unwrap();
        assert_eq!(got, format!("{w}\n"));
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn golden_monitor_packet_from_the_emulator() {
    // Known fields → bytes → the same fields.
    let p = MonitorPacket {
        timestamp_ms: 1_700_000_000_000,
        joints_deg: [1.0, -2.0, 3.0, -4.0, 5.0, -6.0, 0.0, 0.0],
        tcp_pose: [100.0, -450.0, 200.0, 3.0, 0.0, 1.5],
        robot_state: 3,
        servo_ready: 1,
        can_motor_run: 1,
        robot_mode: 2,
        collision: Some(0),
        emergency_stop: Some(0),
        tcp_speed: Some(157.0),
        ..Default::default()
    };
    let b = monitor::encode(&p, 1024);
    let mut want = p.clone();
    // Optional fields the packet always carries at full length decode as zeros.
    want.analog_input = Some([0.0; 3]);
    want.analog_output = Some([0.0; 5]);
    want.digital_input = Some(0);
    want.digital_output = Some(0);
    want.flange_pose = Some([0.0; 6]);
    want.user_flange_pose = Some([0.0; 6]);
    want.joint_speed_deg_s = Some([0.0; 8]);
    want.tcp_acc = Some(0.0);
    want.joint_acc = Some([0.0; 8]);
    want.joint_temperature = Some([0.0; 6]);
    want.joint_torque = Some([0.0; 6]);
    want.ext_joint_torque = Some([0.0; 6]);
    want.ext_tcp_force_in_tool = Some([0.0; 6]);
    want.drag_state = Some(0);
    assert_eq!(monitor::decode(&b).unwrap(), want);
    // And a live packet from the emulator: length 1024, tail, joints as configured.
    let h = emulator().await;
    let live = scribe::arm::elite_ec::emulator::probe_monitor(h.monitor_addr()).await.unwrap();
    assert_eq!(&live.joints_deg[..6], &EmulatorConfig::default().initial_joints_deg);
    assert_eq!(live.robot_mode, 2);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn streaming_with_replies_and_the_emulated_kind() {
    let robot = RobotConfig { tt_response_enable: true, ..RobotConfig::default() };
    let (h, mut arm) = scribe::arm::elite_ec::spawn_emulated(&robot).await.unwrap();
    arm.connect().await.unwrap();
    let q = stream_ready(&mut arm).await;
    assert!(stream_hold(&mut arm, q, 50, |_| {}).await.is_none());
    arm.stop_streaming().await.unwrap();
    assert_eq!(h.tt_stats().received, 50);
    assert_eq!(arm.stream_stats().sent, 50);
    // Every point was answered: the next call's reply is its own.
    assert_eq!(arm.call("getRobotMode", None).await.unwrap(), serde_json::json!(2));
}

#[test]
fn emulate_command_refuses_non_loopback_and_serves_on_loopback() {
    use std::io::BufRead;
    use std::process::{Command, Stdio};
    let exe = env!("CARGO_BIN_EXE_scribe");
    let out = Command::new(exe).args(["emulate", "ec", "--bind", "0.0.0.0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--allow-remote"));
    let mut child = Command::new(exe)
        .args(["emulate", "ec", "--port", "0", "--monitor-port", "0"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    child.kill().unwrap();
    let _ = child.wait();
    assert!(line.contains("JSON-RPC on 127.0.0.1:") && line.contains("monitor on 127.0.0.1:"), "{line}");
}
