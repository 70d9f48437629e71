//! Board tracking from camera images (feature `opencv`): ArUco marker detection, a planar PnP
//! pose (IPPE on all marker corners, Levenberg-Marquardt refined) with its reprojection error
//! and the rejection of bad solutions (too few markers, high error, planar flip ambiguity), and
//! the two measurement sources the session plugs in like the [`super::sim::SimCamera`]:
//! [`RenderedCamera`] (the simulated board rendered and run through the real detector) and
//! [`OpencvCamera`] (a real camera or video through OpenCV's `VideoCapture`, on its own thread).
//!
//! Frames: `camera` is OpenCV's (x right, y down, z forward); board object points are given in
//! board mm, so `camera_from_board` comes out in mm directly. `base_from_board =
//! base_from_camera × camera_from_board` (mm). Image coordinates are px, integer at pixel centres.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Instant;

use image::GrayImage;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use opencv::core::{
    BORDER_CONSTANT, Mat, Point2d, Point2f, Point3d, Ptr, Scalar, Size, TermCriteria, Vector,
};
use opencv::prelude::*;
use opencv::{aruco, calib3d, imgproc, videoio};

use super::pose::PoseMeasurement;
use super::render::{
    BoardTexture, RenderEffects, camera_matrix, gray_to_mat, image_from_board, mat3, render,
};
use crate::profile::{BoardConfig, CameraConfig, IntrinsicsConfig, TrackingConfig};

/// Errors of the camera pipeline.
#[derive(Debug, thiserror::Error)]
pub enum VisionError {
    /// An OpenCV call failed.
    #[error("OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
    /// The profile names a dictionary OpenCV does not have.
    #[error("unknown ArUco dictionary `{0}` (expected an OpenCV name such as DICT_4X4_50)")]
    UnknownDictionary(String),
    /// A setting or argument cannot be used.
    #[error("{0}")]
    Config(String),
    /// The capture device or file cannot be opened.
    #[error(
        "camera `{device}` cannot be opened: no such camera index, device or video file (check camera.device in the profile)"
    )]
    DeviceMissing {
        /// The device index or path from the profile.
        device: String,
    },
    /// The device opened but delivered no frame.
    #[error("camera `{device}` delivered no frame")]
    NoFrame {
        /// The device index or path.
        device: String,
    },
}

const DICTIONARIES: &[(&str, i32)] = &[
    ("DICT_4X4_50", aruco::DICT_4X4_50),
    ("DICT_4X4_100", aruco::DICT_4X4_100),
    ("DICT_4X4_250", aruco::DICT_4X4_250),
    ("DICT_4X4_1000", aruco::DICT_4X4_1000),
    ("DICT_5X5_50", aruco::DICT_5X5_50),
    ("DICT_5X5_100", aruco::DICT_5X5_100),
    ("DICT_5X5_250", aruco::DICT_5X5_250),
    ("DICT_5X5_1000", aruco::DICT_5X5_1000),
    ("DICT_6X6_50", aruco::DICT_6X6_50),
    ("DICT_6X6_100", aruco::DICT_6X6_100),
    ("DICT_6X6_250", aruco::DICT_6X6_250),
    ("DICT_6X6_1000", aruco::DICT_6X6_1000),
    ("DICT_7X7_50", aruco::DICT_7X7_50),
    ("DICT_7X7_100", aruco::DICT_7X7_100),
    ("DICT_7X7_250", aruco::DICT_7X7_250),
    ("DICT_7X7_1000", aruco::DICT_7X7_1000),
    ("DICT_ARUCO_ORIGINAL", aruco::DICT_ARUCO_ORIGINAL),
    ("DICT_APRILTAG_16h5", aruco::DICT_APRILTAG_16h5),
    ("DICT_APRILTAG_25h9", aruco::DICT_APRILTAG_25h9),
    ("DICT_APRILTAG_36h10", aruco::DICT_APRILTAG_36h10),
    ("DICT_APRILTAG_36h11", aruco::DICT_APRILTAG_36h11),
];

/// OpenCV's predefined ArUco dictionary of that name (e.g. `DICT_4X4_50`).
pub fn dictionary(name: &str) -> Result<Ptr<aruco::Dictionary>, VisionError> {
    let id = DICTIONARIES
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map(|(_, id)| *id)
        .ok_or_else(|| VisionError::UnknownDictionary(name.to_string()))?;
    Ok(aruco::get_predefined_dictionary_i32(id)?)
}

