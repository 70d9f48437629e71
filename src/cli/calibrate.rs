//! `scribe calibrate camera|hand-eye|touch-off`: camera intrinsics from ChArUco images, and the
//! camera's pose in the robot base (`camera.base_from_camera`) from hand-eye samples or a
//! touch-off. Residuals are printed; a calibration over its limits is refused (exit 1) and
//! nothing is written. The result is printed as profile keys to paste, and with
//! `--write-profile OUT` also written into a copy of the profile.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use nalgebra::Isometry3;
use serde::Deserialize;

use crate::board::calibrate::{
    CalibrationLimits, CharucoSpec, HandEyeSample, Residuals, TouchPoint, calibrate_hand_eye,
    calibrate_intrinsics, calibrate_touch_off,
};
use crate::board::camera::{BoardDetector, Detection};
use crate::board::render::gray_to_mat;
use crate::command::{CommandError, CommandResult};
use crate::profile::{PoseConfig, Profile};

use super::Context;

/// Calibration subcommands.
#[derive(Debug, Subcommand)]
pub enum CalibrateCommand {
    /// Camera intrinsics from images of a ChArUco board.
    Camera(CameraArgs),
    /// `base_from_camera` from a tool marker seen at N arm poses (YAML file of samples).
    HandEye(HandEyeArgs),
    /// `base_from_camera` from the pen tip touched to 3+ known board points and one camera view
    /// of the board (YAML file of points).
    TouchOff(TouchOffArgs),
}

/// Where to write the result and the refusal limits shared by the subcommands.
#[derive(Debug, Args)]
pub struct OutputArgs {
    /// Write a copy of the profile with the calibrated keys replaced to this file.
    #[arg(long, value_name = "FILE")]
    pub write_profile: Option<PathBuf>,
}

/// `scribe calibrate camera`.
#[derive(Debug, Args)]
pub struct CameraArgs {
    /// Images of the ChArUco board (files, or folders of .png/.jpg).
    #[arg(required = true, value_name = "IMAGE")]
    pub images: Vec<PathBuf>,
    /// Chessboard squares across.
    #[arg(long, default_value_t = 7)]
    pub squares_x: u32,
    /// Chessboard squares down.
    #[arg(long, default_value_t = 5)]
    pub squares_y: u32,
    /// Square side, mm.
    #[arg(long, default_value_t = 30.0)]
    pub square_mm: f64,
    /// Marker side, mm.
    #[arg(long, default_value_t = 22.0)]
    pub marker_mm: f64,
    /// ArUco dictionary of the ChArUco board.
    #[arg(long, default_value = "DICT_4X4_50")]
    pub dictionary: String,
    /// Refuse the calibration above this RMS reprojection error, px.
    #[arg(long, default_value_t = 1.0)]
    pub max_rms_px: f64,
    #[command(flatten)]
    pub out: OutputArgs,
}

/// `scribe calibrate hand-eye`.
#[derive(Debug, Args)]
pub struct HandEyeArgs {
    /// YAML: `samples: [{base_from_flange: {position_mm, rpy_deg}, camera_from_marker: {...}}]`.
    #[arg(value_name = "FILE")]
    pub samples: PathBuf,
    /// Refuse above this translation residual, mm RMS.
    #[arg(long, default_value_t = 1.5)]
    pub max_rms_mm: f64,
    /// Refuse above this rotation residual, degrees RMS.
    #[arg(long, default_value_t = 0.5)]
    pub max_rms_deg: f64,
    #[command(flatten)]
    pub out: OutputArgs,
}

