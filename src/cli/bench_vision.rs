//! `scribe bench vision`: board pose accuracy and detection time on rendered camera images.
//!
//! Seeded random board poses (board 0.5–0.8 m from the camera, tilted up to 35°, any in-plane
//! angle, fully in view) are rendered with the profile's board, markers and intrinsics, with
//! random lighting, blur and noise; each image goes through the real [`BoardDetector`] (ArUco
//! detection + IPPE + LM refinement). Rendering is not timed; detection + pose is, on one
//! OpenCV thread.

use std::time::Instant;

use clap::Args;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::board::camera::{BoardDetector, Detection, NotTracked};
use crate::board::render::{BoardTexture, RenderEffects, gray_to_mat, render};
use crate::command::{CommandError, CommandResult};

use super::Context;
use super::bench::thread_cpu_s;

/// Arguments of `scribe bench vision`.
#[derive(Debug, Args)]
pub struct BenchVisionArgs {
    /// Number of rendered frames.
    #[arg(long, default_value_t = 300)]
    pub frames: usize,
    /// Seed of the poses, lighting and noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Render clean images (no blur, noise or lighting change).
    #[arg(long)]
    pub clean: bool,
    /// Nearest board distance, mm.
    #[arg(long, default_value_t = 500.0)]
    pub min_distance_mm: f64,
    /// Farthest board distance, mm.
    #[arg(long, default_value_t = 800.0)]
    pub max_distance_mm: f64,
    /// Largest board tilt away from head-on, degrees.
    #[arg(long, default_value_t = 35.0)]
    pub max_tilt_deg: f64,
}

/// Target: median translation error, mm.
const TARGET_TRANSLATION_MM: f64 = 1.0;
/// Target: median rotation error, degrees.
const TARGET_ROTATION_DEG: f64 = 0.3;
/// Target: detection + pose time per frame, ms.
const TARGET_TIME_MS: f64 = 5.0;

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// A random board pose in view of the camera (`camera_from_board`, mm).
fn random_pose(
    rng: &mut fastrand::Rng,
    ctx: &Context,
    args: &BenchVisionArgs,
    corners: &[Point3<f64>],
) -> Option<Isometry3<f64>> {
    let cam = &ctx.profile.camera;
    let k = &cam.intrinsics;
    let [bx, by] = ctx.profile.board.writing_box_origin_mm;
    let [bw, bh] = ctx.profile.board.writing_box_size_mm;
    let centre_board = Vector3::new(bx + bw / 2.0, by + bh / 2.0, 0.0);
    for _ in 0..1000 {
        let z = args.min_distance_mm + (args.max_distance_mm - args.min_distance_mm) * rng.f64();
        let u = rng.f64() * cam.width_px as f64;
        let v = rng.f64() * cam.height_px as f64;
        let centre_cam = Vector3::new((u - k.cx_px) / k.fx_px * z, (v - k.cy_px) / k.fy_px * z, z);
        let tilt_axis = rng.f64() * std::f64::consts::TAU;
        let tilt = rng.f64() * args.max_tilt_deg.to_radians();
        let spin = rng.f64() * std::f64::consts::TAU;
        let rot =
            UnitQuaternion::from_scaled_axis(Vector3::new(tilt_axis.cos(), tilt_axis.sin(), 0.0) * tilt)
                * UnitQuaternion::from_scaled_axis(Vector3::z() * spin);
        let t = centre_cam - rot * centre_board;
        let pose = Isometry3::from_parts(Translation3::from(t), rot);
        let margin = 4.0;
        let inside = corners.iter().all(|p| {
            let q = pose * p;
            let x = k.fx_px * q.x / q.z + k.cx_px;
            let y = k.fy_px * q.y / q.z + k.cy_px;
            q.z > 0.0
                && x > margin
                && y > margin
                && x < cam.width_px as f64 - margin
                && y < cam.height_px as f64 - margin
        });
        if inside {
            return Some(pose);
        }
    }
    None
}

