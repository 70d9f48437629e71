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