/// `scribe calibrate touch-off`.
#[derive(Debug, Args)]
pub struct TouchOffArgs {
    /// YAML: `points: [{board_mm: [x, y], base_mm: [x, y, z]}]` and optionally
    /// `camera_from_board: {position_mm, rpy_deg}` (the board as the camera saw it).
    #[arg(value_name = "FILE")]
    pub points: PathBuf,
    /// A camera image of the board taken at the touch-off (instead of `camera_from_board`).
    #[arg(long, value_name = "FILE")]
    pub image: Option<PathBuf>,
    /// Refuse above this fit residual, mm RMS.
    #[arg(long, default_value_t = 1.0)]
    pub max_rms_mm: f64,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandEyeFile {
    samples: Vec<HandEyeSampleFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandEyeSampleFile {
    base_from_flange: PoseConfig,
    camera_from_marker: PoseConfig,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TouchOffFile {
    points: Vec<TouchPointFile>,
    #[serde(default)]
    camera_from_board: Option<PoseConfig>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TouchPointFile {
    board_mm: [f64; 2],
    base_mm: [f64; 3],
}

/// The profile form (mm, roll/pitch/yaw degrees) of a pose.
pub fn pose_config(p: &Isometry3<f64>) -> PoseConfig {
    let (r, pi, y) = p.rotation.euler_angles();
    let t = p.translation.vector;
    let round = |v: f64, k: f64| (v * k).round() / k;
    PoseConfig {
        position_mm: [round(t.x, 1e3), round(t.y, 1e3), round(t.z, 1e3)],
        rpy_deg: [round(r.to_degrees(), 1e4), round(pi.to_degrees(), 1e4), round(y.to_degrees(), 1e4)],
    }
}

fn read_yaml<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, CommandError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CommandError::input(format!("cannot read {}: {e}", path.display())))?;
    serde_yaml::from_str(&text).map_err(|e| CommandError::input(format!("{}: {e}", path.display())))
}

fn print_residuals(r: &Residuals, what: &str) {
    for (i, (mm, deg)) in r.per_sample.iter().enumerate() {
        println!("  {what} {i}: {mm:.3} mm, {deg:.3} deg");
    }
    println!(
        "residuals: {:.3} mm RMS (max {:.3}), {:.3} deg RMS (max {:.3})",
        r.rms_mm, r.max_mm, r.rms_deg, r.max_deg
    );
}

fn write_profile(out: &OutputArgs, profile: &Profile) -> CommandResult {
    if let Some(path) = &out.write_profile {
        std::fs::write(path, profile.to_yaml())
            .map_err(|e| CommandError::runtime(format!("cannot write {}: {e}", path.display())))?;
        println!("profile with the calibration written to {}", path.display());
    }
    Ok(())
}

fn print_base_from_camera(p: &PoseConfig) {
    println!("# paste into the profile:");
    println!("camera:");
    println!("  base_from_camera:");
    println!("    position_mm: [{}, {}, {}]", p.position_mm[0], p.position_mm[1], p.position_mm[2]);
    println!("    rpy_deg: [{}, {}, {}]", p.rpy_deg[0], p.rpy_deg[1], p.rpy_deg[2]);
}

/// Loads images as OpenCV grey Mats: files, or the .png/.jpg/.jpeg files of folders (sorted).
fn load_images(paths: &[PathBuf]) -> Result<Vec<opencv::core::Mat>, CommandError> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let rd = std::fs::read_dir(p)
                .map_err(|e| CommandError::input(format!("cannot read {}: {e}", p.display())))?;
            let mut v: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    f.extension()
                        .and_then(|x| x.to_str())
                        .is_some_and(|x| matches!(x.to_ascii_lowercase().as_str(), "png" | "jpg" | "jpeg"))
                })
                .collect();
            v.sort();
            files.extend(v);
        } else {
            files.push(p.clone());
        }
    }
    files
        .iter()
        .map(|f| {
            let img = image::open(f)
                .map_err(|e| CommandError::input(format!("cannot read image {}: {e}", f.display())))?
                .to_luma8();
            gray_to_mat(&img).map_err(CommandError::runtime)
        })
        .collect()
}

