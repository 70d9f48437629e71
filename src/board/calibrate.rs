//! Camera calibration (feature `opencv`): eye-to-hand (`base_from_camera`) from a marker on the
//! tool seen at N arm poses (OpenCV's robot-world/hand-eye solver), or from a touch-off (the pen
//! tip jogged to 3+ known board points, a rigid Kabsch fit) plus one view of the board; camera
//! intrinsics from ChArUco views. Every result carries its residuals, and a calibration whose
//! residuals are over the limits is refused ([`CalibrationError::Refused`]), never returned.
//!
//! Frames: `base` (robot base, mm), `flange` (the arm's tool flange, mm), `marker` (the
//! calibration marker on the tool, mm), `camera` (OpenCV's), `board` (mm).

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use opencv::core::{Mat, Point2f, Ptr, Size, Vector};
use opencv::prelude::*;
use opencv::{aruco, calib3d};

use super::camera::{VisionError, dictionary, to_gray};
use crate::profile::IntrinsicsConfig;

/// Errors of calibration.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// Not enough samples.
    #[error("{got} samples given, at least {need} needed")]
    TooFewSamples {
        /// Samples given.
        got: usize,
        /// Samples needed.
        need: usize,
    },
    /// The samples do not determine the solution (no rotation variety, collinear points).
    #[error("degenerate calibration data: {0}")]
    Degenerate(String),
    /// The residuals are over the limits: the calibration is refused, not saved.
    #[error(
        "calibration refused: residual {rms_mm:.3} mm RMS (limit {limit_mm:.3} mm), {rms_deg:.3} deg RMS (limit {limit_deg:.3} deg)"
    )]
    Refused {
        /// Translation residual, mm RMS.
        rms_mm: f64,
        /// Translation limit, mm.
        limit_mm: f64,
        /// Rotation residual, degrees RMS.
        rms_deg: f64,
        /// Rotation limit, degrees.
        limit_deg: f64,
    },
    /// The camera intrinsics fit is over its limit.
    #[error("camera calibration refused: reprojection {rms_px:.3} px RMS over the limit {limit_px:.3} px")]
    RefusedIntrinsics {
        /// RMS reprojection error, px.
        rms_px: f64,
        /// Limit, px.
        limit_px: f64,
    },
    /// An OpenCV or vision failure.
    #[error(transparent)]
    Vision(#[from] VisionError),
}

impl From<opencv::Error> for CalibrationError {
    fn from(e: opencv::Error) -> Self {
        Self::Vision(VisionError::OpenCv(e))
    }
}

/// Limits above which a calibration is refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationLimits {
    /// Highest accepted translation residual, mm RMS.
    pub max_rms_mm: f64,
    /// Highest accepted rotation residual, degrees RMS (hand-eye only).
    pub max_rms_deg: f64,
}

impl Default for CalibrationLimits {
    fn default() -> Self {
        Self { max_rms_mm: 1.5, max_rms_deg: 0.5 }
    }
}

/// Residuals of a calibration over its samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Residuals {
    /// Per sample: translation residual (mm) and rotation residual (degrees; 0 for points).
    pub per_sample: Vec<(f64, f64)>,
    /// Translation residual, mm RMS.
    pub rms_mm: f64,
    /// Largest translation residual, mm.
    pub max_mm: f64,
    /// Rotation residual, degrees RMS.
    pub rms_deg: f64,
    /// Largest rotation residual, degrees.
    pub max_deg: f64,
}

impl Residuals {
    fn new(per_sample: Vec<(f64, f64)>) -> Self {
        let n = per_sample.len().max(1) as f64;
        let rms =
            |f: fn(&(f64, f64)) -> f64| (per_sample.iter().map(|s| f(s).powi(2)).sum::<f64>() / n).sqrt();
        let max = |f: fn(&(f64, f64)) -> f64| per_sample.iter().map(f).fold(0.0, f64::max);
        Self {
            rms_mm: rms(|s| s.0),
            max_mm: max(|s| s.0),
            rms_deg: rms(|s| s.1),
            max_deg: max(|s| s.1),
            per_sample,
        }
    }

