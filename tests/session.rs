//! The live session: safety transitions, board-frame exactness, replay, the whole write flow.

use scribe::dmp::Skill;
use scribe::profile::{DisturbanceKind, Profile, RobotKind, SessionMode};
use scribe::session::live::{SessionOptions, run_simulated};

fn sim_profile(disturbance: DisturbanceKind) -> Profile {
    let mut p = Profile::sim();
    p.robot.kind = RobotKind::Sim;
    p.session.disturbance = disturbance;
    p
}

/// A 3-stroke character-like skill (一, 丨, 一) in a 100 px box.
fn skill(p: &Profile) -> Skill {
    let strokes = vec![
        vec![[10.0, 20.0], [50.0, 22.0], [90.0, 20.0]],
        vec![[50.0, 5.0], [51.0, 50.0], [50.0, 95.0]],
        vec![[15.0, 80.0], [50.0, 81.0], [85.0, 80.0]],
    ];
    Skill::from_strokes_px(&strokes, &[], [0.0, 0.0, 100.0, 100.0], p).unwrap()
}

#[test]
fn undisturbed_simulated_write_is_accurate() {
    let p = sim_profile(DisturbanceKind::None);
    let dir = tempfile::tempdir().unwrap();
    let opts = SessionOptions { out_dir: Some(dir.path().into()), auto_start: true, ..Default::default() };
    let r = run_simulated(&p, &skill(&p), &opts).unwrap();
    println!("{}", r.report.to_text());
    assert!(r.report.completed, "{:?}", r.final_state);
    assert!(r.report.rms_mm < 0.3, "{}", r.report.rms_mm);
}

#[test]
fn paper_disturbance_simulated_write() {
    for mode in [SessionMode::Board, SessionMode::Paper] {
        let mut p = sim_profile(DisturbanceKind::Paper);
        p.session.mode = mode;
        let opts = SessionOptions { auto_start: true, ..Default::default() };
        let r = run_simulated(&p, &skill(&p), &opts).unwrap();
        println!("{}", r.report.to_text());
        if mode == SessionMode::Board {
            assert!(r.report.completed, "{:?}", r.final_state);
            assert!(r.report.max_mm < 3.0, "{}", r.report.max_mm);
        }
    }
}

#[test]
fn the_default_tracker_writes_closer_than_the_alpha_beta_blend_tracker() {
    // Session 5's tracker (adaptive alpha-beta, each estimate blended in over one frame,
    // constant-velocity prediction) against the default (multi-model, applied at once, velocity
    // decaying): the RMS over seeds 1–5 of the paper disturbance on the simulated clock. Both
    // complete every session, so the blend path is exercised too.
    let rms = |old: bool| {
        let mut sq = 0.0;
        for seed in 1..=5 {
            let mut p = sim_profile(DisturbanceKind::Paper);
            p.session.seed = seed;
            if old {
                p.tracking.filter = scribe::profile::FilterKind::AlphaBeta;
                p.tracking.blend_ms = 1000.0 / p.camera.fps;
                p.tracking.velocity_decay_ms = 0.0;
            }
            let opts = SessionOptions { auto_start: true, ..Default::default() };
            let r = run_simulated(&p, &skill(&p), &opts).unwrap();
            assert!(r.report.completed, "old {old}, seed {seed}: {:?}", r.final_state);
            sq += r.report.rms_mm.powi(2);
        }
        (sq / 5.0).sqrt()
    };
    let (new, old) = (rms(false), rms(true));
    println!("paper disturbance, seeds 1-5: default {new:.3} mm, alpha-beta + blend {old:.3} mm");
    assert!(new < old, "default {new} mm vs alpha-beta + blend {old} mm");
}

use scribe::arm::sim::SimArmFaults;
use scribe::session::control::OperatorCommand;
use scribe::session::plan::SegmentKind;
use scribe::session::record::{Log, report};
use scribe::session::safety::{HoldCause, SafetyState, StopCause};

fn transitions(log: &Log) -> Vec<(f64, SafetyState)> {
    log.ticks.iter().flat_map(|t| t.transitions.iter().map(|x| (x.t_s, x.to.clone()))).collect()
}

