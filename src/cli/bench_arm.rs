//! `scribe bench arm`: the Elite EC client against the emulator on loopback. Measures JSON-RPC
//! round-trip latency and the streaming tick jitter at the control rate, through the real code
//! path (start-up sequence, safety limits, transparent transmission with no replies).
//!
//! The emulator runs on its own thread and runtime (as a separate controller would); the
//! client runs on a single-threaded runtime of its own, like the session's arm task.

use std::time::{Duration, Instant};

use clap::Args as ClapArgs;

use super::Context;
use crate::arm::elite_ec::{EliteEc, EliteEcConfig, EmulatorConfig, EmulatorHandle, EmulatorThread};
use crate::arm::kinematics::Kinematics;
use crate::arm::limits::{Limited, Limits};
use crate::arm::rt::make_current_thread_realtime;
use crate::arm::ticker::Ticker;
use crate::arm::{Arm, ArmError};
use crate::command::{CommandError, CommandResult};

/// Options of `scribe bench arm`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// JSON-RPC round trips to time (getRobotState).
    #[arg(long, default_value_t = 2000)]
    pub rpc_calls: usize,
    /// Seconds of streaming.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Streaming rate, Hz (default: the profile's robot.control_rate_hz).
    #[arg(long)]
    pub rate_hz: Option<f64>,
    /// Run the client and emulator threads on the normal scheduler instead of SCHED_FIFO.
    #[arg(long)]
    pub no_realtime: bool,
}

