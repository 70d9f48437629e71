//! The YAML profile: the only configuration of scribe.
//!
//! A profile has one section per part of the system (`robot`, `pen`, `board`, `camera`,
//! `tracking`, `dmp`, `extraction`, `session`). Every key carries its unit in its name or its
//! doc comment; angles are degrees in the file and radians in code. Every section has defaults,
//! so a profile only needs the keys it changes. Unknown keys are errors.
//!
//! Loading errors name the file, line, column and key path, e.g.
//! `profiles/x.yaml:12:5: dmp.alpha_y: must be > 0, got -3`.

mod locate;
mod validate;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use validate::Violation;

/// The default profile (`profiles/sim.yaml`), embedded so that `scribe` works from any folder.
pub const SIM_PROFILE_YAML: &str = include_str!("../../profiles/sim.yaml");
/// Name shown for the embedded default profile.
pub const SIM_PROFILE_NAME: &str = "profiles/sim.yaml (embedded)";

/// Errors while loading a profile.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read.
    #[error("cannot read profile {path}: {source}")]
    Read {
        /// The file that was asked for.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The YAML is malformed, has a wrong type or an unknown key.
    #[error("{file}:{line}:{column}: {key}: {message}")]
    Parse {
        /// File name as given.
        file: String,
        /// One-based line.
        line: usize,
        /// One-based column.
        column: usize,
        /// Dotted key path (`dmp.alpha_y`, `board.markers[2].id`), or `(document)`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// Values parsed but are out of range or inconsistent; one line per problem.
    #[error("{}", .0.iter().map(|v| v.to_string()).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Violation>),
}

/// A pose given in a profile: position in mm and roll/pitch/yaw in degrees
/// (R = Rz(yaw)·Ry(pitch)·Rx(roll), fixed axes). Which frames it maps between is said by the key.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseConfig {
    /// Translation, mm.
    pub position_mm: [f64; 3],
    /// Roll, pitch, yaw, degrees.
    #[serde(default)]
    pub rpy_deg: [f64; 3],
}

impl PoseConfig {
    /// The pose as an isometry (translation in mm).
    pub fn isometry(&self) -> nalgebra::Isometry3<f64> {
        let [r, p, y] = self.rpy_deg.map(f64::to_radians);
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(self.position_mm[0], self.position_mm[1], self.position_mm[2]),
            nalgebra::UnitQuaternion::from_euler_angles(r, p, y),
        )
    }
}

/// The whole profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Profile {
    /// The arm and its controller.
    pub robot: RobotConfig,
    /// The pen on the tool and how it moves when not writing.
    pub pen: PenConfig,
    /// The writing board: writing box, markers, nominal placement.
    pub board: BoardConfig,
    /// The camera that watches the board.
    pub camera: CameraConfig,
    /// Board pose tracking: filtering, prediction, loss handling.
    pub tracking: TrackingConfig,
    /// DMP gains and timing of strokes.
    pub dmp: DmpConfig,
    /// Stroke extraction from a glyph image.
    pub extraction: ExtractionConfig,
    /// The live session.
    pub session: SessionConfig,
}

/// Which arm the session drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RobotKind {
    /// In-process simulated arm (first-order lag), no network.
    Sim,
    /// A real Elite EC controller at `robot.host`.
    EliteEc,
    /// The Elite EC client talking to an in-process loopback emulator of the controller.
    EliteEcEmulated,
}

/// Elite EC model, for the default kinematics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RobotModel {
    /// EC63 (3 kg payload).
    Ec63,
    /// EC66 (6 kg payload), the paper's arm.
    Ec66,
    /// EC612 (12 kg payload).
    Ec612,
}

/// The arm and its controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// `sim`, `elite-ec` or `elite-ec-emulated`.
    pub kind: RobotKind,
    /// Arm model (selects the default DH parameters).
    pub model: RobotModel,
    /// Controller address (IP or host name).
    pub host: String,
    /// JSON-RPC control port (Elite EC: 8055).
    pub control_port: u16,
    /// State monitor port (Elite EC: 8056).
    pub monitor_port: u16,
    /// Control loop rate, Hz (Elite EC: 125, one setpoint every 8 ms).
    pub control_rate_hz: f64,
    /// Timeout for every JSON-RPC call, ms.
    pub rpc_timeout_ms: u64,
    /// Transparent-transmission look-ahead (controller-side smoothing window), ms (10..1000).
    pub tt_lookahead_ms: f64,
    /// Transparent-transmission smoothness gain (0..1).
    pub tt_smoothness: f64,
    /// Ask the controller to answer every streamed point (slower; 0 = no replies).
    pub tt_response_enable: bool,
    /// Joint positions for the approach/retract home, degrees.
    pub home_joints_deg: [f64; 6],
    /// Optional DH parameter override (UR-type 6R): d, a, alpha per joint; mm and degrees.
    pub dh: Option<DhConfig>,
    /// Safety limits checked for every setpoint before it is sent.
    pub limits: LimitsConfig,
}