fn run_logged(
    p: &Profile,
    opts: SessionOptions,
) -> (scribe::session::live::SessionResult, Log, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let opts = SessionOptions { out_dir: Some(dir.path().into()), auto_start: true, ..opts };
    let r = run_simulated(p, &skill(p), &opts).unwrap();
    let log = Log::read(&dir.path().join("session.jsonl")).unwrap();
    assert!(log.end.is_some(), "the log ends with its end line");
    (r, log, dir)
}

/// The stroke being written at `t_s` in the log.
fn stroke_at(log: &Log, t_s: f64) -> Option<usize> {
    log.ticks.iter().find(|t| t.t_s >= t_s).and_then(|t| t.segment.and_then(|k| k.stroke()))
}

#[test]
fn tracking_loss_holds_then_resumes_the_same_stroke() {
    let p = sim_profile(DisturbanceKind::None);
    // A dry run tells when the second stroke is being written; hide the markers for 0.6 s then.
    let (_, dry, _d0) = run_logged(&p, SessionOptions::default());
    let in_stroke: Vec<f64> = dry
        .ticks
        .iter()
        .filter(|t| matches!(t.segment, Some(SegmentKind::Stroke { stroke: 1 })))
        .map(|t| t.t_s)
        .collect();
    let t0 = in_stroke[in_stroke.len() / 4];
    let (r, log, _d) =
        run_logged(&p, SessionOptions { occlusions: vec![(t0, t0 + 0.6)], ..Default::default() });
    let tr = transitions(&log);
    let hold = tr
        .iter()
        .find(|(_, s)| matches!(s, SafetyState::Holding { cause: HoldCause::TrackingLost { .. } }))
        .expect("a tracking-loss hold");
    // Held after the loss timeout (250 ms) past the last frame, not before.
    assert!(hold.0 > t0 + 0.2 && hold.0 < t0 + 0.4, "{hold:?} {t0}");
    let resume = tr.iter().find(|(t, s)| *t > hold.0 && matches!(s, SafetyState::Writing)).expect("resumed");
    assert!(resume.0 > t0 + 0.6, "{resume:?}");
    let before = stroke_at(&log, hold.0 - 0.01);
    let after = stroke_at(&log, resume.0 + 0.01);
    assert!(before.is_some() && before == after, "{before:?} {after:?}");
    let lifted = log
        .ticks
        .iter()
        .filter(|t| t.t_s > hold.0 + p.pen.lift_time_s + 0.02 && t.t_s < resume.0)
        .all(|t| t.target_board_mm[2] <= -p.pen.lift_height_mm + 1e-6);
    assert!(lifted, "pen up during the hold");
    assert!(r.report.completed, "{:?}", r.final_state);
    assert_eq!(r.report.holds.len(), 1);
    assert_eq!(r.report.holds[0].cause, "tracking-lost");
    assert!(r.report.rms_mm < 0.3, "{}", r.report.to_text());
}

#[test]
fn board_too_fast_holds() {
    let mut p = sim_profile(DisturbanceKind::Translate);
    p.session.disturbance_max_speed_mm_s = 200.0;
    p.tracking.max_board_speed_mm_s = 40.0;
    p.robot.limits.max_tool_accel_mm_s2 = 1e6;
    p.robot.limits.max_tool_speed_mm_s = 1e4;
    p.robot.limits.max_joint_step_deg = 30.0;
    let (r, log, _d) = run_logged(&p, SessionOptions::default());
    let tr = transitions(&log);
    assert!(
        tr.iter().any(|(_, s)| matches!(s, SafetyState::Holding { cause: HoldCause::BoardTooFast { .. } })),
        "{tr:?}"
    );
    assert!(r.report.holds.iter().any(|h| h.cause == "board-too-fast"));
}

