//! The DMP test cases of dmp-notes.md §5 (thresholds from its §3 with margin), on the shared demo
//! stroke (the pydmps "2", 40 mm, T = 1 s, 500 samples; N = 50, α_y = 25, β_y = 6.25,
//! α_x = −ln 0.01, batch LS, RK4, dt = T/499), plus invalid-input errors.

use nalgebra::{DMatrix, DVector, Rotation3, Unit, Vector3};
use scribe::dmp::demo::Demo;
use scribe::dmp::skill::Skill;
use scribe::dmp::{Dmp, DmpError, Frame, tune};
use scribe::profile::{DmpConfig, Integrator, Profile};

fn demo2() -> Demo {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/demo_stroke.csv")).unwrap();
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.trim().parse().unwrap()).collect();
        t.push(v[0]);
        y.push(vec![v[1], v[2]]);
    }
    Demo::from_positions(t, y).unwrap()
}

fn cfg() -> DmpConfig {
    DmpConfig::default()
}

fn dt() -> f64 {
    1.0 / 499.0
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// Steps the DMP (identity frame) until time `t_end`, returning the position.
fn run_until(dmp: &Dmp, t_end: f64, dt: f64) -> Vec<f64> {
    let mut s = dmp.initial_state();
    let f = Frame::identity(dmp.dim());
    let n = (t_end / dt).round() as usize;
    for _ in 0..n {
        dmp.step(&mut s, dt, &f, None).unwrap();
    }
    s.position().to_vec()
}

/// Max deviation between a rollout under `frame` and L·y_repro + t.
fn frame_deviation(dmp: &Dmp, frame: &Frame) -> f64 {
    let base = dmp.rollout(dt(), &Frame::identity(dmp.dim())).unwrap();
    let moved = dmp.rollout(dt(), frame).unwrap();
    (0..base.len()).map(|k| dist(moved.point(k), &frame.apply(base.point(k)))).fold(0.0, f64::max)
}

fn rot2(deg: f64) -> DMatrix<f64> {
    let (s, c) = deg.to_radians().sin_cos();
    DMatrix::from_row_slice(2, 2, &[c, -s, s, c])
}

fn circle_demo(r: f64) -> Demo {
    let n = 500;
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for k in 0..n {
        let u = k as f64 / (n - 1) as f64;
        let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        let a = 2.0 * std::f64::consts::PI * s;
        t.push(u);
        y.push(vec![20.0 + r * a.cos(), 30.0 + r * a.sin()]);
    }
    Demo::from_positions(t, y).unwrap()
}

// 1
#[test]
fn unforced_dmp_converges_without_overshoot_and_forced_demo_reaches_goal() {
    let demo = demo2();
    let mut dmp = Dmp::fit(&demo, &cfg()).unwrap();
    let forced_tau = run_until(&dmp, 1.0, dt());
    let forced_3tau = run_until(&dmp, 3.0, dt());
    let g = dmp.goal_mm().to_vec();
    assert!(dist(&forced_tau, &g) < 0.05, "|y(τ) − g| = {}", dist(&forced_tau, &g));
    assert!(dist(&forced_3tau, &g) < 1e-3, "|y(3τ) − g| = {}", dist(&forced_3tau, &g));

    dmp.weights.iter_mut().for_each(|w| *w = 0.0);
    let y0 = dmp.start_mm().to_vec();
    let mut s = dmp.initial_state();
    let f = Frame::identity(2);
    let mut prev = y0.clone();
    for _ in 0..(3.0 / dt()).round() as usize {
        dmp.step(&mut s, dt(), &f, None).unwrap();
        for d in 0..2 {
            let (lo, hi) = (y0[d].min(g[d]), y0[d].max(g[d]));
            let p = s.position()[d];
            assert!(p >= lo - 1e-12 && p <= hi + 1e-12, "axis {d} overshoots: {p}");
            assert!((p - g[d]).abs() <= (prev[d] - g[d]).abs() + 1e-12, "axis {d} not monotone");
        }
        prev = s.position().to_vec();
    }
    let span = dist(&g, &y0);
    assert!(dist(s.position(), &g) < 1e-4 * span, "unforced |y(3τ) − g| = {}", dist(s.position(), &g));
}

// 2
#[test]
fn reproduction_errors_are_within_the_reference() {
    let demo = demo2();
    let r = tune::refit(&demo, &cfg()).unwrap();
    eprintln!("RK4: rmse {:.4} max {:.4} end {:.4} mm", r.rmse_mm, r.max_mm, r.end_mm);
    assert!(r.rmse_mm < 0.1, "rmse {}", r.rmse_mm);
    assert!(r.max_mm < 0.5, "max {}", r.max_mm);
    assert!(r.end_mm < 0.05, "end {}", r.end_mm);

    let euler = tune::refit(&demo, &DmpConfig { integrator: Integrator::Euler, ..cfg() }).unwrap();
    eprintln!("Euler: rmse {:.4} mm", euler.rmse_mm);
    assert!(euler.rmse_mm < 0.35, "euler rmse {}", euler.rmse_mm);

    let mut last = f64::INFINITY;
    for n in [5, 10, 20, 50, 100, 200] {
        let r = tune::refit(&demo, &DmpConfig { basis_count: n, ..cfg() }).unwrap();
        eprintln!("N={n}: rmse {:.4} mm", r.rmse_mm);
        assert!(r.rmse_mm < last, "RMSE must decrease with N: N={n} {} ≥ {last}", r.rmse_mm);
        last = r.rmse_mm;
    }

    // pydmps's wide basis (neighbours intersect at ≈ 0.965, α_x = 1) costs it 1.6 mm with its
    // per-basis LWR; the batch least-squares fit stays accurate with it (no LWR here).
    let wide = tune::refit(&demo, &DmpConfig { width_overlap: 0.965, alpha_x: 1.0, ..cfg() }).unwrap();
    eprintln!("overlap 0.965, α_x 1: rmse {:.4} mm", wide.rmse_mm);
    assert!(wide.rmse_mm < 0.1, "{}", wide.rmse_mm);
}

// 3
#[test]
fn frame_independent_output_is_the_similarity_of_the_reproduction() {
    let dmp = Dmp::fit(&demo2(), &cfg()).unwrap();
    let (y0, g) = (dmp.start_mm().to_vec(), dmp.goal_mm().to_vec());
    for deg in [0.0, 30.0, 90.0, 179.9, 180.0, -120.0] {
        for s in [0.5, 1.0, 1.5] {
            let t = DVector::from_row_slice(&[50.0, -20.0]);
            let measured = Frame::from_rigid(&rot2(deg), &t, s).unwrap();
            let dev_measured = frame_deviation(&dmp, &measured);
            let from_sg = Frame::from_start_goal(&y0, &g, &measured.apply(&y0), &measured.apply(&g)).unwrap();
            let dev_sg = frame_deviation(&dmp, &from_sg);
            // The start/goal frame must be the same similarity (180° must not fall back to R = I).
            let rerr = (from_sg.rotation() - rot2(deg)).abs().max();
            assert!(rerr < 1e-9, "θ={deg}: R differs by {rerr}");
            assert!((from_sg.scale() - s).abs() < 1e-12);
            assert!(dev_measured < 1e-9 && dev_sg < 1e-9, "θ={deg} s={s}: {dev_measured:e} {dev_sg:e}");
        }
    }
}

// 4
#[test]
fn classic_scaling_warps_rotated_strokes_but_is_exact_at_180() {
    let dmp = Dmp::fit(&demo2(), &cfg()).unwrap();
    let (y0, g) = (dmp.start_mm().to_vec(), dmp.goal_mm().to_vec());
    let rigid = Frame::from_rigid(&rot2(30.0), &DVector::from_row_slice(&[50.0, -20.0]), 1.0).unwrap();
    let classic = Frame::classic(&y0, &g, &rigid.apply(&y0), &rigid.apply(&g)).unwrap();
    let base = dmp.rollout(dt(), &Frame::identity(2)).unwrap();
    let out = dmp.rollout(dt(), &classic).unwrap();
    let dev = (0..base.len()).map(|k| dist(out.point(k), &rigid.apply(base.point(k)))).fold(0.0, f64::max);
    eprintln!("classic at 30°: {dev:.2} mm");
    assert!(dev > 10.0, "classic 30° deviates only {dev} mm");

    let flip = Frame::from_rigid(&rot2(180.0), &DVector::from_row_slice(&[10.0, 10.0]), 1.0).unwrap();
    let classic = Frame::classic(&y0, &g, &flip.apply(&y0), &flip.apply(&g)).unwrap();
    let out = dmp.rollout(dt(), &classic).unwrap();
    let dev = (0..base.len()).map(|k| dist(out.point(k), &flip.apply(base.point(k)))).fold(0.0, f64::max);
    assert!(dev < 1e-9, "classic 180°: {dev}");
    // The same DMP with R = I, s = 1 in both forms gives the same reproduction.
    let same = Frame::classic(&y0, &g, &y0, &g).unwrap();
    assert!(frame_deviation(&dmp, &same) < 1e-9);
}

// 5
#[test]
fn three_d_rotation_about_the_stroke_axis_needs_the_measured_rotation() {
    let d2 = demo2();
    let t = d2.t_s.clone();
    let y: Vec<Vec<f64>> = d2
        .y_mm
        .iter()
        .zip(&t)
        .map(|(p, &t)| vec![p[0], p[1], 6.0 * (std::f64::consts::PI * t).sin()])
        .collect();
    let demo = Demo::from_positions(t, y).unwrap();
    let dmp = Dmp::fit(&demo, &cfg()).unwrap();
    let (y0, g) = (dmp.start_mm().to_vec(), dmp.goal_mm().to_vec());
    let axis = Unit::new_normalize(Vector3::new(g[0] - y0[0], g[1] - y0[1], g[2] - y0[2]));
    let r = Rotation3::from_axis_angle(&axis, 40f64.to_radians());
    let rm = DMatrix::from_iterator(3, 3, r.matrix().iter().copied());
    let measured = Frame::from_rigid(&rm, &DVector::from_row_slice(&[5.0, -3.0, 2.0]), 1.0).unwrap();
    let dev = frame_deviation(&dmp, &measured);
    assert!(dev < 1e-9, "measured R: {dev:e}");
    // rot-min from the endpoints cannot see this rotation: a known limitation.
    let rot_min = Frame::from_start_goal(&y0, &g, &measured.apply(&y0), &measured.apply(&g)).unwrap();
    let base = dmp.rollout(dt(), &Frame::identity(3)).unwrap();
    let out = dmp.rollout(dt(), &rot_min).unwrap();
    let dev = (0..base.len()).map(|k| dist(out.point(k), &measured.apply(base.point(k)))).fold(0.0, f64::max);
    eprintln!("3-D rot-min deviation for 40° about the stroke axis: {dev:.2} mm");
    assert!(dev > 1.0);
}

// 6
#[test]
fn closed_stroke_fits_with_the_unit_scale_fallback_and_classic_is_refused() {
    let demo = circle_demo(10.0);
    let r = tune::refit(&demo, &cfg()).unwrap();
    eprintln!("circle: rmse {:.5} mm", r.rmse_mm);
    assert!(r.rmse_mm < 0.01, "rmse {}", r.rmse_mm);
    let dmp = r.dmp;
    let (y0, g) = (dmp.start_mm().to_vec(), dmp.goal_mm().to_vec());
    assert!(dist(&y0, &g) < 1e-9);
    let moved = [y0[0] + 30.0, y0[1] - 4.0];
    let f = dmp.frame_to(&moved, &moved).unwrap();
    assert_eq!(f.scale(), 1.0);
    let out = dmp.rollout(dt(), &f).unwrap();
    assert!(out.y_mm.iter().all(|v| v.is_finite()));
    assert!(frame_deviation(&dmp, &f) < 1e-9);
    let measured = Frame::from_rigid(&rot2(45.0), &DVector::from_row_slice(&[12.0, 7.0]), 1.0).unwrap();
    assert!(frame_deviation(&dmp, &measured) < 1e-9);
    assert!(matches!(Frame::classic(&y0, &g, &moved, &moved), Err(DmpError::DegenerateClassic { .. })));
}

// 7
#[test]
fn dots_and_tiny_demos_stay_put_and_bad_demos_are_errors() {
    let t: Vec<f64> = (0..500).map(|k| k as f64 / 499.0).collect();
    let dot = Demo::from_positions(t.clone(), vec![vec![3.0, 4.0]; 500]).unwrap();
    let dmp = Dmp::fit(&dot, &cfg()).unwrap();
    let wmax = dmp.weights.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    assert!(wmax < 1e-12, "dot weights up to {wmax}");
    let out = dmp.rollout(dt(), &Frame::identity(2)).unwrap();
    assert!(out.iter().all(|(_, p)| dist(p, &[3.0, 4.0]) == 0.0));
    let f = dmp.frame_to(&[10.0, 10.0], &[10.0, 10.0]).unwrap();
    assert!(dmp.rollout(dt(), &f).unwrap().iter().all(|(_, p)| dist(p, &[10.0, 10.0]) < 1e-12));

    let two = Demo::from_positions(vec![0.0, 0.5], vec![vec![0.0, 0.0], vec![1.0, 2.0]]).unwrap();
    let dmp = Dmp::fit(&two, &cfg()).unwrap();
    assert!(dmp.weights.iter().all(|w| w.is_finite()));
    assert!(dmp.rollout(0.008, &Frame::identity(2)).unwrap().y_mm.iter().all(|v| v.is_finite()));

    let p = Demo::from_path_mm(&[[1.0, 1.0]], None, &cfg()).unwrap();
    let dmp = Dmp::fit(&p, &cfg()).unwrap();
    assert!(
        dmp.rollout(0.008, &Frame::identity(2)).unwrap().iter().all(|(_, p)| dist(p, &[1.0, 1.0]) == 0.0)
    );

    assert!(matches!(Demo::from_positions(vec![], vec![]), Err(DmpError::Empty)));
    assert!(matches!(Demo::from_positions(vec![0.0], vec![vec![1.0, 1.0]]), Err(DmpError::ZeroDuration)));
    assert!(Demo::from_positions(vec![0.0, 0.0], vec![vec![1.0], vec![2.0]]).is_err());
    assert!(matches!(
        Demo::from_positions(vec![0.0, 1.0], vec![vec![f64::NAN, 1.0], vec![1.0, 1.0]]),
        Err(DmpError::NonFinite { .. })
    ));
    assert!(Demo::from_path_mm(&[], None, &cfg()).is_err());
    assert!(Demo::from_path_mm(&[[0.0, f64::INFINITY]], None, &cfg()).is_err());
    let mut bad = demo2();
    bad.ydd[7][1] = f64::NAN;
    assert!(Dmp::fit(&bad, &cfg()).is_err());
    let mut bad = demo2();
    bad.t_s[10] = bad.t_s[9];
    assert!(matches!(Dmp::fit(&bad, &cfg()), Err(DmpError::NonIncreasingTime { index: 10 })));
    assert!(Dmp::fit(&demo2(), &DmpConfig { alpha_y: f64::NAN, ..cfg() }).is_err());
    assert!(Dmp::fit(&demo2(), &DmpConfig { basis_count: 0, ..cfg() }).is_err());
    let dmp = Dmp::fit(&demo2(), &cfg()).unwrap();
    let mut s = dmp.initial_state();
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(dmp.step(&mut s, dt, &Frame::identity(2), None).is_err());
    }
    assert!(dmp.step(&mut s, 0.01, &Frame::identity(3), None).is_err());
    assert!(dmp.step(&mut s, 0.01, &Frame::identity(2), Some(&[1.0])).is_err());
    assert!(dmp.step(&mut s, 0.01, &Frame::identity(2), Some(&[1.0, f64::NAN])).is_err());
}