/// The other IPPE solution is a planar flip ambiguity when its reprojection error is below
/// `AMBIGUITY_RATIO × best + AMBIGUITY_MARGIN_PX` (it fits about as well: image noise could
/// make either the better one), unless the two poses agree within [`AMBIGUITY_MIN_ANGLE_DEG`].
pub const AMBIGUITY_RATIO: f64 = 1.5;
/// Absolute part of the ambiguity test, px (sub-pixel differences are within corner noise).
pub const AMBIGUITY_MARGIN_PX: f64 = 0.1;
/// Two IPPE solutions closer than this angle are taken as one pose (near-frontal views, where
/// the two solutions merge: the better one is kept), degrees.
pub const AMBIGUITY_MIN_ANGLE_DEG: f64 = 3.0;

/// Smallest adaptive-threshold window of the marker detector, px (OpenCV default 3).
pub const ADAPTIVE_WINDOW_MIN_PX: i32 = 7;
/// Largest adaptive-threshold window, px (OpenCV default 23); two thresholdings per frame
/// (7 and 23 px) instead of OpenCV's three.
pub const ADAPTIVE_WINDOW_MAX_PX: i32 = 23;
/// Smallest marker perimeter as a fraction of the image's larger side (OpenCV default 0.03):
/// 0.08 = 51 px at 640 px wide, a 30 mm marker at about 1.4 m with f = 615 px.
pub const MIN_MARKER_PERIMETER_RATE: f64 = 0.08;

/// A board pose measured in one image.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardObservation {
    /// Board pose in the camera frame (mm).
    pub camera_from_board: Isometry3<f64>,
    /// RMS reprojection error of all used marker corners, px.
    pub reprojection_px: f64,
    /// Ids of the board markers used.
    pub markers: Vec<u32>,
    /// The other IPPE solution: its reprojection error (px) and its angle to the chosen pose
    /// (degrees), if IPPE returned two.
    pub alternative: Option<(f64, f64)>,
}

/// Why an image gave no board pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NotTracked {
    /// No marker of the board is visible.
    #[error("no board marker visible")]
    NoMarkers,
    /// Fewer markers than `tracking.min_markers`.
    #[error("{found} board marker(s) visible, {needed} needed")]
    TooFewMarkers {
        /// Markers found.
        found: usize,
        /// Markers needed.
        needed: usize,
    },
    /// The pose's reprojection error is over `tracking.max_reprojection_px`.
    #[error("reprojection error {px:.2} px over the limit {limit:.2} px")]
    HighReprojection {
        /// RMS error, px.
        px: f64,
        /// The limit, px.
        limit: f64,
    },
    /// The two planar solutions fit about equally well but differ: the board's tilt is unknown.
    #[error(
        "planar flip ambiguity: solutions {best_px:.3} px and {other_px:.3} px, {angle_deg:.1} deg apart"
    )]
    Ambiguous {
        /// Error of the better solution, px.
        best_px: f64,
        /// Error of the other, px.
        other_px: f64,
        /// Angle between them, degrees.
        angle_deg: f64,
    },
    /// PnP returned no solution.
    #[error("no pose solution")]
    NoSolution,
}

/// The outcome of one image.
#[derive(Debug, Clone, PartialEq)]
pub enum Detection {
    /// The board's pose.
    Tracked(BoardObservation),
    /// No usable pose, and why.
    NotTracked(NotTracked),
}

/// Marker detection and board pose from grey images.
pub struct BoardDetector {
    dict: Ptr<aruco::Dictionary>,
    params: Ptr<aruco::DetectorParameters>,
    k: Mat,
    dist: Mat,
    /// Marker id → its four corners in board mm (ArUco order: top-left, top-right,
    /// bottom-right, bottom-left as seen head-on).
    corners_mm: Vec<(i32, [Point3d; 4])>,
    min_markers: usize,
    max_reprojection_px: f64,
}

impl std::fmt::Debug for BoardDetector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BoardDetector")
            .field("markers", &self.corners_mm.iter().map(|(id, _)| *id).collect::<Vec<_>>())
            .field("min_markers", &self.min_markers)
            .field("max_reprojection_px", &self.max_reprojection_px)
            .finish()
    }
}