#[test]
fn limit_violation_stops() {
    let mut p = sim_profile(DisturbanceKind::None);
    // A workspace floor just above the board surface: the first pen-down violates it.
    let nominal = p.board.base_from_board.isometry();
    let surface_z = (nominal * nalgebra::Point3::new(40.0, 40.0, 0.0)).z;
    p.robot.limits.workspace_min_mm[2] = surface_z + 5.0;
    let (r, log, _d) = run_logged(&p, SessionOptions::default());
    assert!(
        matches!(&r.final_state, SafetyState::Stopped { cause: StopCause::LimitViolation(m) } if m.contains("workspace")),
        "{:?}",
        r.final_state
    );
    let last = log.ticks.last().unwrap();
    assert!(last.state.is_stopped() && last.setpoint_rad.is_none(), "nothing sent after the stop");
}

#[test]
fn arm_disconnect_and_fault_stop_with_the_log_intact() {
    let p = sim_profile(DisturbanceKind::None);
    let faults = SimArmFaults { disconnect_after_setpoints: Some(300), ..Default::default() };
    let (r, log, _d) = run_logged(&p, SessionOptions { arm_faults: faults, ..Default::default() });
    assert!(
        matches!(r.final_state, SafetyState::Stopped { cause: StopCause::Disconnected(_) }),
        "{:?}",
        r.final_state
    );
    assert!(log.ticks.len() >= 300);
    let alarm = SimArmFaults { alarm_after_setpoints: Some(100), ..Default::default() };
    let (r, _, _d) = run_logged(&p, SessionOptions { arm_faults: alarm, ..Default::default() });
    assert!(
        matches!(r.final_state, SafetyState::Stopped { cause: StopCause::ArmFault(_) }),
        "{:?}",
        r.final_state
    );
}

#[test]
fn interrupt_lifts_the_pen_then_stops_and_abort_stops_at_once() {
    let p = sim_profile(DisturbanceKind::None);
    let cmds = vec![(3.2, OperatorCommand::Interrupt)];
    let (r, log, _d) = run_logged(&p, SessionOptions { scripted_commands: cmds, ..Default::default() });
    assert_eq!(r.final_state, SafetyState::Stopped { cause: StopCause::Interrupted });
    let stop_t = transitions(&log).last().unwrap().0;
    assert!(stop_t >= 3.2 + p.pen.lift_time_s - 0.01, "lifted first: {stop_t}");
    let last_sent = log.ticks.iter().rev().find(|t| t.setpoint_rad.is_some()).unwrap();
    assert!(last_sent.target_board_mm[2] <= -p.pen.lift_height_mm + 1e-6, "pen up at the stop");
    assert!(!r.report.completed);

    let cmds = vec![(3.2, OperatorCommand::Abort)];
    let (r, log, _d) = run_logged(&p, SessionOptions { scripted_commands: cmds, ..Default::default() });
    assert_eq!(r.final_state, SafetyState::Stopped { cause: StopCause::Abort });
    assert!((transitions(&log).last().unwrap().0 - 3.2).abs() < 0.01);
}

#[test]
fn operator_pause_waits_for_resume() {
    let p = sim_profile(DisturbanceKind::None);
    let cmds = vec![(3.0, OperatorCommand::Pause), (4.0, OperatorCommand::Resume)];
    let (r, log, _d) = run_logged(&p, SessionOptions { scripted_commands: cmds, ..Default::default() });
    let tr = transitions(&log);
    let hold =
        tr.iter().find(|(_, s)| matches!(s, SafetyState::Holding { cause: HoldCause::Operator })).unwrap();
    let resume = tr.iter().find(|(t, s)| *t > hold.0 && matches!(s, SafetyState::Writing)).unwrap();
    assert!((hold.0 - 3.0).abs() < 0.01 && (resume.0 - 4.0).abs() < 0.01, "{tr:?}");
    assert!(r.report.completed);
}

#[test]
fn replay_reproduces_the_report() {
    let p = sim_profile(DisturbanceKind::Paper);
    let (r, log, _d) = run_logged(&p, SessionOptions::default());
    assert_eq!(report(&log), r.report);
}

