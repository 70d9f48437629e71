//! Camera tracking on rendered images (feature `opencv`): pose recovery, occlusion, not-tracked
//! frames, capture + rectification + stroke extraction, calibration, missing devices.
#![cfg(feature = "opencv")]

use std::process::Command;

use image::{GrayImage, Luma};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use scribe::board::calibrate::{
    CalibrationError, CalibrationLimits, CharucoSpec, HandEyeSample, TouchPoint, calibrate_hand_eye,
    calibrate_intrinsics, calibrate_touch_off,
};
use scribe::board::camera::{
    BoardDetector, Detection, FrameEvent, NotTracked, OpencvCamera, RenderedCamera, VisionError,
};
use scribe::board::render::{BoardTexture, RenderEffects, gray_to_mat, render};
use scribe::profile::{CameraConfig, Profile};

fn pose(t: [f64; 3], axis_angle_deg: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_scaled_axis(Vector3::from(axis_angle_deg.map(f64::to_radians))),
    )
}

fn detect(p: &Profile, tex: &BoardTexture, camera_from_board: &Isometry3<f64>, seed: u64) -> Detection {
    let mut rng = fastrand::Rng::with_seed(seed);
    let effects = RenderEffects::random(&mut rng);
    let img = render(tex, &p.camera.intrinsics, 640, 480, camera_from_board, &effects, &mut rng).unwrap();
    let det = BoardDetector::new(&p.board, &p.camera.intrinsics, &p.tracking).unwrap();
    det.detect(&gray_to_mat(&img).unwrap()).unwrap()
}

fn errors(obs_pose: &Isometry3<f64>, truth: &Isometry3<f64>) -> (f64, f64) {
    (
        (obs_pose.translation.vector - truth.translation.vector).norm(),
        obs_pose.rotation.angle_to(&truth.rotation).to_degrees(),
    )
}

#[test]
fn pose_is_recovered_at_several_poses() {
    let p = Profile::sim();
    let tex = BoardTexture::new(&p.board, 4.0).unwrap();
    let poses = [
        pose([-40.0, -40.0, 650.0], [0.0, 0.0, 0.0]),
        pose([-60.0, -20.0, 520.0], [15.0, -10.0, 30.0]),
        pose([-20.0, -60.0, 780.0], [-20.0, 10.0, -60.0]),
        pose([-90.0, -30.0, 600.0], [0.0, 30.0, 120.0]),
        pose([10.0, -80.0, 700.0], [25.0, 0.0, 200.0]),
    ];
    for (i, truth) in poses.iter().enumerate() {
        let det = detect(&p, &tex, truth, i as u64);
        let Detection::Tracked(obs) = det.clone() else { panic!("pose {i} not tracked: {det:?}") };
        let (dt, dr) = errors(&obs.camera_from_board, truth);
        assert_eq!(obs.markers, vec![0, 1, 2, 3], "pose {i}");
        assert!(dt < 2.0 && dr < 0.6, "pose {i}: {dt:.3} mm, {dr:.3} deg");
        assert!(obs.reprojection_px < 0.5, "pose {i}: {}", obs.reprojection_px);
    }
}

#[test]
fn partial_occlusion_keeps_tracking_with_the_visible_markers() {
    let p = Profile::sim();
    let truth = pose([-50.0, -40.0, 600.0], [10.0, -15.0, 20.0]);
    // A hand over marker 0 (centre -25, -25 mm): the other three give a full-accuracy pose.
    let mut tex = BoardTexture::new(&p.board, 4.0).unwrap();
    tex.occlude_mm([-45.0, -45.0], [-5.0, -5.0], 120);
    let det = detect(&p, &tex, &truth, 7);
    let Detection::Tracked(obs) = det.clone() else { panic!("not tracked with three markers: {det:?}") };
    assert_eq!(obs.markers, vec![1, 2, 3]);
    let (dt, dr) = errors(&obs.camera_from_board, &truth);
    assert!(dt < 2.0 && dr < 0.6, "three markers: {dt:.3} mm {dr:.3} deg");
    // And over the whole top row (ids 0 and 1): two markers on one line still give a pose, less
    // well determined about that line.
    tex.occlude_mm([-50.0, -50.0], [130.0, -5.0], 120);
    let det = detect(&p, &tex, &truth, 7);
    let Detection::Tracked(obs) = det.clone() else { panic!("not tracked with two markers: {det:?}") };
    assert_eq!(obs.markers, vec![2, 3]);
    let (dt, dr) = errors(&obs.camera_from_board, &truth);
    assert!(dt < 5.0 && dr < 2.0, "two markers: {dt:.3} mm {dr:.3} deg");
    // Three markers hidden: fewer than tracking.min_markers (2).
    tex.occlude_mm([-50.0, 70.0], [40.0, 140.0], 120);
    assert_eq!(
        detect(&p, &tex, &truth, 7),
        Detection::NotTracked(NotTracked::TooFewMarkers { found: 1, needed: 2 })
    );
}