/// Distortion coefficients as a Mat (zeros when none given).
fn dist_mat(k: &IntrinsicsConfig) -> Result<Mat, VisionError> {
    let d: Vec<f64> = if k.distortion.is_empty() { vec![0.0; 5] } else { k.distortion.clone() };
    if !matches!(d.len(), 4 | 5 | 8 | 12 | 14) {
        return Err(VisionError::Config(format!(
            "camera.intrinsics.distortion has {} coefficients; OpenCV takes 4, 5, 8, 12 or 14",
            d.len()
        )));
    }
    Ok(Mat::from_slice(&d)?.try_clone()?)
}

impl BoardDetector {
    /// A detector for the profile's board, camera intrinsics and tracking limits.
    pub fn new(
        board: &BoardConfig,
        intrinsics: &IntrinsicsConfig,
        tracking: &TrackingConfig,
    ) -> Result<Self, VisionError> {
        let dict = dictionary(&board.marker_dictionary)?;
        let mut params = aruco::DetectorParameters::create()?;
        params.set_corner_refinement_method(aruco::CORNER_REFINE_SUBPIX);
        params.set_corner_refinement_win_size(4);
        params.set_corner_refinement_min_accuracy(0.01);
        params.set_corner_refinement_max_iterations(50);
        params.set_adaptive_thresh_win_size_min(ADAPTIVE_WINDOW_MIN_PX);
        params.set_adaptive_thresh_win_size_max(ADAPTIVE_WINDOW_MAX_PX);
        params.set_adaptive_thresh_win_size_step(ADAPTIVE_WINDOW_MAX_PX - ADAPTIVE_WINDOW_MIN_PX);
        params.set_min_marker_perimeter_rate(MIN_MARKER_PERIMETER_RATE);
        let h = board.marker_size_mm / 2.0;
        let corners_mm = board
            .markers
            .iter()
            .map(|m| {
                let [x, y] = m.center_mm;
                (
                    m.id as i32,
                    [
                        Point3d::new(x - h, y - h, 0.0),
                        Point3d::new(x + h, y - h, 0.0),
                        Point3d::new(x + h, y + h, 0.0),
                        Point3d::new(x - h, y + h, 0.0),
                    ],
                )
            })
            .collect();
        Ok(Self {
            dict,
            params,
            k: mat3(&camera_matrix(intrinsics))?,
            dist: dist_mat(intrinsics)?,
            corners_mm,
            min_markers: tracking.min_markers.max(1) as usize,
            max_reprojection_px: tracking.max_reprojection_px,
        })
    }

    /// Detects the board's markers in an 8-bit grey (or BGR) image and estimates its pose.
    pub fn detect(&self, image: &Mat) -> Result<Detection, VisionError> {
        let gray = to_gray(image)?;
        let mut corners = Vector::<Vector<Point2f>>::new();
        let mut ids = Vector::<i32>::new();
        let mut rejected = Vector::<Vector<Point2f>>::new();
        aruco::detect_markers(&gray, &self.dict, &mut corners, &mut ids, &self.params, &mut rejected)?;
        let mut obj = Vector::<Point3d>::new();
        let mut img = Vector::<Point2d>::new();
        let mut used = Vec::new();
        for (i, id) in ids.iter().enumerate() {
            // A marker id seen twice is not trusted.
            if ids.iter().filter(|j| *j == id).count() > 1 {
                continue;
            }
            let Some((_, pts)) = self.corners_mm.iter().find(|(m, _)| *m == id) else { continue };
            let c = corners.get(i)?;
            for (k, p) in pts.iter().enumerate() {
                let q = c.get(k)?;
                obj.push(*p);
                img.push(Point2d::new(q.x as f64, q.y as f64));
            }
            used.push(id as u32);
        }
        if used.is_empty() {
            return Ok(Detection::NotTracked(NotTracked::NoMarkers));
        }
        if used.len() < self.min_markers {
            return Ok(Detection::NotTracked(NotTracked::TooFewMarkers {
                found: used.len(),
                needed: self.min_markers,
            }));
        }
        used.sort_unstable();
        self.solve(&obj, &img, used)
    }