/// Percentile `p` (0..100) of sorted values.
fn pct(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn summary(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (pct(&v, 50.0), pct(&v, 99.0), v.last().copied().unwrap_or(f64::NAN))
}

/// Runs the benchmark and prints the figures.
pub fn run(args: &Args, ctx: &Context) -> CommandResult {
    let robot = ctx.profile.robot.clone();
    let rate = args.rate_hz.unwrap_or(robot.control_rate_hz);
    if !((1.0..=500.0).contains(&rate) && args.seconds > 0.0 && args.seconds <= 600.0) {
        return Err(CommandError::input("--rate-hz must be 1..500 and --seconds 0..600"));
    }
    // The emulator on its own thread.
    let realtime = !args.no_realtime;
    let emu =
        EmulatorThread::start(EmulatorConfig { model: robot.model, ..EmulatorConfig::ephemeral() }, realtime)
            .map_err(CommandError::runtime)?;
    if let Some(e) = &emu.realtime_refused {
        eprintln!("emulator thread stays on the normal scheduler: {e}");
    }
    let handle = emu.handle();
    let sched = if !realtime {
        "normal scheduler (--no-realtime)".to_string()
    } else {
        match make_current_thread_realtime(50) {
            Ok(()) => "SCHED_FIFO".to_string(),
            Err(e) => format!("normal scheduler (SCHED_FIFO refused: {e})"),
        }
    };
    let rt =
        tokio::runtime::Builder::new_current_thread().enable_all().build().map_err(CommandError::runtime)?;
    let result = rt.block_on(bench(args, ctx, rate, handle, &sched));
    drop(emu);
    result
}

async fn bench(args: &Args, ctx: &Context, rate: f64, h: &EmulatorHandle, sched: &str) -> CommandResult {
    let robot = &ctx.profile.robot;
    let kin = Kinematics::for_robot(robot).map_err(CommandError::input)?;
    let cfg = EliteEcConfig::with_addrs(robot, h.control_addr().to_string(), h.monitor_addr().to_string());
    let mut arm = EliteEc::new(cfg, kin.clone());
    let info = arm.connect().await.map_err(CommandError::runtime)?;
    println!(
        "scribe bench arm: Elite EC client vs the in-process emulator on loopback ({}, {}); client thread: {sched}",
        info.model,
        info.version.as_deref().unwrap_or("?")
    );

    // 1. JSON-RPC round trips.
    let mut rtt = Vec::with_capacity(args.rpc_calls);
    for _ in 0..args.rpc_calls {
        let t = Instant::now();
        arm.call("getRobotState", None).await.map_err(CommandError::runtime)?;
        rtt.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let (p50, p99, max) = summary(rtt);
    println!(
        "JSON-RPC round trip (getRobotState, {} calls): p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms",
        args.rpc_calls
    );

    // 2. Streaming: move to a pen-down pose over the board's nominal place, then hold it with a
    //    slow 5° sine on joint 6, behind the limits.
    let period = Duration::from_secs_f64(1.0 / rate);
    let kin_tool = kin.with_tool(ctx.profile.pen.tool_offset_mm);
    let board = ctx.profile.board.base_from_board.isometry();
    let above = board * nalgebra::Point3::new(40.0, 40.0, -ctx.profile.pen.approach_height_mm);
    let pen_down = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::from(above.coords),
        nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), std::f64::consts::PI),
    );
    let q0 = kin_tool.ik(&pen_down, &info.joints_rad).map_err(CommandError::runtime)?;
    arm.move_joints(q0, 0.5).await.map_err(CommandError::runtime)?;
    let limits = Limits::new(robot.limits.clone(), period.as_secs_f64());
    let mut arm = Limited::new(arm, limits, kin_tool);
    arm.start_streaming(period.as_secs_f64()).await.map_err(CommandError::runtime)?;
    let ticks = (args.seconds * rate).round() as u64;
    let mut jitter = Vec::with_capacity(ticks as usize);
    let mut send = Vec::with_capacity(ticks as usize);
    let mut missed = 0;
    let mut ticker = Ticker::new(period);
    let mut failure: Option<ArmError> = None;
    let mut depth_max: f64 = 0.0;
    for _ in 0..ticks {
        let tick = ticker.tick().await;
        let late = Instant::now().duration_since(tick.due);
        missed += tick.missed;
        jitter.push(late.as_secs_f64() * 1e3);
        let t = tick.index as f64 * period.as_secs_f64();
        let mut q = q0;
        q[5] += 5f64.to_radians() * (2.0 * std::f64::consts::PI * 0.5 * t).sin();
        let s = Instant::now();
        if let Err(e) = arm.stream(q).await {
            failure = Some(e);
            break;
        }
        send.push(s.elapsed().as_secs_f64() * 1e3);
        depth_max = depth_max.max(arm.inner().stream_stats().depth_estimate);
    }
    let emu = h.tt_stats();
    let stop = arm.stop_streaming().await;
    if let Some(e) = failure {
        return Err(CommandError::runtime(e));
    }
    stop.map_err(CommandError::runtime)?;
    let n = jitter.len();
    let worst_tick = jitter.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| i).unwrap_or(0);
    let (j50, j99, jmax) = summary(jitter);
    let (s50, s99, smax) = summary(send);
    println!(
        "Streaming at {rate} Hz for {} s ({n} ticks; tt_put_servo_joint_to_buf, response_enable {}, safety limits on):",
        args.seconds,
        i32::from(robot.tt_response_enable)
    );
    let verdict = if j99 <= 1.0 { "met" } else { "MISSED" };
    println!(
        "  tick jitter (lateness vs the tick's slot): p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs (tick {worst_tick}); target p99 <= 1 ms: {verdict}",
        j50 * 1e3,
        j99 * 1e3,
        jmax * 1e3
    );
    println!(
        "  time to send one setpoint: p50 {s50:.3} ms, p99 {s99:.3} ms, max {smax:.3} ms; missed ticks {missed}"
    );
    let t_ms = period.as_secs_f64() * 1e3;
    println!(
        "  controller buffer (emulator FIFO): max depth {} points ({:.0} ms at t = {t_ms:.0} ms), underruns {}, {} received, {} played; client estimate max {depth_max:.1} points",
        emu.max_depth,
        emu.max_depth as f64 * t_ms,
        emu.underruns,
        emu.received,
        emu.played
    );
    Ok(())
}