// 8
#[test]
fn temporal_scaling_is_exact_with_scaled_dt_and_close_at_the_same_dt() {
    let dmp = Dmp::fit(&demo2(), &cfg()).unwrap();
    let base = dmp.rollout(dt(), &Frame::identity(2)).unwrap();
    for k in [2.0, 0.5] {
        let mut slow = dmp.clone();
        slow.set_duration_s(k * dmp.duration_s()).unwrap();
        assert_eq!(slow.duration_s(), k * dmp.duration_s());
        let scaled = slow.rollout(k * dt(), &Frame::identity(2)).unwrap();
        assert_eq!(scaled.y_mm, base.y_mm, "k={k}: (kτ, k·dt) must be bit-identical");

        // Same dt: y'(t) ≈ y(t/k), compared at the samples where t/k is a base sample.
        let same = slow.rollout(dt(), &Frame::identity(2)).unwrap();
        let mut worst = 0.0f64;
        for i in 0..base.len() {
            let j = i as f64 * k;
            if (j - j.round()).abs() < 1e-9 && (j.round() as usize) < same.len() {
                worst = worst.max(dist(same.point(j.round() as usize), base.point(i)));
            }
        }
        eprintln!("k={k}: same-dt deviation {worst:e} mm");
        assert!(worst < 1e-3, "k={k}: {worst}");
    }
}