    /// The board pose from given correspondences (board mm, z = 0 → image px) through the same
    /// IPPE, flip-ambiguity and error checks as [`BoardDetector::detect`]; `markers` names the
    /// markers they came from.
    pub fn solve_points(
        &self,
        object_mm: &[[f64; 3]],
        image_px: &[[f64; 2]],
        markers: Vec<u32>,
    ) -> Result<Detection, VisionError> {
        if object_mm.len() != image_px.len() || object_mm.len() < 4 {
            return Err(VisionError::Config(format!(
                "{} board points and {} image points: at least 4 pairs needed",
                object_mm.len(),
                image_px.len()
            )));
        }
        let obj: Vector<Point3d> = object_mm.iter().map(|p| Point3d::new(p[0], p[1], p[2])).collect();
        let img: Vector<Point2d> = image_px.iter().map(|p| Point2d::new(p[0], p[1])).collect();
        self.solve(&obj, &img, markers)
    }

    fn solve(
        &self,
        obj: &Vector<Point3d>,
        img: &Vector<Point2d>,
        used: Vec<u32>,
    ) -> Result<Detection, VisionError> {
        let mut rvecs = Vector::<Mat>::new();
        let mut tvecs = Vector::<Mat>::new();
        let mut errors = Mat::default();
        let n = calib3d::solve_pnp_generic(
            obj,
            img,
            &self.k,
            &self.dist,
            &mut rvecs,
            &mut tvecs,
            false,
            calib3d::SolvePnPMethod::SOLVEPNP_IPPE,
            &opencv::core::no_array(),
            &opencv::core::no_array(),
            &mut errors,
        )?;
        if n < 1 || rvecs.is_empty() {
            return Ok(Detection::NotTracked(NotTracked::NoSolution));
        }
        let mut sols = Vec::new();
        for i in 0..rvecs.len() {
            let pose = isometry_from_rt(&rvecs.get(i)?, &tvecs.get(i)?)?;
            let e = reprojection_rms(obj, img, &rvecs.get(i)?, &tvecs.get(i)?, &self.k, &self.dist)?;
            sols.push((e, pose, rvecs.get(i)?, tvecs.get(i)?));
        }
        sols.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (best_e, best_pose, mut rvec, mut tvec) = sols.swap_remove(0);
        let alternative =
            sols.first().map(|(e, p, _, _)| (*e, p.rotation.angle_to(&best_pose.rotation).to_degrees()));
        if let Some((other_px, angle_deg)) = alternative
            && angle_deg > AMBIGUITY_MIN_ANGLE_DEG
            && other_px < AMBIGUITY_RATIO * best_e + AMBIGUITY_MARGIN_PX
        {
            return Ok(Detection::NotTracked(NotTracked::Ambiguous { best_px: best_e, other_px, angle_deg }));
        }
        let criteria = TermCriteria::new(
            opencv::core::TermCriteria_COUNT + opencv::core::TermCriteria_EPS,
            20,
            f64::EPSILON,
        )?;
        calib3d::solve_pnp_refine_lm(obj, img, &self.k, &self.dist, &mut rvec, &mut tvec, criteria)?;
        let e = reprojection_rms(obj, img, &rvec, &tvec, &self.k, &self.dist)?;
        let (pose, e) = if e <= best_e { (isometry_from_rt(&rvec, &tvec)?, e) } else { (best_pose, best_e) };
        if e.is_nan() || e > self.max_reprojection_px {
            return Ok(Detection::NotTracked(NotTracked::HighReprojection {
                px: e,
                limit: self.max_reprojection_px,
            }));
        }
        Ok(Detection::Tracked(BoardObservation {
            camera_from_board: pose,
            reprojection_px: e,
            markers: used,
            alternative,
        }))
    }
}