/// DH parameters of a UR-type 6R arm (standard DH), overriding the model's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhConfig {
    /// Link offsets d_i, mm.
    pub d_mm: [f64; 6],
    /// Link lengths a_i, mm.
    pub a_mm: [f64; 6],
    /// Link twists alpha_i, degrees.
    pub alpha_deg: [f64; 6],
}

/// Safety limits, in the robot base frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsConfig {
    /// Workspace box minimum corner (x, y, z) in base mm; the pen tip must stay inside.
    pub workspace_min_mm: [f64; 3],
    /// Workspace box maximum corner (x, y, z) in base mm.
    pub workspace_max_mm: [f64; 3],
    /// Maximum tool (pen tip) speed, mm/s.
    pub max_tool_speed_mm_s: f64,
    /// Maximum tool acceleration, mm/s².
    pub max_tool_accel_mm_s2: f64,
    /// Maximum change of any joint between two consecutive setpoints, degrees per tick.
    pub max_joint_step_deg: f64,
    /// Joint lower limits, degrees.
    pub joint_min_deg: [f64; 6],
    /// Joint upper limits, degrees.
    pub joint_max_deg: [f64; 6],
}

/// The pen on the tool flange.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PenConfig {
    /// Pen tip in the flange frame (x, y, z), mm (the TCP offset).
    pub tool_offset_mm: [f64; 3],
    /// How far the tip is pressed below the board surface while writing, mm.
    pub pen_down_depth_mm: f64,
    /// Pen-up height above the board surface between strokes, mm.
    pub lift_height_mm: f64,
    /// Height above the board of the approach and retract points, mm.
    pub approach_height_mm: f64,
    /// Speed of approach and retract moves, mm/s.
    pub approach_speed_mm_s: f64,
    /// Speed of pen-up travel between strokes, mm/s.
    pub travel_speed_mm_s: f64,
    /// Duration of lowering or lifting the pen, s.
    pub lift_time_s: f64,
}

/// A marker on the board.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkerConfig {
    /// Marker id in the dictionary.
    pub id: u32,
    /// Marker centre in board mm (x right, y down from the writing-box frame origin).
    pub center_mm: [f64; 2],
}

/// The writing board.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoardConfig {
    /// Writing box top-left corner in board mm.
    pub writing_box_origin_mm: [f64; 2],
    /// Writing box width and height, mm.
    pub writing_box_size_mm: [f64; 2],
    /// Margin kept free inside the writing box around the glyph, mm.
    pub glyph_margin_mm: f64,
    /// Nominal pose of the board in the robot base frame (`base_from_board`): where the board
    /// starts in simulation and where it is assumed to be before tracking has a fix.
    pub base_from_board: PoseConfig,
    /// ArUco dictionary name (OpenCV's, e.g. `DICT_4X4_50`).
    pub marker_dictionary: String,
    /// Marker side length, mm.
    pub marker_size_mm: f64,
    /// Markers on the board and their centres in board mm.
    pub markers: Vec<MarkerConfig>,
}

/// Which camera observes the board.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CameraKind {
    /// Pose measurements synthesised from the simulated board (rate, latency, noise).
    Sim,
    /// Rendered camera images of the simulated board, run through the real detector (feature `opencv`).
    Rendered,
    /// A real camera through OpenCV (feature `opencv`).
    Opencv,
}

/// Pinhole intrinsics, pixels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntrinsicsConfig {
    /// Focal length x, px.
    pub fx_px: f64,
    /// Focal length y, px.
    pub fy_px: f64,
    /// Principal point x, px.
    pub cx_px: f64,
    /// Principal point y, px.
    pub cy_px: f64,
    /// OpenCV distortion coefficients (k1, k2, p1, p2, k3).
    #[serde(default)]
    pub distortion: Vec<f64>,
}