// 9
#[test]
fn euler_sub_steps_at_large_dt_and_is_first_order() {
    let mut dmp = Dmp::fit(&demo2(), &DmpConfig { integrator: Integrator::Euler, ..cfg() }).unwrap();
    let mut rk = dmp.clone();
    rk.integrator = Integrator::Rk4;
    // α_y·dt/τ = 25·0.008/0.1 = 2 ≥ 1.75: plain semi-implicit Euler would diverge.
    dmp.set_duration_s(0.1).unwrap();
    rk.set_duration_s(0.1).unwrap();
    let e = dmp.rollout(0.008, &Frame::identity(2)).unwrap();
    let r = rk.rollout(0.008, &Frame::identity(2)).unwrap();
    let dev = (0..e.len()).map(|k| dist(e.point(k), r.point(k))).fold(0.0, f64::max);
    assert!(dev < 10.0, "euler at α·dt/τ = 2 deviates {dev} mm from RK4");
    assert!(e.y_mm.iter().all(|v| v.abs() < 200.0));

    dmp.set_duration_s(1.0).unwrap();
    rk.set_duration_s(1.0).unwrap();
    let err_at = |dt: f64| {
        let e = dmp.rollout(dt, &Frame::identity(2)).unwrap();
        let r = rk.rollout(dt, &Frame::identity(2)).unwrap();
        (0..e.len()).map(|k| dist(e.point(k), r.point(k))).fold(0.0, f64::max)
    };
    let (e1, e2) = (err_at(0.004), err_at(0.002));
    eprintln!("Euler vs RK4: dt 4 ms {e1:.4} mm, 2 ms {e2:.4} mm");
    assert!((1.7..2.3).contains(&(e1 / e2)), "ratio {}", e1 / e2);
}