    fn check(&self, limits: &CalibrationLimits) -> Result<(), CalibrationError> {
        if !(self.rms_mm <= limits.max_rms_mm && self.rms_deg <= limits.max_rms_deg) {
            return Err(CalibrationError::Refused {
                rms_mm: self.rms_mm,
                limit_mm: limits.max_rms_mm,
                rms_deg: self.rms_deg,
                limit_deg: limits.max_rms_deg,
            });
        }
        Ok(())
    }
}

/// One hand-eye sample: the arm's flange pose and the tool marker's pose seen by the camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandEyeSample {
    /// Flange pose in the base frame (mm), from the arm.
    pub base_from_flange: Isometry3<f64>,
    /// Tool marker pose in the camera frame (mm), from the camera.
    pub camera_from_marker: Isometry3<f64>,
}

/// An eye-to-hand calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct HandEyeCalibration {
    /// Camera pose in the base frame (mm): the profile's `camera.base_from_camera`.
    pub base_from_camera: Isometry3<f64>,
    /// Where the marker sits on the flange (mm).
    pub flange_from_marker: Isometry3<f64>,
    /// Per sample: `base_from_flange × flange_from_marker` against
    /// `base_from_camera × camera_from_marker`.
    pub residuals: Residuals,
}

/// Fewest hand-eye samples.
pub const MIN_HAND_EYE_SAMPLES: usize = 3;
/// The flange must rotate about at least two distinct axes by this much, degrees.
pub const MIN_ROTATION_SPREAD_DEG: f64 = 5.0;

fn rt_mats(p: &Isometry3<f64>) -> Result<(Mat, Mat), VisionError> {
    let r = p.rotation.to_rotation_matrix();
    let m = r.matrix();
    let rows: [[f64; 3]; 3] = [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ];
    let t = p.translation.vector;
    Ok((Mat::from_slice_2d(&rows)?, Mat::from_slice_2d(&[[t.x], [t.y], [t.z]])?))
}

fn iso_from_mats(r: &Mat, t: &Mat) -> Result<Isometry3<f64>, VisionError> {
    let rd = r.data_typed::<f64>()?;
    let td = t.data_typed::<f64>()?;
    if rd.len() != 9 || td.len() != 3 {
        return Err(VisionError::Config("hand-eye solver returned malformed matrices".into()));
    }
    let m = Matrix3::from_row_slice(rd);
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&m));
    Ok(Isometry3::from_parts(Translation3::new(td[0], td[1], td[2]), rot))
}

/// Residuals of a hand-eye solution over its samples.
pub fn hand_eye_residuals(
    samples: &[HandEyeSample],
    base_from_camera: &Isometry3<f64>,
    flange_from_marker: &Isometry3<f64>,
) -> Residuals {
    Residuals::new(
        samples
            .iter()
            .map(|s| {
                let a = s.base_from_flange * flange_from_marker;
                let b = base_from_camera * s.camera_from_marker;
                (
                    (a.translation.vector - b.translation.vector).norm(),
                    a.rotation.angle_to(&b.rotation).to_degrees(),
                )
            })
            .collect(),
    )
}