/// RMS distance between `img` and the projection of `obj` under (rvec, tvec), px.
fn reprojection_rms(
    obj: &Vector<Point3d>,
    img: &Vector<Point2d>,
    rvec: &Mat,
    tvec: &Mat,
    k: &Mat,
    dist: &Mat,
) -> Result<f64, VisionError> {
    let mut proj = Vector::<Point2d>::new();
    calib3d::project_points(obj, rvec, tvec, k, dist, &mut proj, &mut opencv::core::no_array(), 0.0)?;
    let n = img.len().max(1) as f64;
    let sum: f64 = img.iter().zip(proj.iter()).map(|(a, b)| (a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sum();
    Ok((sum / n).sqrt())
}

/// Reads a 3-vector from a 3×1 or 1×3 `CV_64F` Mat.
fn vec3(m: &Mat) -> Result<Vector3<f64>, VisionError> {
    let d = m.data_typed::<f64>()?;
    if d.len() != 3 {
        return Err(VisionError::Config(format!("expected a 3-vector, got {} values", d.len())));
    }
    Ok(Vector3::new(d[0], d[1], d[2]))
}

/// The isometry of an OpenCV (Rodrigues rvec, tvec) pair.
pub fn isometry_from_rt(rvec: &Mat, tvec: &Mat) -> Result<Isometry3<f64>, VisionError> {
    let r = vec3(rvec)?;
    let t = vec3(tvec)?;
    Ok(Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(r)))
}

/// An 8-bit grey version of a grey or BGR image.
pub fn to_gray(image: &Mat) -> Result<Mat, VisionError> {
    match image.channels() {
        1 => Ok(image.clone()),
        3 | 4 => {
            let mut g = Mat::default();
            let code = if image.channels() == 3 { imgproc::COLOR_BGR2GRAY } else { imgproc::COLOR_BGRA2GRAY };
            imgproc::cvt_color(image, &mut g, code, 0)?;
            Ok(g)
        }
        c => Err(VisionError::Config(format!("images with {c} channels are not supported"))),
    }
}

/// The writing box seen head-on: `image` (grey or BGR, with the camera's distortion) resampled
/// on the board plane at `px_per_mm` through the board pose `camera_from_board` (mm). Output
/// pixel `(u, v)` is centred at board `writing_box_origin + (u + 0.5, v + 0.5) / px_per_mm` mm.
pub fn rectify_writing_box(
    image: &Mat,
    intrinsics: &IntrinsicsConfig,
    camera_from_board: &Isometry3<f64>,
    board: &BoardConfig,
    px_per_mm: f64,
) -> Result<GrayImage, VisionError> {
    let gray = to_gray(image)?;
    let undistorted = if intrinsics.distortion.iter().any(|d| *d != 0.0) {
        let mut u = Mat::default();
        let k = mat3(&camera_matrix(intrinsics))?;
        calib3d::undistort(&gray, &mut u, &k, &dist_mat(intrinsics)?, &k)?;
        u
    } else {
        gray
    };
    let [bw, bh] = board.writing_box_size_mm;
    let (w, h) = ((bw * px_per_mm).round(), (bh * px_per_mm).round());
    if !(px_per_mm > 0.0 && w >= 1.0 && h >= 1.0 && w * h <= 64.0e6) {
        return Err(VisionError::Config(format!(
            "rectified size {w}x{h} px (at {px_per_mm} px/mm) is out of range"
        )));
    }
    let [bx, by] = board.writing_box_origin_mm;
    let s = 1.0 / px_per_mm;
    let board_from_out = Matrix3::new(s, 0.0, bx + 0.5 * s, 0.0, s, by + 0.5 * s, 0.0, 0.0, 1.0);
    let image_from_out = image_from_board(intrinsics, camera_from_board) * board_from_out;
    let mut out = Mat::default();
    imgproc::warp_perspective(
        &undistorted,
        &mut out,
        &mat3(&image_from_out)?,
        Size::new(w as i32, h as i32),
        imgproc::INTER_LINEAR | imgproc::WARP_INVERSE_MAP,
        BORDER_CONSTANT,
        Scalar::all(255.0),
    )?;
    super::render::mat_to_gray(&out)
}

/// Opens a capture from a device index (`"0"`) or a device, video or image-sequence path
/// (`frames/%03d.png`), asking for the profile's size and rate on devices.
pub fn open_capture(cfg: &CameraConfig) -> Result<videoio::VideoCapture, VisionError> {
    let device = cfg.device.trim();
    let missing = || VisionError::DeviceMissing { device: cfg.device.clone() };
    let mut cap = match device.parse::<i32>() {
        Ok(index) => {
            let mut cap = videoio::VideoCapture::new(index, videoio::CAP_ANY).map_err(|_| missing())?;
            if cap.is_opened()? {
                cap.set(videoio::CAP_PROP_FRAME_WIDTH, cfg.width_px as f64)?;
                cap.set(videoio::CAP_PROP_FRAME_HEIGHT, cfg.height_px as f64)?;
                cap.set(videoio::CAP_PROP_FPS, cfg.fps)?;
            }
            cap
        }
        Err(_) => {
            let looks_like_sequence = device.contains('%');
            if !looks_like_sequence && !std::path::Path::new(device).exists() {
                return Err(missing());
            }
            videoio::VideoCapture::from_file(device, videoio::CAP_ANY).map_err(|_| missing())?
        }
    };
    if !cap.is_opened()? {
        return Err(missing());
    }
    // Keep the newest frame only on live devices (ignored by backends without a buffer).
    let _ = cap.set(videoio::CAP_PROP_BUFFERSIZE, 1.0);
    Ok(cap)
}

/// Grabs one frame from the profile's camera (after a few warm-up frames on live devices, for
/// auto exposure).
pub fn grab_frame(cfg: &CameraConfig) -> Result<Mat, VisionError> {
    let mut cap = open_capture(cfg)?;
    let warmup = if cfg.device.trim().parse::<i32>().is_ok() { 5 } else { 1 };
    let mut frame = Mat::default();
    let mut got = false;
    for _ in 0..warmup {
        let mut f = Mat::default();
        if cap.read(&mut f)? && !f.empty() {
            frame = f;
            got = true;
        }
    }
    if !got {
        return Err(VisionError::NoFrame { device: cfg.device.clone() });
    }
    Ok(frame)
}

/// Frame counts of a camera source.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CameraStats {
    /// Frames taken.
    pub frames: u64,
    /// Frames that gave a pose.
    pub tracked: u64,
    /// Frames without a pose (no markers, too few, high error, ambiguous).
    pub not_tracked: u64,
    /// Frames that failed in OpenCV.
    pub failed: u64,
}