// 10
#[test]
fn board_moving_mid_stroke_keeps_the_command_continuous() {
    let dmp = Dmp::fit(&demo2(), &cfg()).unwrap();
    let pose = |t: f64| {
        let u = ((t - 0.4) / 0.2).clamp(0.0, 1.0);
        let s = u * u * (3.0 - 2.0 * u);
        Frame::from_angle_2d(20f64.to_radians() * s, [8.0 * s, -5.0 * s], 1.0).unwrap()
    };
    let board = dmp.rollout(dt(), &Frame::identity(2)).unwrap();
    // World-frame online update (paper style): the frame changes under the running state.
    let mut s = dmp.initial_state_in(&pose(0.0)).unwrap();
    let (mut prev, mut max_jump, mut dev) = (s.position().to_vec(), 0.0f64, 0.0f64);
    let (mut prev_v, mut max_dv) = (s.velocity(), 0.0f64);
    for k in 1..board.len() {
        let t = k as f64 * dt();
        let f = pose(t);
        dmp.step(&mut s, dt(), &f, None).unwrap();
        max_jump = max_jump.max(dist(s.position(), &prev));
        prev = s.position().to_vec();
        max_dv = max_dv.max(dist(&s.velocity(), &prev_v));
        prev_v = s.velocity();
        // Deviation of the written stroke in board coordinates.
        let r = f.rotation();
        let tr = f.translation();
        let p = s.position();
        let q = [p[0] - tr[0], p[1] - tr[1]];
        let in_board = [r[(0, 0)] * q[0] + r[(1, 0)] * q[1], r[(0, 1)] * q[0] + r[(1, 1)] * q[1]];
        dev = dev.max(dist(&in_board, board.point(k)));
    }
    eprintln!(
        "world-frame online update: max deviation {dev:.2} mm in board coordinates, max step {max_jump:.3} mm"
    );
    assert!(max_jump < 0.6, "position jumps {max_jump} mm in one 2 ms step");
    // No velocity jump: the largest change per step stays close to that of the static board.
    let mut st = dmp.initial_state();
    let (mut pv, mut static_dv) = (st.velocity(), 0.0f64);
    for _ in 1..board.len() {
        dmp.step(&mut st, dt(), &Frame::identity(2), None).unwrap();
        static_dv = static_dv.max(dist(&st.velocity(), &pv));
        pv = st.velocity();
    }
    eprintln!("max Δv per step: {max_dv:.2} mm/s moving, {static_dv:.2} mm/s static");
    assert!(max_dv < 1.5 * static_dv, "velocity jumps {max_dv} mm/s in one step (static {static_dv})");
    assert!(dev > 1.0 && dev < 20.0, "deviation {dev}");

    // Board-frame DMP mapped through the current pose: zero deviation in board coordinates.
    for k in 0..board.len() {
        let f = pose(k as f64 * dt());
        let world = f.apply(board.point(k));
        let r = f.rotation();
        let q = [world[0] - f.translation()[0], world[1] - f.translation()[1]];
        let back = [r[(0, 0)] * q[0] + r[(1, 0)] * q[1], r[(0, 1)] * q[0] + r[(1, 1)] * q[1]];
        assert!(dist(&back, board.point(k)) < 1e-12);
    }
    // A pose step moves the world command by exactly ΔT·y_board.
    let (a, b) = (pose(0.0), pose(1.0));
    let y = board.point(250);
    let jump: Vec<f64> = b.apply(y).iter().zip(a.apply(y)).map(|(p, q)| p - q).collect();
    let dl = b.linear() - a.linear();
    let want = &dl * DVector::from_row_slice(y) + DVector::from_row_slice(b.translation());
    assert!((want - DVector::from_row_slice(&jump)).norm() < 1e-12);
}