#[test]
fn no_markers_is_not_tracked_and_never_delivers_a_stale_pose() {
    let p = Profile::sim();
    let truth = pose([-40.0, -40.0, 650.0], [0.0, 0.0, 0.0]);
    let mut tex = BoardTexture::new(&p.board, 4.0).unwrap();
    tex.occlude_mm([-100.0, -100.0], [200.0, 200.0], 200);
    assert_eq!(detect(&p, &tex, &truth, 1), Detection::NotTracked(NotTracked::NoMarkers));

    // The rendered camera, fed the simulated board: no measurement is stamped inside the
    // occlusion, and the others are fresh (stamp = capture time) and accurate.
    let mut cam = RenderedCamera::new(&p.camera, &p.board, &p.tracking, 3).unwrap();
    cam.add_occlusion(0.3, 0.6);
    let base_from_board = p.board.base_from_board.isometry();
    let mut got = Vec::new();
    let mut captured = Vec::new();
    for i in 0..1000 {
        let t = i as f64 * 0.001;
        if t >= cam.next_frame_s() {
            cam.capture(t, &base_from_board);
            captured.push(t);
        }
        got.extend(cam.deliver(t).into_iter().map(|m| (t, m)));
    }
    let stats = cam.stats();
    assert_eq!(stats.frames as usize, captured.len());
    assert!(stats.not_tracked >= 8, "{stats:?}");
    assert!(got.len() >= 15, "{}", got.len());
    for (t, m) in &got {
        assert!(!(0.3..0.6).contains(&m.stamp_s), "pose stamped {} inside the occlusion", m.stamp_s);
        assert!(captured.contains(&m.stamp_s));
        assert!((t - m.stamp_s - p.camera.latency_ms / 1000.0).abs() < 0.0011);
        let (dt, dr) = errors(&m.base_from_board, &base_from_board);
        assert!(dt < 2.0 && dr < 0.6, "{dt} {dr}");
    }
}

/// "工": two horizontals joined by a vertical, dark on white, `size`×`size` px.
fn glyph(size: u32) -> GrayImage {
    let mut g = GrayImage::from_pixel(size, size, Luma([255]));
    let s = size as f64 / 320.0;
    let mut rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
        for y in (y0 * s) as u32..(y1 * s) as u32 {
            for x in (x0 * s) as u32..(x1 * s) as u32 {
                g.put_pixel(x, y, Luma([20]));
            }
        }
    };
    rect(80.0, 70.0, 240.0, 90.0);
    rect(150.0, 90.0, 170.0, 250.0);
    rect(50.0, 250.0, 270.0, 272.0);
    g
}