/// The camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// `sim`, `rendered` or `opencv`.
    pub kind: CameraKind,
    /// Device index (`"0"`) or a device or video file path.
    pub device: String,
    /// Image width, px.
    pub width_px: u32,
    /// Image height, px.
    pub height_px: u32,
    /// Frame rate, frames/s.
    pub fps: f64,
    /// Capture-to-estimate latency, ms (simulated, or assumed for a real camera).
    pub latency_ms: f64,
    /// Pinhole intrinsics.
    pub intrinsics: IntrinsicsConfig,
    /// Camera pose in the robot base frame (`base_from_camera`), from hand-eye calibration.
    pub base_from_camera: PoseConfig,
    /// Simulated pose noise, translation standard deviation, mm.
    pub sim_noise_mm: f64,
    /// Simulated pose noise, rotation standard deviation, degrees.
    pub sim_noise_deg: f64,
}

/// Pose filter of the tracker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterKind {
    /// Raw measurements (velocity from the last two).
    None,
    /// Alpha-beta filter on position and angle.
    AlphaBeta,
    /// A bank of constant-velocity Kalman filters (still and moving), weighted by how well each
    /// predicts the measurements (`board::multi_model`).
    MultiModel,
}

/// Board tracking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackingConfig {
    /// `none`, `alpha-beta` or `multi-model`.
    pub filter: FilterKind,
    /// Alpha-beta position gain (0..1].
    pub alpha: f64,
    /// Alpha-beta velocity gain (0..2).
    pub beta: f64,
    /// Predict the estimate to the command time (velocity decaying with `velocity_decay_ms`).
    pub predict: bool,
    /// No fresh estimate for this long = tracking lost (pen lifts, session holds), ms.
    pub loss_timeout_ms: f64,
    /// Board translation faster than this = hold, mm/s.
    pub max_board_speed_mm_s: f64,
    /// Board rotation faster than this = hold, degrees/s.
    pub max_board_rate_deg_s: f64,
    /// Highest accepted marker reprojection error, px.
    pub max_reprojection_px: f64,
    /// Fewest markers for a pose.
    pub min_markers: u32,
    /// Adaptive memory of the alpha-beta filter, frames: while the board is still, the gains
    /// shrink frame by frame (growing-memory least squares) down to those of this many frames;
    /// a maneuver restarts them at `alpha`, `beta`. 0 = fixed gains `alpha`, `beta`.
    pub still_memory_frames: u32,
    /// A residual beyond this many expected noise sigmas (translation or rotation), or a mean
    /// residual of the last 4 frames beyond this many sigmas of such a mean, is a maneuver: the
    /// filter's gains restart at `alpha`, `beta`.
    pub maneuver_sigma: f64,
    /// The board counts as still (the adaptive memory may grow) below this estimated speed, mm/s.
    pub still_speed_mm_s: f64,
    /// The board counts as still below this estimated rotation rate, degrees/s.
    pub still_rate_deg_s: f64,
    /// Bandwidth of the critically damped smoother between the (predicted) estimate and the
    /// setpoints, Hz: spreads each camera correction over several ticks so the pen's
    /// acceleration stays within the limits; its lag (1/(π·f)) is added to the prediction. The
    /// acceleration it adds to the pen tip is capped at half `robot.limits.max_tool_accel_mm_s2`
    /// (a sharp correction is spread out rather than tripping the limit).
    pub smoothing_hz: f64,
    /// Expected measurement noise of a board pose, translation (1 sigma per axis), mm.
    pub expected_noise_mm: f64,
    /// Expected measurement noise of a board pose, rotation (1 sigma per axis), degrees.
    pub expected_noise_deg: f64,
    /// `multi-model` filter: process noise of each model, translation (spectral density of the
    /// white acceleration), mm²/s³; one entry per model, e.g. `[still, moving]`.
    pub process_noise_mm2_s3: Vec<f64>,
    /// `multi-model` filter: process noise of each model, rotation, degrees²/s³ (as many entries
    /// as `process_noise_mm2_s3`).
    pub process_noise_deg2_s3: Vec<f64>,
    /// `multi-model` filter: probability per camera frame that the board switches model.
    pub switch_probability: f64,
    /// Spread each new estimate's correction over this long, ms (0 = apply it at once; the
    /// smoother spreads it).
    pub blend_ms: f64,
    /// The prediction to the command time assumes the board's velocity decays with this time
    /// constant, ms (a person's push ends rather than going on); 0 = constant velocity.
    pub velocity_decay_ms: f64,
    /// Measure the arm's delay (setpoint → joints there) from its feedback while it writes and
    /// predict the board that far ahead, instead of the delay the arm's model gives (used until
    /// the arm has moved enough to measure it).
    pub measure_arm_delay: bool,
}