// 11
#[test]
fn phase_stopping_freezes_a_blocked_stroke_and_resumes_it() {
    let run = |gain: f64| {
        let dmp = Dmp::fit(&demo2(), &DmpConfig { phase_stop_gain: gain, ..cfg() }).unwrap();
        let f = Frame::identity(2);
        let mut s = dmp.initial_state();
        let (mut x_prev, mut blocked_at, mut jump) = (1.0, None::<Vec<f64>>, 0.0);
        let (mut x_block_start, mut x_block_end) = (0.0, 0.0);
        let dt = 0.002;
        for k in 0..2000 {
            let t = k as f64 * dt;
            let measured = if (0.3..0.6).contains(&t) {
                if blocked_at.is_none() {
                    blocked_at = Some(s.position().to_vec());
                    x_block_start = s.phase();
                }
                blocked_at.clone().unwrap()
            } else {
                if let Some(b) = blocked_at.take() {
                    jump = dist(s.position(), &b);
                    x_block_end = s.phase();
                }
                s.position().to_vec()
            };
            dmp.step(&mut s, dt, &f, Some(&measured)).unwrap();
            assert!(s.phase() <= x_prev);
            x_prev = s.phase();
        }
        let end = dist(s.position(), dmp.goal_mm());
        (jump, x_block_start, x_block_end, end, dmp.is_done(&s))
    };
    let (jump0, ..) = run(0.0);
    let (jump, xs, xe, end, done) = run(100.0);
    eprintln!(
        "jump at release: {jump0:.2} mm without coupling, {jump:.2} mm with α_px = 100; phase {xs:.4} → {xe:.4}"
    );
    assert!(jump0 > 20.0, "{jump0}");
    assert!(jump < 2.0, "{jump}");
    assert!(xe / xs > 0.9, "phase did not freeze: {xs} → {xe}");
    assert!(done && end < 0.05, "stroke did not resume to the goal: {end} mm");
}