/// Eye-to-hand calibration: solves `base_from_flange_i × flange_from_marker =
/// base_from_camera × camera_from_marker_i` with OpenCV's `calibrateRobotWorldHandEye` (Shah),
/// then checks the residuals against `limits`.
pub fn calibrate_hand_eye(
    samples: &[HandEyeSample],
    limits: &CalibrationLimits,
) -> Result<HandEyeCalibration, CalibrationError> {
    if samples.len() < MIN_HAND_EYE_SAMPLES {
        return Err(CalibrationError::TooFewSamples { got: samples.len(), need: MIN_HAND_EYE_SAMPLES });
    }
    check_rotation_spread(samples)?;
    // OpenCV's form A_i X = Z B_i, with A_i = flange_from_base_i ("world to cam"),
    // X = base_from_camera ("base to world"), Z = flange_from_marker ("gripper to cam") and
    // B_i = marker_from_camera_i ("base to gripper").
    let mut ra = Vector::<Mat>::new();
    let mut ta = Vector::<Mat>::new();
    let mut rb = Vector::<Mat>::new();
    let mut tb = Vector::<Mat>::new();
    for s in samples {
        let (r, t) = rt_mats(&s.base_from_flange.inverse())?;
        ra.push(r);
        ta.push(t);
        let (r, t) = rt_mats(&s.camera_from_marker.inverse())?;
        rb.push(r);
        tb.push(t);
    }
    let (mut rx, mut tx, mut rz, mut tz) = (Mat::default(), Mat::default(), Mat::default(), Mat::default());
    calib3d::calibrate_robot_world_hand_eye(
        &ra,
        &ta,
        &rb,
        &tb,
        &mut rx,
        &mut tx,
        &mut rz,
        &mut tz,
        calib3d::RobotWorldHandEyeCalibrationMethod::CALIB_ROBOT_WORLD_HAND_EYE_SHAH,
    )?;
    let base_from_camera = iso_from_mats(&rx, &tx)?;
    let flange_from_marker = iso_from_mats(&rz, &tz)?;
    let residuals = hand_eye_residuals(samples, &base_from_camera, &flange_from_marker);
    residuals.check(limits)?;
    Ok(HandEyeCalibration { base_from_camera, flange_from_marker, residuals })
}

/// The flange rotations relative to the first must span two axes (else the solution is free).
fn check_rotation_spread(samples: &[HandEyeSample]) -> Result<(), CalibrationError> {
    let first = samples[0].base_from_flange.rotation;
    let axes: Vec<Vector3<f64>> = samples
        .iter()
        .skip(1)
        .map(|s| (first.inverse() * s.base_from_flange.rotation).scaled_axis())
        .collect();
    let mut m = Matrix3::zeros();
    for a in &axes {
        m += a * a.transpose();
    }
    let mut ev: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| b.total_cmp(a));
    let second = ev.get(1).copied().unwrap_or(0.0).max(0.0).sqrt();
    if second < MIN_ROTATION_SPREAD_DEG.to_radians() {
        return Err(CalibrationError::Degenerate(format!(
            "the flange must rotate about at least two different axes by {MIN_ROTATION_SPREAD_DEG} deg or more (second spread {:.2} deg)",
            second.to_degrees()
        )));
    }
    Ok(())
}

/// A touch-off point: a known board point and where the pen tip was in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TouchPoint {
    /// The point on the board surface, board mm (z = 0).
    pub board_mm: [f64; 2],
    /// The pen tip touching it, base mm (from the arm).
    pub base_mm: [f64; 3],
}

/// A touch-off calibration: the board's pose in the base frame and, given the camera's view
/// of the board at the same time, the camera's.
#[derive(Debug, Clone, PartialEq)]
pub struct TouchOffCalibration {
    /// Board pose in the base frame (mm).
    pub base_from_board: Isometry3<f64>,
    /// Camera pose in the base frame (mm): `base_from_board × camera_from_board⁻¹`, if a
    /// camera view was given.
    pub base_from_camera: Option<Isometry3<f64>>,
    /// Per point: distance between the fitted and the touched point, mm.
    pub residuals: Residuals,
}

/// Fewest touch-off points.
pub const MIN_TOUCH_POINTS: usize = 3;
/// The touch points must spread at least this far from their best-fit line, mm RMS.
pub const MIN_TOUCH_SPREAD_MM: f64 = 5.0;