impl CameraStats {
    fn count(&mut self, outcome: &Result<Detection, VisionError>) {
        self.frames += 1;
        match outcome {
            Ok(Detection::Tracked(_)) => self.tracked += 1,
            Ok(Detection::NotTracked(_)) => self.not_tracked += 1,
            Err(_) => self.failed += 1,
        }
    }
}

/// The simulated board rendered as camera images and run through the real [`BoardDetector`]:
/// a drop-in for [`super::sim::SimCamera`] (frames at `camera.fps`, delivered
/// `camera.latency_ms` after capture, stamped at capture). Frames without a pose deliver
/// nothing: a stale pose is never presented as fresh.
pub struct RenderedCamera {
    period_s: f64,
    latency_s: f64,
    next_frame_s: f64,
    in_flight: VecDeque<(f64, PoseMeasurement)>,
    occlusions: Vec<(f64, f64)>,
    texture: BoardTexture,
    hidden: BoardTexture,
    detector: BoardDetector,
    intrinsics: IntrinsicsConfig,
    width: u32,
    height: u32,
    base_from_camera: Isometry3<f64>,
    effects: RenderEffects,
    rng: fastrand::Rng,
    stats: CameraStats,
    last: Option<Result<Detection, String>>,
}

impl std::fmt::Debug for RenderedCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RenderedCamera").field("stats", &self.stats).field("effects", &self.effects).finish()
    }
}

/// Texture resolution of the rendered camera, px per board mm.
pub const RENDER_PX_PER_MM: f64 = 4.0;

impl RenderedCamera {
    /// A rendered camera from the profile's `camera`, `board` and `tracking` sections; `seed`
    /// draws the lighting (fixed for the run) and each frame's sensor noise.
    pub fn new(
        cfg: &CameraConfig,
        board: &BoardConfig,
        tracking: &TrackingConfig,
        seed: u64,
    ) -> Result<Self, VisionError> {
        if !(cfg.fps > 0.0 && cfg.fps.is_finite()) {
            return Err(VisionError::Config(format!("camera.fps {} must be > 0", cfg.fps)));
        }
        let texture = BoardTexture::new(board, RENDER_PX_PER_MM)?;
        let mut hidden = texture.clone();
        hidden.occlude_mm([-1e6, -1e6], [1e6, 1e6], 150);
        let mut rng = fastrand::Rng::with_seed(seed ^ 0x5e2d_e2ed);
        let effects = RenderEffects::random(&mut rng);
        Ok(Self {
            period_s: 1.0 / cfg.fps,
            latency_s: cfg.latency_ms / 1000.0,
            next_frame_s: 0.0,
            in_flight: VecDeque::new(),
            occlusions: Vec::new(),
            texture,
            hidden,
            detector: BoardDetector::new(board, &cfg.intrinsics, tracking)?,
            intrinsics: cfg.intrinsics.clone(),
            width: cfg.width_px,
            height: cfg.height_px,
            base_from_camera: cfg.base_from_camera.isometry(),
            effects,
            rng,
            stats: CameraStats::default(),
            last: None,
        })
    }