/// DMP integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Classical 4th-order Runge-Kutta (default).
    Rk4,
    /// Semi-implicit Euler.
    Euler,
}

/// How a stroke demo is timed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Timing {
    /// Minimum-jerk progress along the path at the mean writing speed.
    MinJerk,
    /// Speed follows the stroke width (slower where the ink is wider), with smooth start and stop.
    Width,
}

/// DMP gains and stroke timing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DmpConfig {
    /// Spring gain α_y (1/s · τ).
    pub alpha_y: f64,
    /// Damper ratio β_y (critical damping: α_y/4).
    pub beta_y: f64,
    /// Phase decay α_x (−ln 0.01 ≈ 4.605: phase at 1 % at the end of the demo).
    pub alpha_x: f64,
    /// Basis functions per axis.
    pub basis_count: usize,
    /// Height at which neighbouring basis functions intersect (0..1).
    pub width_overlap: f64,
    /// Ridge term of the fit, relative to the largest diagonal entry.
    pub ridge: f64,
    /// `rk4` or `euler`.
    pub integrator: Integrator,
    /// Mean pen speed while writing, mm/s.
    pub writing_speed_mm_s: f64,
    /// `min-jerk` or `width`.
    pub timing: Timing,
    /// Demo resampling step along the path, mm.
    pub sample_step_mm: f64,
    /// Phase-stopping gain α_px (1/mm²); 0 disables phase stopping.
    pub phase_stop_gain: f64,
}

/// Binarization method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ThresholdMode {
    /// Global Otsu threshold.
    Otsu,
    /// Local mean threshold (uneven light, photographs).
    Adaptive,
    /// Fixed gray level `fixed_threshold`.
    Fixed,
}

/// Stroke extraction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExtractionConfig {
    /// `otsu`, `adaptive` or `fixed`.
    pub threshold: ThresholdMode,
    /// Gray level (0..255) for `fixed`: darker is ink.
    pub fixed_threshold: u8,
    /// Window side of the adaptive threshold, px (odd).
    pub adaptive_window_px: u32,
    /// Adaptive threshold offset below the local mean, gray levels.
    pub adaptive_offset: f64,
    /// Largest accepted image, pixels (width × height).
    pub max_pixels: u64,
    /// The glyph is scaled so its longer side is this many pixels before thinning, px.
    pub work_size_px: u32,
    /// Margin kept around the cropped glyph, px (at work size).
    pub crop_margin_px: u32,
    /// Ink blobs smaller than this are specks and removed, px² (at work size).
    pub speck_area_px: u32,
    /// Holes smaller than this are pinholes and filled, px² (at work size).
    pub pinhole_area_px: u32,
    /// Set a glyph turned counter-clockwise by more than 2° upright before thinning (its skew is
    /// estimated from the horizontal and vertical stroke edges; output points stay in input px).
    pub deskew: bool,
    /// Branches shorter than this times the stroke width are spurs, pruned.
    pub spur_length_ratio: f64,
    /// Junction pixels closer than this times the stroke width are one junction.
    pub junction_merge_ratio: f64,
    /// A basic stroke shorter than this fraction of the median length may be a hook.
    pub hook_ratio: f64,
    /// Ends closer than this times the stroke width "coincide" when joining, px ratio.
    pub join_distance_ratio: f64,
    /// Largest turn between two basic strokes joined as a turning stroke (折), degrees.
    pub join_max_turn_deg: f64,
    /// Apply the standard stroke-order rules beyond top-to-bottom, left-to-right.
    pub order_rules: bool,
}

/// Generalisation mode of the live loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SessionMode {
    /// DMP integrated in board coordinates, mapped through the current board pose (default).
    Board,
    /// The paper's eqs 6–9: goal/start moved by R, t and forcing term by s·R, in the base frame.
    Paper,
}

/// Simulated disturbance of the board ("the human").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DisturbanceKind {
    /// The board stays put.
    None,
    /// Rotations about the pen tip, random speed and direction.
    Rotate,
    /// Random translations.
    Translate,
    /// As in the paper: rotations during some strokes, moves during others.
    Paper,
    /// Board poses replayed from `session.disturbance_file`.
    Replay,
}