/// Rigid fit (Kabsch, SVD) of the board points onto the touched base points; with
/// `camera_from_board` (the board seen by the camera, mm) also `base_from_camera`.
pub fn calibrate_touch_off(
    points: &[TouchPoint],
    camera_from_board: Option<&Isometry3<f64>>,
    limits: &CalibrationLimits,
) -> Result<TouchOffCalibration, CalibrationError> {
    if points.len() < MIN_TOUCH_POINTS {
        return Err(CalibrationError::TooFewSamples { got: points.len(), need: MIN_TOUCH_POINTS });
    }
    let src: Vec<Vector3<f64>> =
        points.iter().map(|p| Vector3::new(p.board_mm[0], p.board_mm[1], 0.0)).collect();
    let dst: Vec<Vector3<f64>> = points.iter().map(|p| Vector3::from(p.base_mm)).collect();
    if src.iter().chain(&dst).any(|v| !v.iter().all(|x| x.is_finite())) {
        return Err(CalibrationError::Degenerate("a touch point is not finite".into()));
    }
    let n = points.len() as f64;
    let cs = src.iter().sum::<Vector3<f64>>() / n;
    let cd = dst.iter().sum::<Vector3<f64>>() / n;
    let mut cov_src = Matrix3::zeros();
    let mut h = Matrix3::zeros();
    for (s, d) in src.iter().zip(&dst) {
        cov_src += (s - cs) * (s - cs).transpose();
        h += (s - cs) * (d - cd).transpose();
    }
    let mut ev: Vec<f64> = cov_src.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| b.total_cmp(a));
    let spread = (ev[1].max(0.0) / n).sqrt();
    if spread < MIN_TOUCH_SPREAD_MM {
        return Err(CalibrationError::Degenerate(format!(
            "the board points are (nearly) on one line: spread {spread:.2} mm, at least {MIN_TOUCH_SPREAD_MM} mm needed"
        )));
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(CalibrationError::Degenerate("SVD failed".into()));
    };
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let t = cd - rot * cs;
    let base_from_board = Isometry3::from_parts(Translation3::from(t), rot);
    let residuals = Residuals::new(
        src.iter()
            .zip(&dst)
            .map(|(s, d)| ((base_from_board * Point3::from(*s)).coords - d).norm())
            .map(|e| (e, 0.0))
            .collect(),
    );
    residuals.check(limits)?;
    Ok(TouchOffCalibration {
        base_from_board,
        base_from_camera: camera_from_board.map(|c| base_from_board * c.inverse()),
        residuals,
    })
}

/// A ChArUco calibration board.
#[derive(Debug, Clone, PartialEq)]
pub struct CharucoSpec {
    /// Chessboard squares across.
    pub squares_x: u32,
    /// Chessboard squares down.
    pub squares_y: u32,
    /// Square side, mm.
    pub square_mm: f64,
    /// Marker side, mm (smaller than the square).
    pub marker_mm: f64,
    /// ArUco dictionary name.
    pub dictionary: String,
}

impl Default for CharucoSpec {
    fn default() -> Self {
        Self {
            squares_x: 7,
            squares_y: 5,
            square_mm: 30.0,
            marker_mm: 22.0,
            dictionary: "DICT_4X4_50".into(),
        }
    }
}

impl CharucoSpec {
    /// The OpenCV board (object points in mm).
    pub fn board(&self) -> Result<Ptr<aruco::CharucoBoard>, VisionError> {
        if self.squares_x < 2
            || self.squares_y < 2
            || !(self.marker_mm > 0.0 && self.marker_mm < self.square_mm)
        {
            return Err(VisionError::Config(format!(
                "ChArUco board {}x{} squares of {} mm with {} mm markers is not valid",
                self.squares_x, self.squares_y, self.square_mm, self.marker_mm
            )));
        }
        let dict = dictionary(&self.dictionary)?;
        Ok(aruco::CharucoBoard::create(
            self.squares_x as i32,
            self.squares_y as i32,
            self.square_mm as f32,
            self.marker_mm as f32,
            &dict,
        )?)
    }

    /// The board as a printable image at `px_per_mm` (no margin: pixel (0,0) is the board's
    /// top-left corner, the origin of its object points).
    pub fn image(&self, px_per_mm: f64) -> Result<image::GrayImage, VisionError> {
        let mut board = self.board()?;
        let w = (self.squares_x as f64 * self.square_mm * px_per_mm).round() as i32;
        let h = (self.squares_y as f64 * self.square_mm * px_per_mm).round() as i32;
        let mut img = Mat::default();
        board.draw(Size::new(w, h), &mut img, 0, 1)?;
        super::render::mat_to_gray(&img)
    }
}