#[test]
fn captured_writing_box_gives_the_drawn_strokes() {
    let p = Profile::sim();
    let drawn = glyph(320);
    let mut tex = BoardTexture::new(&p.board, 8.0).unwrap();
    tex.draw_glyph(&p.board, &drawn);
    let truth = pose([-60.0, -50.0, 560.0], [12.0, -8.0, 10.0]);
    let mut rng = fastrand::Rng::with_seed(5);
    let effects = RenderEffects { blur_sigma_px: 0.5, noise_sigma: 2.0, ..RenderEffects::clean() };
    let frame = render(&tex, &p.camera.intrinsics, 640, 480, &truth, &effects, &mut rng).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let frame_path = dir.path().join("frame.png");
    frame.save(&frame_path).unwrap();

    // Through the CLI, as an operator would.
    let out_path = dir.path().join("glyph.png");
    let out = Command::new(env!("CARGO_BIN_EXE_scribe"))
        .args(["capture", "--image"])
        .arg(&frame_path)
        .arg("-o")
        .arg(&out_path)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let captured = image::open(&out_path).unwrap();
    assert_eq!((captured.width(), captured.height()), (320, 320));

    let cfg = p.extraction.clone();
    let want = scribe::strokes::extract_image(&image::DynamicImage::ImageLuma8(drawn), &cfg).unwrap();
    let got = scribe::strokes::extract_image(&captured, &cfg).unwrap();
    assert_eq!(want.strokes.len(), 3);
    assert_eq!(got.strokes.len(), want.strokes.len());
    for (i, (a, b)) in want.strokes.iter().zip(&got.strokes).enumerate() {
        let ends = |s: &scribe::strokes::Stroke| (s.points_px[0], s.points_px[s.points_px.len() - 1]);
        let ((a0, a1), (b0, b1)) = (ends(a), ends(b));
        let d = scribe::strokes::dist(a0, b0).max(scribe::strokes::dist(a1, b1));
        // 8 px = 2 mm on the board at 4 px/mm.
        assert!(d < 8.0, "stroke {i}: ends {a0:?}->{a1:?} drawn, {b0:?}->{b1:?} captured");
    }
}