    /// Replaces the lighting, blur and noise of the rendered images.
    pub fn set_effects(&mut self, effects: RenderEffects) {
        self.effects = effects;
    }

    /// Draws a glyph (dark on light) into the board's writing box.
    pub fn draw_glyph(&mut self, board: &BoardConfig, glyph: &GrayImage) {
        self.texture.draw_glyph(board, glyph);
    }

    /// Covers the board (all markers) between `from_s` and `to_s` (session time).
    pub fn add_occlusion(&mut self, from_s: f64, to_s: f64) {
        self.occlusions.push((from_s, to_s));
    }

    /// Session time of the next frame, s.
    pub fn next_frame_s(&self) -> f64 {
        self.next_frame_s
    }

    /// Session time of the next delivery, if a measurement is in flight, s.
    pub fn next_delivery_s(&self) -> Option<f64> {
        self.in_flight.front().map(|(t, _)| *t)
    }

    /// Frame counts so far.
    pub fn stats(&self) -> CameraStats {
        self.stats
    }

    /// The last frame's outcome (an OpenCV failure as its message), if any frame was taken.
    pub fn last_detection(&self) -> Option<&Result<Detection, String>> {
        self.last.as_ref()
    }

    /// Renders the board at `true_base_from_board` (mm) for the frame due at or before `t_s`
    /// (call when `t_s >= next_frame_s()`), detects it and, if tracked, queues the measurement
    /// stamped `t_s` for delivery after the latency. CPU-bound (about 15 ms per 640×480 frame
    /// in a release build, mostly rendering): call it from its own thread or `spawn_blocking`,
    /// never from the control thread or an async worker the arm's I/O shares.
    pub fn capture(&mut self, t_s: f64, true_base_from_board: &Isometry3<f64>) {
        if t_s < self.next_frame_s {
            return;
        }
        while self.next_frame_s <= t_s {
            self.next_frame_s += self.period_s;
        }
        let camera_from_board = self.base_from_camera.inverse() * true_base_from_board;
        let occluded = self.occlusions.iter().any(|(a, b)| (*a..*b).contains(&t_s));
        let texture = if occluded { &self.hidden } else { &self.texture };
        let outcome = render(
            texture,
            &self.intrinsics,
            self.width,
            self.height,
            &camera_from_board,
            &self.effects,
            &mut self.rng,
        )
        .and_then(|img| gray_to_mat(&img))
        .and_then(|m| self.detector.detect(&m));
        self.stats.count(&outcome);
        if let Ok(Detection::Tracked(obs)) = &outcome {
            let m = PoseMeasurement {
                base_from_board: self.base_from_camera * obs.camera_from_board,
                stamp_s: t_s,
            };
            self.in_flight.push_back((t_s + self.latency_s, m));
        }
        if let Err(e) = &outcome {
            tracing::warn!(error = %e, "rendered camera frame failed");
        }
        self.last = Some(outcome.map_err(|e| e.to_string()));
    }

    /// The measurements delivered by session time `t_s`, oldest first.
    pub fn deliver(&mut self, t_s: f64) -> Vec<PoseMeasurement> {
        let mut out = Vec::new();
        while self.in_flight.front().is_some_and(|(at, _)| *at <= t_s) {
            if let Some((_, m)) = self.in_flight.pop_front() {
                out.push(m);
            }
        }
        out
    }
}

/// What the capture thread of an [`OpencvCamera`] reports per frame.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameEvent {
    /// A board pose: the measurement (base frame) and the observation it came from.
    Pose(PoseMeasurement, BoardObservation),
    /// A frame without a pose, stamped at capture (session s).
    NotTracked(f64, NotTracked),
    /// A frame failed (OpenCV error message).
    Failed(String),
    /// The stream ended (end of a video file, or the device was lost).
    Ended,
}

/// A real camera (or video file) on its own thread: it grabs frames as fast as they come,
/// stamps each at capture on the session clock, detects the board and sends the results
/// through a bounded channel (frames are dropped, never queued without bound, when the
/// consumer is slow). Stopped and joined on drop.
pub struct OpencvCamera {
    rx: mpsc::Receiver<FrameEvent>,
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
    stats: CameraStats,
    last_not_tracked: Option<NotTracked>,
    ended: bool,
}

impl std::fmt::Debug for OpencvCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OpencvCamera").field("stats", &self.stats).field("ended", &self.ended).finish()
    }
}