/// The live session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SessionConfig {
    /// `board` or `paper`.
    pub mode: SessionMode,
    /// Disturbance script of the simulated board.
    pub disturbance: DisturbanceKind,
    /// Board pose file (JSON lines) for `disturbance: replay`.
    pub disturbance_file: Option<PathBuf>,
    /// Largest rotation speed of the scripted human, degrees/s.
    pub disturbance_max_rate_deg_s: f64,
    /// Largest translation speed of the scripted human, mm/s.
    pub disturbance_max_speed_mm_s: f64,
    /// Random seed of the simulation.
    pub seed: u64,
    /// Folder for session logs, reports and the log file.
    pub record_dir: PathBuf,
    /// Resume automatically after a hold once tracking is back.
    pub auto_resume: bool,
    /// Time constant of the in-process simulated arm's first-order lag (`robot.kind: sim`), ms.
    pub sim_arm_lag_ms: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            kind: RobotKind::EliteEcEmulated,
            model: RobotModel::Ec66,
            host: "127.0.0.1".into(),
            control_port: 8055,
            monitor_port: 8056,
            control_rate_hz: 125.0,
            rpc_timeout_ms: 500,
            tt_lookahead_ms: 24.0,
            tt_smoothness: 0.1,
            tt_response_enable: false,
            home_joints_deg: [0.0, -90.0, 90.0, -90.0, -90.0, 0.0],
            dh: None,
            limits: LimitsConfig::default(),
        }
    }
}

impl Default for LimitsConfig {
    fn default() -> Self {
        Self {
            workspace_min_mm: [-700.0, -700.0, -50.0],
            workspace_max_mm: [700.0, 700.0, 700.0],
            max_tool_speed_mm_s: 400.0,
            max_tool_accel_mm_s2: 5000.0,
            max_joint_step_deg: 1.5,
            joint_min_deg: [-360.0, -360.0, -165.0, -360.0, -360.0, -360.0],
            joint_max_deg: [360.0, 360.0, 165.0, 360.0, 360.0, 360.0],
        }
    }
}

impl Default for PenConfig {
    fn default() -> Self {
        Self {
            tool_offset_mm: [0.0, 0.0, 150.0],
            pen_down_depth_mm: 0.5,
            lift_height_mm: 8.0,
            approach_height_mm: 40.0,
            approach_speed_mm_s: 60.0,
            travel_speed_mm_s: 80.0,
            lift_time_s: 0.25,
        }
    }
}

impl Default for BoardConfig {
    fn default() -> Self {
        Self {
            writing_box_origin_mm: [0.0, 0.0],
            writing_box_size_mm: [80.0, 80.0],
            glyph_margin_mm: 5.0,
            base_from_board: PoseConfig { position_mm: [-40.0, -480.0, 50.0], rpy_deg: [180.0, 0.0, 0.0] },
            marker_dictionary: "DICT_4X4_50".into(),
            marker_size_mm: 30.0,
            markers: vec![
                MarkerConfig { id: 0, center_mm: [-25.0, -25.0] },
                MarkerConfig { id: 1, center_mm: [105.0, -25.0] },
                MarkerConfig { id: 2, center_mm: [105.0, 105.0] },
                MarkerConfig { id: 3, center_mm: [-25.0, 105.0] },
            ],
        }
    }
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            kind: CameraKind::Sim,
            device: "0".into(),
            width_px: 640,
            height_px: 480,
            fps: 30.0,
            latency_ms: 40.0,
            intrinsics: IntrinsicsConfig {
                fx_px: 615.0,
                fy_px: 615.0,
                cx_px: 320.0,
                cy_px: 240.0,
                distortion: vec![0.0; 5],
            },
            base_from_camera: PoseConfig { position_mm: [0.0, -480.0, 700.0], rpy_deg: [180.0, 0.0, 0.0] },
            sim_noise_mm: 0.2,
            sim_noise_deg: 0.1,
        }
    }
}

impl Default for TrackingConfig {
    fn default() -> Self {
        Self {
            filter: FilterKind::MultiModel,
            alpha: 0.85,
            beta: 0.5,
            predict: true,
            loss_timeout_ms: 250.0,
            max_board_speed_mm_s: 150.0,
            max_board_rate_deg_s: 90.0,
            max_reprojection_px: 2.0,
            min_markers: 2,
            still_memory_frames: 40,
            maneuver_sigma: 3.0,
            smoothing_hz: 15.0,
            still_speed_mm_s: 10.0,
            still_rate_deg_s: 5.0,
            expected_noise_mm: 0.2,
            expected_noise_deg: 0.1,
            process_noise_mm2_s3: vec![0.003, 500.0],
            process_noise_deg2_s3: vec![0.001, 100.0],
            switch_probability: 0.005,
            blend_ms: 0.0,
            velocity_decay_ms: 300.0,
            measure_arm_delay: true,
        }
    }
}