#[test]
fn opencv_camera_reads_a_video_and_reports_poses() {
    let p = Profile::sim();
    let tex = BoardTexture::new(&p.board, 4.0).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let camera_from_board =
        p.camera.base_from_camera.isometry().inverse() * p.board.base_from_board.isometry();
    let mut rng = fastrand::Rng::with_seed(2);
    for i in 0..6 {
        let img = render(
            &tex,
            &p.camera.intrinsics,
            640,
            480,
            &camera_from_board,
            &RenderEffects::clean(),
            &mut rng,
        )
        .unwrap();
        img.save(dir.path().join(format!("f{i:03}.png"))).unwrap();
    }
    let cfg = CameraConfig { device: dir.path().join("f%03d.png").display().to_string(), ..p.camera.clone() };
    let epoch = std::time::Instant::now();
    let mut cam = OpencvCamera::start(&cfg, &p.board, &p.tracking, epoch).unwrap();
    let mut poses = Vec::new();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    while !cam.ended() && std::time::Instant::now() < deadline {
        for e in cam.events() {
            if let FrameEvent::Pose(m, _) = e {
                poses.push(m);
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(cam.ended());
    assert_eq!(poses.len(), 6, "{:?}", cam.stats());
    let truth = p.board.base_from_board.isometry();
    let mut last = 0.0;
    for m in &poses {
        assert!(m.stamp_s > last && m.stamp_s < 20.0);
        last = m.stamp_s;
        let (dt, dr) = errors(&m.base_from_board, &truth);
        assert!(dt < 2.0 && dr < 0.6, "{dt} {dr}");
    }
}

#[test]
fn missing_camera_device_is_a_clear_error() {
    let p = Profile::sim();
    let cfg = CameraConfig { device: "/nonexistent/camera.avi".into(), ..p.camera.clone() };
    let e = OpencvCamera::start(&cfg, &p.board, &p.tracking, std::time::Instant::now()).unwrap_err();
    assert!(matches!(e, VisionError::DeviceMissing { .. }), "{e}");
    assert!(e.to_string().contains("/nonexistent/camera.avi"), "{e}");
    let cfg = CameraConfig { device: "63".into(), ..p.camera.clone() };
    let e = OpencvCamera::start(&cfg, &p.board, &p.tracking, std::time::Instant::now()).unwrap_err();
    assert!(matches!(e, VisionError::DeviceMissing { .. }), "{e}");

    // The CLI: exit 1 and the message.
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("p.yaml");
    std::fs::write(&profile, "camera:\n  device: /nonexistent/camera.avi\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_scribe"))
        .arg("--profile")
        .arg(&profile)
        .args(["capture", "-o"])
        .arg(dir.path().join("g.png"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot be opened") && err.contains("/nonexistent/camera.avi"), "{err}");
}

fn gaussian(rng: &mut fastrand::Rng) -> f64 {
    let u1 = rng.f64().max(1e-300);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * rng.f64()).cos()
}

fn noisy(p: &Isometry3<f64>, rng: &mut fastrand::Rng, mm: f64, deg: f64) -> Isometry3<f64> {
    let dt = Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * mm;
    let dr = Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * deg.to_radians();
    Isometry3::from_parts(
        Translation3::from(p.translation.vector + dt),
        UnitQuaternion::from_scaled_axis(dr) * p.rotation,
    )
}

/// Hand-eye samples of a known set-up: the camera looking down from above the table, a marker
/// 40 mm in front of the flange; the flange moved and turned about all axes.
fn hand_eye_samples(n: usize, seed: u64) -> (Isometry3<f64>, Vec<HandEyeSample>) {
    let base_from_camera =
        Profile::sim().camera.base_from_camera.isometry() * pose([3.0, -4.0, 2.0], [1.0, -2.0, 3.0]);
    let flange_from_marker = pose([5.0, -3.0, 40.0], [0.0, 180.0, 0.0]);
    let mut rng = fastrand::Rng::with_seed(seed);
    let samples = (0..n)
        .map(|i| {
            let a = i as f64;
            let base_from_flange = Isometry3::from_parts(
                Translation3::new(
                    -80.0 + 20.0 * (a * 1.3).sin(),
                    -480.0 + 30.0 * a.cos(),
                    250.0 + 15.0 * a.sin(),
                ),
                UnitQuaternion::from_euler_angles(
                    std::f64::consts::PI + 0.3 * (a * 0.7).sin(),
                    0.3 * (a * 1.1).cos(),
                    0.5 * (a * 0.9).sin(),
                ),
            );
            let camera_from_marker = base_from_camera.inverse() * base_from_flange * flange_from_marker;
            HandEyeSample {
                base_from_flange,
                camera_from_marker: noisy(&camera_from_marker, &mut rng, 0.2, 0.05),
            }
        })
        .collect();
    (base_from_camera, samples)
}

#[test]
fn hand_eye_recovers_a_known_base_from_camera() {
    let (truth, samples) = hand_eye_samples(12, 4);
    let cal = calibrate_hand_eye(&samples, &CalibrationLimits::default()).unwrap();
    let (dt, dr) = errors(&cal.base_from_camera, &truth);
    assert!(dt < 1.5 && dr < 0.2, "{dt:.3} mm {dr:.3} deg");
    assert!(cal.residuals.rms_mm < 1.0, "{:?}", cal.residuals);
}

#[test]
fn bad_calibrations_are_refused() {
    let (_, mut samples) = hand_eye_samples(12, 4);
    samples[3].camera_from_marker = pose([15.0, 0.0, 0.0], [0.0, 0.0, 4.0]) * samples[3].camera_from_marker;
    let e = calibrate_hand_eye(&samples, &CalibrationLimits::default()).unwrap_err();
    assert!(matches!(e, CalibrationError::Refused { .. }), "{e}");
    let e = calibrate_hand_eye(&samples[..2], &CalibrationLimits::default()).unwrap_err();
    assert!(matches!(e, CalibrationError::TooFewSamples { .. }), "{e}");
    // No rotation: the solution is free.
    let still: Vec<HandEyeSample> = samples
        .iter()
        .map(|s| HandEyeSample {
            base_from_flange: Isometry3::from_parts(
                s.base_from_flange.translation,
                samples[0].base_from_flange.rotation,
            ),
            ..*s
        })
        .collect();
    let e = calibrate_hand_eye(&still, &CalibrationLimits::default()).unwrap_err();
    assert!(matches!(e, CalibrationError::Degenerate(_)), "{e}");

    // Touch-off: an outlier point is refused; collinear points are degenerate.
    let base_from_board = Profile::sim().board.base_from_board.isometry();
    let mut pts: Vec<TouchPoint> = [[0.0, 0.0], [80.0, 0.0], [80.0, 80.0], [0.0, 80.0]]
        .iter()
        .map(|b| {
            let q = base_from_board * Point3::new(b[0], b[1], 0.0);
            TouchPoint { board_mm: *b, base_mm: [q.x, q.y, q.z] }
        })
        .collect();
    assert!(calibrate_touch_off(&pts, None, &CalibrationLimits::default()).is_ok());
    pts[2].base_mm[0] += 6.0;
    let e = calibrate_touch_off(&pts, None, &CalibrationLimits::default()).unwrap_err();
    assert!(matches!(e, CalibrationError::Refused { .. }), "{e}");
    let line: Vec<TouchPoint> = (0..4)
        .map(|i| TouchPoint { board_mm: [i as f64 * 20.0, 0.0], base_mm: [i as f64 * 20.0, 0.0, 0.0] })
        .collect();
    let e = calibrate_touch_off(&line, None, &CalibrationLimits::default()).unwrap_err();
    assert!(matches!(e, CalibrationError::Degenerate(_)), "{e}");

    // The CLI refuses and writes nothing.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("he.yaml");
    let fmt = |p: &Isometry3<f64>| {
        let (r, pi, y) = p.rotation.euler_angles();
        let t = p.translation.vector;
        format!(
            "{{position_mm: [{}, {}, {}], rpy_deg: [{}, {}, {}]}}",
            t.x,
            t.y,
            t.z,
            r.to_degrees(),
            pi.to_degrees(),
            y.to_degrees()
        )
    };
    let yaml = |s: &[HandEyeSample]| {
        let mut y = String::from("samples:\n");
        for s in s {
            y += &format!(
                "  - base_from_flange: {}\n    camera_from_marker: {}\n",
                fmt(&s.base_from_flange),
                fmt(&s.camera_from_marker)
            );
        }
        y
    };
    std::fs::write(&file, yaml(&samples)).unwrap();
    let written = dir.path().join("calibrated.yaml");
    let run = || {
        Command::new(env!("CARGO_BIN_EXE_scribe"))
            .args(["calibrate", "hand-eye"])
            .arg(&file)
            .arg("--write-profile")
            .arg(&written)
            .output()
            .unwrap()
    };
    let out = run();
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stdout));
    assert!(String::from_utf8_lossy(&out.stderr).contains("refused"));
    assert!(!written.exists());
    // The good samples are accepted and written into a loadable copy of the profile.
    let (truth, good) = hand_eye_samples(12, 4);
    std::fs::write(&file, yaml(&good)).unwrap();
    let out = run();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("base_from_camera:"));
    let saved = Profile::load(&written).unwrap();
    let (dt, dr) = errors(&saved.camera.base_from_camera.isometry(), &truth);
    assert!(dt < 1.5 && dr < 0.2, "{dt} {dr}");
}