/// The whole `write` flow in real time on the sim profile with the in-process sim arm (the EC
/// emulator row is `scribe bench live`: a debug build on a loaded machine can starve its
/// monitor, which the client rightly treats as a fault), then `replay` gives the same report.
#[test]
fn write_command_then_replay() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let profile = dir.path().join("p.yaml");
    std::fs::write(&profile, "robot:\n  kind: sim\n").unwrap();
    let bin = env!("CARGO_BIN_EXE_scribe");
    let o = std::process::Command::new(bin)
        .arg("--profile")
        .arg(&profile)
        .args(["write", "--char", "中", "--disturb", "paper", "--seed", "3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("stroke 1/"), "{stdout}");
    assert!(stdout.contains("total:"), "{stdout}");
    for f in ["session.jsonl", "report.json", "written.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let r = std::process::Command::new(bin)
        .args(["replay", "--json"])
        .arg(out.join("session.jsonl"))
        .output()
        .unwrap();
    assert!(r.status.success());
    let replayed: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(replayed, saved);
    // Bad input: exit 2 with a message.
    let e = std::process::Command::new(bin)
        .args(["write", "--mode", "diagonal", "--char", "中"])
        .output()
        .unwrap();
    assert_eq!(e.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&e.stderr).contains("--mode"));
}

/// `camera.kind: rendered`: rendered images through the real marker detector in the loop.
#[cfg(feature = "opencv")]
#[test]
fn rendered_camera_simulated_write_completes() {
    let mut p = sim_profile(DisturbanceKind::Paper);
    p.session.mode = SessionMode::Board;
    p.tracking.predict = true;
    p.camera.kind = scribe::profile::CameraKind::Rendered;
    let opts = SessionOptions { auto_start: true, ..Default::default() };
    let r = run_simulated(&p, &skill(&p), &opts).unwrap();
    println!("{}", r.report.to_text());
    assert!(r.report.completed, "{:?}", r.final_state);
    assert!(r.report.rms_mm < 0.8, "{}", r.report.rms_mm);
    assert!(r.report.max_mm < 3.0, "{}", r.report.max_mm);
}

#[cfg(not(feature = "opencv"))]
#[test]
fn rendered_camera_needs_the_opencv_feature() {
    let mut p = sim_profile(DisturbanceKind::None);
    p.camera.kind = scribe::profile::CameraKind::Rendered;
    let opts = SessionOptions { auto_start: true, ..Default::default() };
    let e = run_simulated(&p, &skill(&p), &opts).unwrap_err();
    assert!(e.to_string().contains("--features opencv"), "{e}");
}

#[test]
fn real_camera_is_refused_in_the_simulated_session() {
    let mut p = sim_profile(DisturbanceKind::None);
    p.camera.kind = scribe::profile::CameraKind::Opencv;
    let opts = SessionOptions { auto_start: true, ..Default::default() };
    let e = run_simulated(&p, &skill(&p), &opts).unwrap_err();
    assert!(e.to_string().contains("camera.kind opencv"), "{e}");
}

/// `board` mode with perfect tracking under a pose step: the DMP lives in board coordinates, so
/// the commanded board points are exactly those of a run without the step, and once the
/// setpoint smoother and the arm have settled the pen writes exactly where it would have on the
/// unmoved board (board frame, within 0.01 mm), although the board moved 3 mm and 2° in the base
/// frame.
#[test]
fn board_mode_is_exact_in_the_board_frame_under_a_pose_step() {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    use scribe::session::control::PenState;
    use scribe::session::record::pen_tip_on_board;

    let mut p = sim_profile(DisturbanceKind::None);
    p.session.mode = SessionMode::Board;
    p.tracking.predict = false;
    // The step itself is "infinitely fast": keep the speed check and the tool limits out of
    // the way (they have their own tests); this test is about where the pen writes.
    p.tracking.max_board_speed_mm_s = 1e9;
    p.tracking.max_board_rate_deg_s = 1e9;
    p.robot.limits.max_tool_speed_mm_s = 1e6;
    p.robot.limits.max_tool_accel_mm_s2 = 1e9;
    p.robot.limits.max_joint_step_deg = 90.0;
    let perfect = SessionOptions { perfect_tracking: true, ..Default::default() };
    let (still, still_log, _d0) = run_logged(&p, perfect.clone());
    assert!(still.report.completed);

    // Step in the middle of the second stroke.
    let (first, last) = {
        let t: Vec<f64> = still_log
            .ticks
            .iter()
            .filter(|t| t.segment.and_then(|k| k.stroke()) == Some(1) && t.pen == PenState::Down)
            .map(|t| t.t_s)
            .collect();
        (t[0], t[t.len() - 1])
    };
    let t_step = first + 0.2 * (last - first);
    assert!(last - t_step > 0.8, "the stroke must go on long enough after the step: {first}..{last}");
    let nominal = p.board.base_from_board.isometry();
    let stepped = nominal
        * Isometry3::from_parts(
            Translation3::new(2.0, -2.2, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 2f64.to_radians()),
        );
    let dir = tempfile::tempdir().unwrap();
    let track = dir.path().join("step.jsonl");
    let line = |t: f64, pose: &Isometry3<f64>| {
        serde_json::json!({ "t_s": t, "base_from_board": pose }).to_string() + "\n"
    };
    std::fs::write(
        &track,
        [line(0.0, &nominal), line(t_step, &nominal), line(t_step + 1e-3, &stepped), line(1e4, &stepped)]
            .concat(),
    )
    .unwrap();
    p.session.disturbance = DisturbanceKind::Replay;
    p.session.disturbance_file = Some(track);
    let (moved, moved_log, _d1) = run_logged(&p, perfect);
    assert!(moved.report.completed, "{:?}", moved.final_state);
    assert_eq!(still_log.ticks.len(), moved_log.ticks.len());

    let (mut compared, mut max_moved_mm) = (0, 0.0f64);
    for (a, b) in still_log.ticks.iter().zip(&moved_log.ticks) {
        // The plan in board coordinates does not see the board move at all.
        assert_eq!(a.target_board_mm, b.target_board_mm, "t = {}", a.t_s);
        if b.t_s > t_step && b.t_s < t_step + 0.02 {
            // Just after the step the base-frame command really moved: 2 to 3 mm away.
            let (ta, tb) = (a.tool_base_mm.unwrap(), b.tool_base_mm.unwrap());
            let d = ((ta[0] - tb[0]).powi(2) + (ta[1] - tb[1]).powi(2)).sqrt();
            assert!(d < 3.5, "{d}");
        }
        if b.t_s > t_step + 0.5 && b.pen == PenState::Down {
            let (pa, pb) = (
                pen_tip_on_board(&still_log.header, a).unwrap(),
                pen_tip_on_board(&moved_log.header, b).unwrap(),
            );
            let d = ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2)).sqrt();
            assert!(d < 0.01, "t = {}: pen on the board {pa:?} vs {pb:?} ({d} mm)", b.t_s);
            let base_a = a.tool_base_mm.unwrap();
            let base_b = b.tool_base_mm.unwrap();
            let moved_mm = ((base_a[0] - base_b[0]).powi(2) + (base_a[1] - base_b[1]).powi(2)).sqrt();
            max_moved_mm = max_moved_mm.max(moved_mm);
            compared += 1;
        }
    }
    assert!(compared > 50, "{compared} pen-down ticks compared after the step");
    assert!(max_moved_mm > 1.0, "the base-frame commands differ by up to {max_moved_mm} mm");

    // Seen by the camera, with the profile's tool limits and prediction: the jump of the
    // estimate is spread out by the setpoint smoother (its share of the pen's acceleration is
    // capped) instead of tripping the acceleration limit.
    let defaults = Profile::sim();
    p.robot.limits = defaults.robot.limits.clone();
    p.tracking = defaults.tracking.clone();
    let (limited, limited_log, _d2) = run_logged(&p, SessionOptions::default());
    assert!(limited.report.completed, "{:?}", limited.final_state);
    let period = p.control_period_s();
    let tools: Vec<[f64; 3]> = limited_log.ticks.iter().filter_map(|t| t.tool_base_mm).collect();
    let max_accel = tools
        .windows(3)
        .map(|w| {
            (0..3).map(|i| (w[2][i] - 2.0 * w[1][i] + w[0][i]).powi(2)).sum::<f64>().sqrt()
                / (period * period)
        })
        .fold(0.0f64, f64::max);
    assert!(max_accel <= defaults.robot.limits.max_tool_accel_mm_s2, "{max_accel} mm/s²");
}