/// Runs the benchmark and prints its figures.
pub fn run(args: &BenchVisionArgs, ctx: &Context) -> CommandResult {
    if args.frames == 0 || !(args.min_distance_mm > 0.0 && args.max_distance_mm >= args.min_distance_mm) {
        return Err(CommandError::input("need --frames > 0 and 0 < --min-distance-mm <= --max-distance-mm"));
    }
    let p = &ctx.profile;
    opencv::core::set_num_threads(1).map_err(CommandError::runtime)?;
    let texture = BoardTexture::new(&p.board, 4.0).map_err(CommandError::input)?;
    let detector =
        BoardDetector::new(&p.board, &p.camera.intrinsics, &p.tracking).map_err(CommandError::input)?;
    let h = p.board.marker_size_mm / 2.0;
    let corners: Vec<Point3<f64>> = p
        .board
        .markers
        .iter()
        .flat_map(|m| {
            let [x, y] = m.center_mm;
            [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(dx, dy)| Point3::new(x + dx, y + dy, 0.0))
        })
        .collect();
    let mut rng = fastrand::Rng::with_seed(args.seed);
    let (mut t_err, mut r_err, mut times, mut cpu) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut render_ms = Vec::new();
    let mut lost: std::collections::BTreeMap<String, usize> = Default::default();
    for _ in 0..args.frames {
        let Some(pose) = random_pose(&mut rng, ctx, args, &corners) else {
            return Err(CommandError::input("the board does not fit in the image at these distances"));
        };
        let effects = if args.clean { RenderEffects::clean() } else { RenderEffects::random(&mut rng) };
        let render_start = Instant::now();
        let img = render(
            &texture,
            &p.camera.intrinsics,
            p.camera.width_px,
            p.camera.height_px,
            &pose,
            &effects,
            &mut rng,
        )
        .and_then(|i| gray_to_mat(&i))
        .map_err(CommandError::runtime)?;
        render_ms.push(render_start.elapsed().as_secs_f64() * 1e3);
        let start = Instant::now();
        let cpu_start = thread_cpu_s();
        let det = detector.detect(&img).map_err(CommandError::runtime)?;
        cpu.push((thread_cpu_s() - cpu_start) * 1e3);
        times.push(start.elapsed().as_secs_f64() * 1e3);
        match det {
            Detection::Tracked(obs) => {
                t_err.push((obs.camera_from_board.translation.vector - pose.translation.vector).norm());
                r_err.push(obs.camera_from_board.rotation.angle_to(&pose.rotation).to_degrees());
            }
            Detection::NotTracked(why) => {
                let key = match why {
                    NotTracked::NoMarkers => "no markers",
                    NotTracked::TooFewMarkers { .. } => "too few markers",
                    NotTracked::HighReprojection { .. } => "high reprojection error",
                    NotTracked::Ambiguous { .. } => "flip ambiguity",
                    NotTracked::NoSolution => "no solution",
                };
                *lost.entry(key.to_string()).or_default() += 1;
            }
        }
    }
    for v in [&mut t_err, &mut r_err, &mut times, &mut cpu, &mut render_ms] {
        v.sort_by(f64::total_cmp);
    }
    let build =
        if cfg!(debug_assertions) { "debug build: timings are not representative" } else { "release build" };
    println!(
        "bench vision: {} frames {}x{} px, board {:.0}-{:.0} mm away, tilt <= {:.0} deg, {} x {:.0} mm markers, {}, seed {}, 1 OpenCV thread, {build}",
        args.frames,
        p.camera.width_px,
        p.camera.height_px,
        args.min_distance_mm,
        args.max_distance_mm,
        args.max_tilt_deg,
        p.board.markers.len(),
        p.board.marker_size_mm,
        if args.clean { "clean images" } else { "random blur/noise/lighting" },
        args.seed
    );
    println!("tracked: {} / {}", t_err.len(), args.frames);
    for (why, n) in &lost {
        println!("  not tracked ({why}): {n}");
    }
    let verdict = |v: f64, target: f64| if v <= target { "met" } else { "MISSED" };
    let tm = percentile(&t_err, 0.5);
    let rm = percentile(&r_err, 0.5);
    let dm = percentile(&cpu, 0.5);
    println!(
        "translation error (board origin): median {tm:.3} mm, p95 {:.3} mm, max {:.3} mm  [target median <= {TARGET_TRANSLATION_MM} mm: {}]",
        percentile(&t_err, 0.95),
        percentile(&t_err, 1.0),
        verdict(tm, TARGET_TRANSLATION_MM)
    );
    println!(
        "rotation error: median {rm:.3} deg, p95 {:.3} deg, max {:.3} deg  [target median <= {TARGET_ROTATION_DEG} deg: {}]",
        percentile(&r_err, 0.95),
        percentile(&r_err, 1.0),
        verdict(rm, TARGET_ROTATION_DEG)
    );
    let mean = cpu.iter().sum::<f64>() / cpu.len().max(1) as f64;
    println!(
        "detection + pose, thread CPU time: median {dm:.2} ms, p95 {:.2} ms, mean {mean:.2} ms per frame  [target <= {TARGET_TIME_MS} ms: {}]",
        percentile(&cpu, 0.95),
        verdict(dm, TARGET_TIME_MS)
    );
    println!(
        "detection + pose, wall clock: median {:.2} ms, p95 {:.2} ms (includes waiting for the CPU on a loaded machine)",
        percentile(&times, 0.5),
        percentile(&times, 0.95)
    );
    println!(
        "rendering (not part of the target; the cost of `camera: rendered`): median {:.2} ms per frame, wall clock",
        percentile(&render_ms, 0.5)
    );
    Ok(())
}