#[test]
fn touch_off_with_a_camera_view_recovers_base_from_camera() {
    let p = Profile::sim();
    // The board tilted 20 deg towards the camera (a head-on view determines the tilt least well).
    let base_from_board = p.board.base_from_board.isometry() * pose([4.0, -3.0, 0.0], [20.0, 0.0, 5.0]);
    let base_from_camera = p.camera.base_from_camera.isometry();
    let mut rng = fastrand::Rng::with_seed(9);
    let pts: Vec<TouchPoint> = [[0.0, 0.0], [80.0, 0.0], [80.0, 80.0], [0.0, 80.0], [40.0, 40.0]]
        .iter()
        .map(|b| {
            let q = base_from_board * Point3::new(b[0], b[1], 0.0);
            let n = 0.15;
            TouchPoint {
                board_mm: *b,
                base_mm: [
                    q.x + n * gaussian(&mut rng),
                    q.y + n * gaussian(&mut rng),
                    q.z + n * gaussian(&mut rng),
                ],
            }
        })
        .collect();
    // The camera's view of the board, measured from a rendered image by the real detector.
    let camera_from_board = base_from_camera.inverse() * base_from_board;
    let tex = BoardTexture::new(&p.board, 4.0).unwrap();
    let Detection::Tracked(obs) = detect(&p, &tex, &camera_from_board, 11) else { panic!("not tracked") };
    let cal = calibrate_touch_off(&pts, Some(&obs.camera_from_board), &CalibrationLimits::default()).unwrap();
    let (dt, dr) = errors(&cal.base_from_board, &base_from_board);
    assert!(dt < 0.5 && dr < 0.3, "board {dt} {dr}");
    // The camera pose inherits the view's rotation error times the camera distance (~650 mm).
    let (dt, dr) = errors(&cal.base_from_camera.unwrap(), &base_from_camera);
    assert!(dt < 4.0 && dr < 0.4, "camera {dt} {dr}");
}