/// Runs a calibration subcommand.
pub fn run(cmd: &CalibrateCommand, ctx: &Context) -> CommandResult {
    match cmd {
        CalibrateCommand::Camera(a) => {
            let spec = CharucoSpec {
                squares_x: a.squares_x,
                squares_y: a.squares_y,
                square_mm: a.square_mm,
                marker_mm: a.marker_mm,
                dictionary: a.dictionary.clone(),
            };
            let images = load_images(&a.images)?;
            let cal = calibrate_intrinsics(&images, &spec, a.max_rms_px).map_err(CommandError::runtime)?;
            let k = &cal.intrinsics;
            println!(
                "camera calibrated from {} of {} images: reprojection {:.3} px RMS",
                cal.views_used,
                images.len(),
                cal.rms_px
            );
            println!("# paste into the profile:");
            println!("camera:");
            println!("  intrinsics:");
            println!("    fx_px: {:.3}", k.fx_px);
            println!("    fy_px: {:.3}", k.fy_px);
            println!("    cx_px: {:.3}", k.cx_px);
            println!("    cy_px: {:.3}", k.cy_px);
            let d: Vec<String> = k.distortion.iter().map(|v| format!("{v:.6}")).collect();
            println!("    distortion: [{}]", d.join(", "));
            let mut profile = ctx.profile.clone();
            profile.camera.intrinsics = cal.intrinsics.clone();
            write_profile(&a.out, &profile)
        }
        CalibrateCommand::HandEye(a) => {
            let file: HandEyeFile = read_yaml(&a.samples)?;
            let samples: Vec<HandEyeSample> = file
                .samples
                .iter()
                .map(|s| HandEyeSample {
                    base_from_flange: s.base_from_flange.isometry(),
                    camera_from_marker: s.camera_from_marker.isometry(),
                })
                .collect();
            let limits = CalibrationLimits { max_rms_mm: a.max_rms_mm, max_rms_deg: a.max_rms_deg };
            let cal = calibrate_hand_eye(&samples, &limits).map_err(CommandError::runtime)?;
            println!("hand-eye calibration from {} samples", samples.len());
            print_residuals(&cal.residuals, "sample");
            let f = pose_config(&cal.flange_from_marker);
            println!("flange_from_marker: position_mm {:?}, rpy_deg {:?}", f.position_mm, f.rpy_deg);
            let pose = pose_config(&cal.base_from_camera);
            print_base_from_camera(&pose);
            let mut profile = ctx.profile.clone();
            profile.camera.base_from_camera = pose;
            write_profile(&a.out, &profile)
        }
        CalibrateCommand::TouchOff(a) => {
            let file: TouchOffFile = read_yaml(&a.points)?;
            let points: Vec<TouchPoint> =
                file.points.iter().map(|p| TouchPoint { board_mm: p.board_mm, base_mm: p.base_mm }).collect();
            let camera_from_board = match (&a.image, &file.camera_from_board) {
                (Some(path), _) => {
                    let img = load_images(std::slice::from_ref(path))?;
                    let p = &ctx.profile;
                    let det = BoardDetector::new(&p.board, &p.camera.intrinsics, &p.tracking)
                        .map_err(CommandError::input)?;
                    match img.first().map(|m| det.detect(m)).transpose().map_err(CommandError::runtime)? {
                        Some(Detection::Tracked(obs)) => {
                            println!(
                                "board seen in {}: markers {:?}, reprojection {:.3} px",
                                path.display(),
                                obs.markers,
                                obs.reprojection_px
                            );
                            Some(obs.camera_from_board)
                        }
                        Some(Detection::NotTracked(why)) => {
                            return Err(CommandError::runtime(format!(
                                "board not found in {}: {why}",
                                path.display()
                            )));
                        }
                        None => None,
                    }
                }
                (None, Some(c)) => Some(c.isometry()),
                (None, None) => None,
            };
            let limits = CalibrationLimits { max_rms_mm: a.max_rms_mm, max_rms_deg: f64::INFINITY };
            let cal = calibrate_touch_off(&points, camera_from_board.as_ref(), &limits)
                .map_err(CommandError::runtime)?;
            println!("touch-off fit from {} points", points.len());
            print_residuals(&cal.residuals, "point");
            let b = pose_config(&cal.base_from_board);
            println!("base_from_board: position_mm {:?}, rpy_deg {:?}", b.position_mm, b.rpy_deg);
            let mut profile = ctx.profile.clone();
            match cal.base_from_camera {
                Some(c) => {
                    let pose = pose_config(&c);
                    print_base_from_camera(&pose);
                    profile.camera.base_from_camera = pose;
                }
                None => println!(
                    "no camera view given (--image or camera_from_board): base_from_camera not computed; board.base_from_board above can be pasted as the nominal board pose"
                ),
            }
            write_profile(&a.out, &profile)
        }
    }
}