// 12
#[test]
fn fit_is_deterministic_frame_free_and_round_trips_bit_exact() {
    let demo = demo2();
    let a = Dmp::fit(&demo, &cfg()).unwrap();
    let b = Dmp::fit(&demo, &cfg()).unwrap();
    assert_eq!(a, b);
    // Weights are learned in the demo frame: translating the demo leaves them unchanged.
    let mut moved = demo.clone();
    moved.y_mm.iter_mut().for_each(|p| {
        p[0] += 100.0;
        p[1] -= 40.0;
    });
    let c = Dmp::fit(&moved, &cfg()).unwrap();
    let wmax = a.weights.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let wdiff = a.weights.iter().zip(&c.weights).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(wdiff < 1e-9 * wmax, "{wdiff} of {wmax}");

    let profile = Profile::sim();
    let strokes = vec![
        vec![[10.0, 10.0], [40.0, 12.0], [70.0, 10.0]],
        vec![[40.0, 0.0], [41.0, 30.0], [39.0, 80.0], [30.0, 70.0]],
        vec![[60.0, 60.0]],
    ];
    let widths = vec![vec![4.0, 5.0, 4.0], vec![], vec![]];
    let mut skill = Skill::from_strokes_px(&strokes, &widths, [0.0, 0.0, 80.0, 80.0], &profile).unwrap();
    skill.character = Some("十".into());
    assert_eq!(skill.strokes.len(), 3);
    assert_eq!(skill.transitions.len(), 2);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("skill.yaml");
    skill.save_yaml(&path).unwrap();
    let back = Skill::load_yaml(&path).unwrap();
    assert_eq!(back, skill);
    for (x, y) in back.strokes.iter().zip(&skill.strokes) {
        for (p, q) in x.dmp.weights.iter().zip(&y.dmp.weights) {
            assert_eq!(p.to_bits(), q.to_bits());
        }
    }
    std::fs::write(&path, "strokes: [1, 2").unwrap();
    assert!(Skill::load_yaml(&path).is_err());
}