#[test]
fn intrinsics_from_rendered_charuco_views() {
    let p = Profile::sim();
    let spec = CharucoSpec::default();
    let tex = BoardTexture::from_image(spec.image(6.0).unwrap(), 6.0, [0.0, 0.0]).unwrap();
    let mut rng = fastrand::Rng::with_seed(3);
    let views = [
        pose([-105.0, -75.0, 450.0], [0.0, 0.0, 0.0]),
        pose([-130.0, -60.0, 480.0], [20.0, 0.0, 0.0]),
        pose([-80.0, -90.0, 500.0], [-20.0, 10.0, 5.0]),
        pose([-100.0, -70.0, 470.0], [0.0, 25.0, -10.0]),
        pose([-110.0, -80.0, 520.0], [5.0, -25.0, 15.0]),
        pose([-90.0, -60.0, 440.0], [15.0, 15.0, 0.0]),
    ];
    let images: Vec<_> = views
        .iter()
        .map(|v| {
            let effects = RenderEffects { blur_sigma_px: 0.4, noise_sigma: 1.0, ..RenderEffects::clean() };
            gray_to_mat(&render(&tex, &p.camera.intrinsics, 640, 480, v, &effects, &mut rng).unwrap())
                .unwrap()
        })
        .collect();
    let cal = calibrate_intrinsics(&images, &spec, 1.0).unwrap();
    let k = &cal.intrinsics;
    assert!(cal.views_used >= 5, "{}", cal.views_used);
    assert!((k.fx_px - 615.0).abs() < 12.0 && (k.fy_px - 615.0).abs() < 12.0, "{k:?}");
    assert!((k.cx_px - 320.0).abs() < 10.0 && (k.cy_px - 240.0).abs() < 10.0, "{k:?}");
    // A blank set of images cannot calibrate.
    let blank = vec![gray_to_mat(&GrayImage::from_pixel(640, 480, Luma([128]))).unwrap(); 5];
    assert!(matches!(calibrate_intrinsics(&blank, &spec, 1.0), Err(CalibrationError::TooFewSamples { .. })));
}

#[test]
fn planar_flip_ambiguity_is_rejected() {
    // One marker seen under weak perspective (a far camera, a long lens): the board tilted by
    // +25 deg and by -25 deg about its x axis project to the same image, so the two IPPE
    // solutions fit equally well and the tilt's sign is unknown.
    let mut p = Profile::sim();
    p.tracking.min_markers = 1;
    p.camera.intrinsics.fx_px = 60_000.0;
    p.camera.intrinsics.fy_px = 60_000.0;
    let det = BoardDetector::new(&p.board, &p.camera.intrinsics, &p.tracking).unwrap();
    let k = &p.camera.intrinsics;
    let camera_from_board = pose([0.0, 0.0, 60_000.0], [25.0, 0.0, 0.0]);
    let obj: Vec<[f64; 3]> =
        [[-15.0, -15.0], [15.0, -15.0], [15.0, 15.0], [-15.0, 15.0], [5.0, -9.0], [-7.0, 3.0]]
            .iter()
            .map(|q| [q[0], q[1], 0.0])
            .collect();
    let img: Vec<[f64; 2]> = obj
        .iter()
        .map(|q| {
            let c = camera_from_board * Point3::new(q[0], q[1], q[2]);
            [k.fx_px * c.x / c.z + k.cx_px, k.fy_px * c.y / c.z + k.cy_px]
        })
        .collect();
    match det.solve_points(&obj, &img, vec![0]).unwrap() {
        Detection::NotTracked(NotTracked::Ambiguous { angle_deg, .. }) => {
            assert!((angle_deg - 50.0).abs() < 5.0, "{angle_deg}")
        }
        other => panic!("expected a flip ambiguity, got {other:?}"),
    }
    // The same board seen up close (strong perspective) is not ambiguous.
    p.camera.intrinsics.fx_px = 615.0;
    p.camera.intrinsics.fy_px = 615.0;
    let det = BoardDetector::new(&p.board, &p.camera.intrinsics, &p.tracking).unwrap();
    let k = &p.camera.intrinsics;
    let near = pose([0.0, 0.0, 120.0], [25.0, 0.0, 0.0]);
    let img: Vec<[f64; 2]> = obj
        .iter()
        .map(|q| {
            let c = near * Point3::new(q[0], q[1], q[2]);
            [k.fx_px * c.x / c.z + k.cx_px, k.fy_px * c.y / c.z + k.cy_px]
        })
        .collect();
    let Detection::Tracked(obs) = det.solve_points(&obj, &img, vec![0]).unwrap() else { panic!("near view") };
    assert!(errors(&obs.camera_from_board, &near).1 < 0.01);
}