impl OpencvCamera {
    /// Opens `cfg.device` (error [`VisionError::DeviceMissing`] at once if it cannot be opened)
    /// and starts the capture thread; stamps are seconds since `epoch` (the session clock).
    pub fn start(
        cfg: &CameraConfig,
        board: &BoardConfig,
        tracking: &TrackingConfig,
        epoch: Instant,
    ) -> Result<Self, VisionError> {
        let mut cap = open_capture(cfg)?;
        let detector = BoardDetector::new(board, &cfg.intrinsics, tracking)?;
        let base_from_camera = cfg.base_from_camera.isometry();
        let (tx, rx) = mpsc::sync_channel(16);
        let stop = Arc::new(AtomicBool::new(false));
        let stop_thread = Arc::clone(&stop);
        let handle = std::thread::Builder::new()
            .name("camera".into())
            .spawn(move || {
                while !stop_thread.load(Ordering::Relaxed) {
                    let event = match cap.grab() {
                        Ok(true) => {
                            let stamp_s = epoch.elapsed().as_secs_f64();
                            let mut frame = Mat::default();
                            match cap.retrieve(&mut frame, 0) {
                                Ok(true) if !frame.empty() => match detector.detect(&frame) {
                                    Ok(Detection::Tracked(obs)) => FrameEvent::Pose(
                                        PoseMeasurement {
                                            base_from_board: base_from_camera * obs.camera_from_board,
                                            stamp_s,
                                        },
                                        obs,
                                    ),
                                    Ok(Detection::NotTracked(r)) => FrameEvent::NotTracked(stamp_s, r),
                                    Err(e) => FrameEvent::Failed(e.to_string()),
                                },
                                Ok(_) => FrameEvent::Ended,
                                Err(e) => FrameEvent::Failed(e.to_string()),
                            }
                        }
                        Ok(false) => FrameEvent::Ended,
                        Err(e) => FrameEvent::Failed(e.to_string()),
                    };
                    let ended = event == FrameEvent::Ended;
                    if ended {
                        // The end must arrive even when the channel is full.
                        let _ = tx.send(event);
                        break;
                    }
                    match tx.try_send(event) {
                        Ok(()) | Err(mpsc::TrySendError::Full(_)) => {}
                        Err(mpsc::TrySendError::Disconnected(_)) => break,
                    }
                }
            })
            .map_err(|e| VisionError::Config(format!("cannot start the camera thread: {e}")))?;
        Ok(Self {
            rx,
            stop,
            handle: Some(handle),
            stats: CameraStats::default(),
            last_not_tracked: None,
            ended: false,
        })
    }

    /// All events that arrived since the last call, oldest first (non-blocking).
    pub fn events(&mut self) -> Vec<FrameEvent> {
        let mut out = Vec::new();
        while let Ok(e) = self.rx.try_recv() {
            match &e {
                FrameEvent::Pose(..) => {
                    self.stats.frames += 1;
                    self.stats.tracked += 1;
                }
                FrameEvent::NotTracked(_, r) => {
                    self.stats.frames += 1;
                    self.stats.not_tracked += 1;
                    self.last_not_tracked = Some(r.clone());
                }
                FrameEvent::Failed(_) => {
                    self.stats.frames += 1;
                    self.stats.failed += 1;
                }
                FrameEvent::Ended => self.ended = true,
            }
            out.push(e);
        }
        out
    }

    /// The pose measurements that arrived since the last call, oldest first (non-blocking);
    /// frames without a pose are counted in [`OpencvCamera::stats`].
    pub fn deliver(&mut self) -> Vec<PoseMeasurement> {
        self.events()
            .into_iter()
            .filter_map(|e| match e {
                FrameEvent::Pose(m, _) => Some(m),
                _ => None,
            })
            .collect()
    }

    /// Frame counts of the events read so far.
    pub fn stats(&self) -> CameraStats {
        self.stats
    }

    /// Why the last untracked frame had no pose.
    pub fn last_not_tracked(&self) -> Option<&NotTracked> {
        self.last_not_tracked.as_ref()
    }

    /// Whether the stream has ended (video file over or device lost).
    pub fn ended(&self) -> bool {
        self.ended
    }
}

impl Drop for OpencvCamera {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        // Unblock a thread waiting on a full channel: drain it.
        while self.rx.try_recv().is_ok() {}
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