/// 中 on the sim arm (24 ms lag, 125 Hz) under the paper disturbance with `seed`: the setting
/// of `scribe bench live` on the simulated clock.
fn zhong_session(seed: u64) -> (scribe::session::live::SessionResult, Log, tempfile::TempDir, Profile) {
    let mut p = sim_profile(DisturbanceKind::Paper);
    p.robot.control_rate_hz = 125.0;
    p.session.sim_arm_lag_ms = 24.0;
    p.session.seed = seed;
    p.session.auto_resume = true;
    // Below the sim profile's 5000 mm/s²: with the refined 中 strokes (stroke ends moved by
    // strokes::refine) no seed's summed acceleration passes 5000 any more; at 4500 some do.
    p.robot.limits.max_tool_accel_mm_s2 = 4500.0;
    let img = scribe::strokes::reference::render_char(&scribe::strokes::reference::demo_char(), 256);
    let ex = scribe::strokes::extract_image(&image::DynamicImage::ImageLuma8(img), &p.extraction).unwrap();
    let pts: Vec<Vec<[f64; 2]>> = ex.strokes.iter().map(|s| s.points_px.clone()).collect();
    let w: Vec<Vec<f64>> = ex.strokes.iter().map(|s| s.width_px.clone()).collect();
    let skill = Skill::from_strokes_px(&pts, &w, ex.bbox_px(), &p).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = SessionOptions { out_dir: Some(dir.path().into()), auto_start: true, ..Default::default() };
    let r = run_simulated(&p, &skill, &opts).unwrap();
    let log = Log::read(&dir.path().join("session.jsonl")).unwrap();
    (r, log, dir, p)
}