/// Camera intrinsics from ChArUco views.
#[derive(Debug, Clone, PartialEq)]
pub struct IntrinsicsCalibration {
    /// The intrinsics (profile `camera.intrinsics`).
    pub intrinsics: IntrinsicsConfig,
    /// RMS reprojection error of the fit, px.
    pub rms_px: f64,
    /// Views in which enough ChArUco corners were found.
    pub views_used: usize,
}

/// Fewest usable ChArUco views.
pub const MIN_CHARUCO_VIEWS: usize = 4;
/// Fewest interpolated chessboard corners for a view to count.
pub const MIN_CHARUCO_CORNERS: i32 = 8;

/// Calibrates the camera intrinsics (fx, fy, cx, cy, k1 k2 p1 p2 k3) from images of `spec`;
/// refused when the RMS reprojection error exceeds `max_rms_px`.
pub fn calibrate_intrinsics(
    images: &[Mat],
    spec: &CharucoSpec,
    max_rms_px: f64,
) -> Result<IntrinsicsCalibration, CalibrationError> {
    let board = spec.board()?;
    let dict = dictionary(&spec.dictionary)?;
    let params = aruco::DetectorParameters::create()?;
    let mut all_corners = Vector::<Vector<Point2f>>::new();
    let mut all_ids = Vector::<Vector<i32>>::new();
    let mut size = None;
    for img in images {
        let gray = to_gray(img)?;
        let s = gray.size()?;
        if size.is_some_and(|z| z != s) {
            return Err(CalibrationError::Degenerate("calibration images differ in size".into()));
        }
        size = Some(s);
        let mut corners = Vector::<Vector<Point2f>>::new();
        let mut ids = Vector::<i32>::new();
        let mut rejected = Vector::<Vector<Point2f>>::new();
        aruco::detect_markers(&gray, &dict, &mut corners, &mut ids, &params, &mut rejected)?;
        if ids.is_empty() {
            continue;
        }
        let mut cc = Vector::<Point2f>::new();
        let mut cid = Vector::<i32>::new();
        let n = aruco::interpolate_corners_charuco(
            &corners,
            &ids,
            &gray,
            &board,
            &mut cc,
            &mut cid,
            &opencv::core::no_array(),
            &opencv::core::no_array(),
            2,
        )?;
        if n >= MIN_CHARUCO_CORNERS {
            all_corners.push(cc);
            all_ids.push(cid);
        }
    }
    let used = all_corners.len();
    if used < MIN_CHARUCO_VIEWS {
        return Err(CalibrationError::TooFewSamples { got: used, need: MIN_CHARUCO_VIEWS });
    }
    let Some(size) = size else {
        return Err(CalibrationError::TooFewSamples { got: 0, need: MIN_CHARUCO_VIEWS });
    };
    let mut k = Mat::default();
    let mut dist = Mat::default();
    let rms = aruco::calibrate_camera_charuco_def(&all_corners, &all_ids, &board, size, &mut k, &mut dist)?;
    if rms.is_nan() || rms > max_rms_px {
        return Err(CalibrationError::RefusedIntrinsics { rms_px: rms, limit_px: max_rms_px });
    }
    let kd = k.data_typed::<f64>()?;
    let dd = dist.data_typed::<f64>()?;
    if kd.len() != 9 {
        return Err(VisionError::Config("camera calibration returned a malformed matrix".into()).into());
    }
    Ok(IntrinsicsCalibration {
        intrinsics: IntrinsicsConfig {
            fx_px: kd[0],
            fy_px: kd[4],
            cx_px: kd[2],
            cy_px: kd[5],
            distortion: dd.iter().take(5).copied().collect(),
        },
        rms_px: rms,
        views_used: used,
    })
}