// 13
#[test]
fn performance_smoke_in_release_builds() {
    if cfg!(debug_assertions) {
        return; // figures come from `scribe bench dmp`; this only guards release builds
    }
    let dmp = Dmp::fit(&demo2(), &cfg()).unwrap();
    let f = Frame::identity(2);
    let mut s = dmp.initial_state();
    let n = 200_000;
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        dmp.step(&mut s, dt(), &f, None).unwrap();
    }
    let rate = n as f64 / t0.elapsed().as_secs_f64();
    assert!(rate > 1e5, "{rate} steps/s");
}

#[test]
fn demo_from_path_has_the_writing_speed_and_rests_at_the_ends() {
    let c = cfg();
    let path: Vec<[f64; 2]> = (0..=40).map(|i| [i as f64, 0.5 * (i % 2) as f64]).collect();
    let demo = Demo::from_path_mm(&path, None, &c).unwrap();
    let len: f64 = demo.y_mm.windows(2).map(|w| dist(&w[0], &w[1])).sum();
    assert!((demo.duration_s() - len / c.writing_speed_mm_s).abs() < 0.1 * demo.duration_s());
    assert_eq!(demo.yd[0], vec![0.0, 0.0]);
    assert!(dist(&demo.y_mm[0], &[0.0, 0.0]) < 1e-12);
    assert!(dist(demo.y_mm.last().unwrap(), &[40.0, 0.0]) < 1e-9);
    let widths: Vec<f64> = (0..=40).map(|i| if i < 20 { 1.0 } else { 3.0 }).collect();
    let w =
        Demo::from_path_mm(&path, Some(&widths), &DmpConfig { timing: scribe::profile::Timing::Width, ..c })
            .unwrap();
    // Fast on the thin half, slow on the wide one: at half time the pen is well past x = 20
    // (uniform pace: at 20).
    let half = w.y_mm[w.len() / 2][0];
    let uniform = demo.y_mm[demo.len() / 2][0];
    assert!((uniform - 20.0).abs() < 0.5 && half > 25.0, "{uniform} {half}");
    let r = tune::refit(&demo, &cfg()).unwrap();
    assert!(r.rmse_mm < 0.1, "{}", r.rmse_mm);
}