#[test]
fn summed_stroke_and_board_accelerations_are_shaped_instead_of_stopping_the_session() {
    // Sessions where the stroke's acceleration at a corner plus the board correction's (each
    // within its budget) pass the limit: before the shaper these sessions stopped on "pen tip
    // acceleration over the limit". Which seeds do depends on the tracker, so the seeds are
    // searched: every session tried must complete within the limit, and at least two must have
    // needed the shaper.
    let mut shaped = 0;
    for seed in 0..40 {
        let (r, log, _d, p) = zhong_session(seed);
        assert!(r.report.completed, "seed {seed}: {:?}", r.final_state);
        let dt = p.control_period_s();
        let tools: Vec<nalgebra::Vector3<f64>> =
            log.ticks.iter().filter_map(|t| t.tool_base_mm.map(nalgebra::Vector3::from)).collect();
        let worst =
            tools.windows(3).map(|w| ((w[2] - w[1]) - (w[1] - w[0])).norm() / (dt * dt)).fold(0.0, f64::max);
        assert!(worst <= p.robot.limits.max_tool_accel_mm_s2 + 1e-6, "seed {seed}: {worst} mm/s²");
        // Without the shaper the session would have stopped: some tick wanted the board point
        // mapped through the pose, at an acceleration over the limit.
        let max = p.robot.limits.max_tool_accel_mm_s2;
        let prevented = log
            .ticks
            .windows(3)
            .filter(|w| {
                let (Some(a), Some(b), Some(_)) = (w[0].tool_base_mm, w[1].tool_base_mm, w[2].tool_base_mm)
                else {
                    return false;
                };
                let wanted =
                    (w[2].used_base_from_board * nalgebra::Point3::from(w[2].target_board_mm)).coords;
                let (a, b) = (nalgebra::Vector3::from(a), nalgebra::Vector3::from(b));
                ((wanted - b) - (b - a)).norm() / (dt * dt) > max
            })
            .count();
        if prevented > 0 {
            println!("seed {seed}: {prevented} ticks shaped under the limit, RMS {:.3} mm", r.report.rms_mm);
            shaped += 1;
            if shaped == 2 {
                return;
            }
        }
    }
    panic!("only {shaped} of 40 seeds needed the shaper");
}