impl Default for DmpConfig {
    fn default() -> Self {
        Self {
            alpha_y: 25.0,
            beta_y: 6.25,
            alpha_x: -(0.01f64.ln()),
            basis_count: 50,
            width_overlap: 0.8,
            ridge: 1e-10,
            integrator: Integrator::Rk4,
            writing_speed_mm_s: 40.0,
            timing: Timing::MinJerk,
            sample_step_mm: 0.5,
            phase_stop_gain: 0.0,
        }
    }
}

impl Default for ExtractionConfig {
    fn default() -> Self {
        Self {
            threshold: ThresholdMode::Otsu,
            fixed_threshold: 128,
            adaptive_window_px: 31,
            adaptive_offset: 10.0,
            max_pixels: 40_000_000,
            work_size_px: 256,
            crop_margin_px: 8,
            speck_area_px: 12,
            pinhole_area_px: 12,
            deskew: true,
            spur_length_ratio: 1.2,
            junction_merge_ratio: 1.0,
            hook_ratio: 0.3,
            join_distance_ratio: 1.0,
            join_max_turn_deg: 135.0,
            order_rules: true,
        }
    }
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            mode: SessionMode::Board,
            disturbance: DisturbanceKind::Paper,
            disturbance_file: None,
            disturbance_max_rate_deg_s: 30.0,
            disturbance_max_speed_mm_s: 50.0,
            seed: 1,
            record_dir: PathBuf::from("runs"),
            auto_resume: true,
            sim_arm_lag_ms: 8.0,
        }
    }
}

impl Profile {
    /// Parses and validates a profile from YAML text; `file` is the name used in messages.
    pub fn from_yaml_str(text: &str, file: &str) -> Result<Self, ProfileError> {
        let de = serde_yaml::Deserializer::from_str(text);
        let profile: Profile = match serde_path_to_error::deserialize(de) {
            Ok(p) => p,
            Err(err) => return Err(parse_error(text, file, err)),
        };
        let violations = profile.validate();
        if violations.is_empty() {
            Ok(profile)
        } else {
            let index = locate::KeyIndex::build(text);
            Err(ProfileError::Invalid(
                violations
                    .into_iter()
                    .map(|mut v| {
                        v.file = file.to_string();
                        (v.line, v.column) = index.find(&v.key).unwrap_or((1, 1));
                        v
                    })
                    .collect(),
            ))
        }
    }

    /// Reads, parses and validates a profile file.
    pub fn load(path: &Path) -> Result<Self, ProfileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ProfileError::Read { path: path.to_path_buf(), source })?;
        Self::from_yaml_str(&text, &path.display().to_string())
    }

    /// The embedded default profile (`profiles/sim.yaml`).
    pub fn sim() -> Self {
        // The embedded file is checked by a unit test; fall back to the defaults it restates.
        Self::from_yaml_str(SIM_PROFILE_YAML, SIM_PROFILE_NAME).unwrap_or_default()
    }

    /// The resolved profile (all defaults filled in) as YAML.
    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise profile: {e}\n"))
    }

    /// Range and consistency checks; an empty list means valid.
    pub fn validate(&self) -> Vec<Violation> {
        validate::validate(self)
    }

    /// Control period of the arm, s.
    pub fn control_period_s(&self) -> f64 {
        1.0 / self.robot.control_rate_hz
    }
}

fn parse_error(text: &str, file: &str, err: serde_path_to_error::Error<serde_yaml::Error>) -> ProfileError {
    let key = locate::path_string(err.path());
    let inner = err.inner();
    let (line, column) = match inner.location() {
        Some(loc) => (loc.line(), loc.column()),
        None => locate::KeyIndex::build(text).find(&key).unwrap_or((1, 1)),
    };
    // serde_yaml appends " at line L column C" to some messages; the prefix already says it.
    let mut message = inner.to_string();
    if let Some(cut) = message.find(" at line ") {
        message.truncate(cut);
    }
    // serde_yaml also starts some messages with the key path; the prefix already says it.
    if let Some(rest) = message.strip_prefix(&format!("{key}: ")) {
        message = rest.to_string();
    }
    let key = if key.is_empty() || key == "." { "(document)".to_string() } else { key };
    ProfileError::Parse { file: file.to_string(), line, column, key, message }
}

#[cfg(test)]
mod tests;