fn scribe() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_scribe"))
}

#[test]
fn cli_fit_prints_errors_and_writes_a_loadable_skill() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("strokes.json");
    std::fs::write(
        &input,
        r#"{"image":{"width":100,"height":100},"character":"二","strokes":[
            {"points":[[20,30],[50,31],[80,30]],"width":[6,7,6]},
            {"points":[[10,70],[50,72],[90,70]]}],"extra":1}"#,
    )
    .unwrap();
    let out_path = dir.path().join("skill.yaml");
    let out = scribe().arg("fit").arg(&input).arg("-o").arg(&out_path).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("RMSE mm") && text.contains("wrote"), "{text}");
    let skill = Skill::load_yaml(&out_path).unwrap();
    assert_eq!(skill.strokes.len(), 2);
    assert_eq!(skill.character.as_deref(), Some("二"));
    // The glyph fills the writing box inside the margin (sim: 80 mm box, 5 mm margin).
    let xs: Vec<f64> = skill.strokes.iter().flat_map(|s| s.demo_path_mm.iter().map(|p| p[0])).collect();
    let (lo, hi) = xs.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!((lo - 5.0).abs() < 1e-6 && (hi - 75.0).abs() < 1e-6, "{lo} {hi}");

    // An image goes through stroke extraction: one thick horizontal bar → one stroke.
    let png = dir.path().join("glyph.png");
    let mut img = image::GrayImage::from_pixel(160, 160, image::Luma([255]));
    for y in 72..88 {
        for x in 20..140 {
            img.put_pixel(x, y, image::Luma([0]));
        }
    }
    img.save(&png).unwrap();
    let out = scribe().arg("fit").arg(&png).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("1 strokes"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let bad = dir.path().join("bad.png");
    std::fs::write(&bad, b"not really").unwrap();
    let out = scribe().arg("fit").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = scribe().arg("fit").arg(&input).arg("--edits").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));

    std::fs::write(&input, r#"{"image":{"width":100,"height":100},"strokes":[{"points":[[1,2],"x"]}]}"#)
        .unwrap();
    let out = scribe().arg("fit").arg(&input).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("strokes[0].points"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn cli_bench_dmp_runs_on_the_demo_without_peers() {
    let csv = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/demo_stroke.csv");
    let out = scribe()
        .args(["bench", "dmp", "--csv", csv, "--repeats", "1", "--no-peers", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rmse = v["scribe"][0]["rmse_mm"].as_f64().unwrap();
    assert!(rmse < 0.05, "{rmse}");
    let missing = scribe().args(["bench", "dmp", "--csv", "/nonexistent.csv"]).output().unwrap();
    assert_eq!(missing.status.code(), Some(2));
}