#[test]
fn calibrate_camera_and_touch_off_from_the_command_line() {
    let p = Profile::sim();
    let dir = tempfile::tempdir().unwrap();
    // ChArUco views as image files.
    let spec = CharucoSpec::default();
    let tex = BoardTexture::from_image(spec.image(6.0).unwrap(), 6.0, [0.0, 0.0]).unwrap();
    let views = dir.path().join("views");
    std::fs::create_dir(&views).unwrap();
    let mut rng = fastrand::Rng::with_seed(8);
    for (i, v) in
        [[0.0, 0.0, 0.0], [20.0, 0.0, 0.0], [-20.0, 10.0, 5.0], [0.0, 25.0, -10.0], [5.0, -25.0, 15.0]]
            .iter()
            .enumerate()
    {
        let view = pose([-105.0, -75.0, 460.0 + 10.0 * i as f64], *v);
        render(&tex, &p.camera.intrinsics, 640, 480, &view, &RenderEffects::clean(), &mut rng)
            .unwrap()
            .save(views.join(format!("v{i}.png")))
            .unwrap();
    }
    let written = dir.path().join("cam.yaml");
    let out = Command::new(env!("CARGO_BIN_EXE_scribe"))
        .args(["calibrate", "camera"])
        .arg(&views)
        .arg("--write-profile")
        .arg(&written)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let k = Profile::load(&written).unwrap().camera.intrinsics;
    assert!((k.fx_px - 615.0).abs() < 12.0 && (k.cx_px - 320.0).abs() < 10.0, "{k:?}");

    // Touch-off with a camera image of the board.
    let base_from_board = p.board.base_from_board.isometry() * pose([0.0, 0.0, 0.0], [20.0, 0.0, 0.0]);
    let frame = dir.path().join("board.png");
    let camera_from_board = p.camera.base_from_camera.isometry().inverse() * base_from_board;
    let board_tex = BoardTexture::new(&p.board, 4.0).unwrap();
    render(&board_tex, &p.camera.intrinsics, 640, 480, &camera_from_board, &RenderEffects::clean(), &mut rng)
        .unwrap()
        .save(&frame)
        .unwrap();
    let mut yaml = String::from("points:\n");
    for b in [[0.0, 0.0], [80.0, 0.0], [80.0, 80.0], [0.0, 80.0]] {
        let q = base_from_board * Point3::new(b[0], b[1], 0.0);
        yaml += &format!("  - {{board_mm: [{}, {}], base_mm: [{}, {}, {}]}}\n", b[0], b[1], q.x, q.y, q.z);
    }
    let points = dir.path().join("touch.yaml");
    std::fs::write(&points, yaml).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_scribe"))
        .args(["calibrate", "touch-off"])
        .arg(&points)
        .arg("--image")
        .arg(&frame)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("base_from_camera:") && text.contains("residuals: 0.000 mm RMS"), "{text}");
    // A points file with a typo is bad input (exit 2).
    std::fs::write(&points, "pionts: []\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_scribe"))
        .args(["calibrate", "touch-off"])
        .arg(&points)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
}
