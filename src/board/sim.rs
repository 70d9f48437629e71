//! The simulated board and camera: the board's true pose driven by a seeded disturbance script
//! (the "human" of the paper's experiment), a simulated camera with frame rate, latency and pose
//! noise, and the tracker task that turns camera frames into published [`BoardEstimate`]s.
//!
//! Frames: poses are `base_from_board` (mm). The rotations of the script turn the board about its
//! own normal (board z, into the board) through the pen tip, as a person would; translations
//! move it in its own plane. Times are session-clock seconds.

use std::collections::VecDeque;
use std::io::BufRead;
use std::path::Path;

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::pose::{BoardEstimate, PoseFilter, PoseMeasurement};
use crate::profile::{CameraConfig, DisturbanceKind, SessionConfig};

/// Errors of the board simulation.
#[derive(Debug, thiserror::Error)]
pub enum BoardSimError {
    /// The replay file cannot be read.
    #[error("cannot read board replay file {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A line of the replay file is not a board pose.
    #[error(
        "{path}:{line}: not a board pose line ({message}); expected JSON with `t_s` and `base_from_board` (or `true_base_from_board`)"
    )]
    Parse {
        /// The file.
        path: String,
        /// One-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The replay file holds no pose.
    #[error("board replay file {0} holds no pose")]
    Empty(String),
    /// `replay` was chosen without a file.
    #[error("session.disturbance is replay but no session.disturbance_file is given")]
    NoFile,
}

/// What the simulation knows about the writer at a step: it decides what the script does.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WriterContext {
    /// Pen tip in the base frame, mm (the pivot of rotations), if known.
    pub pen_tip_base_mm: Option<Point3<f64>>,
    /// The stroke being written (pen down), if any.
    pub stroke: Option<usize>,
}

/// One smooth push of the scripted human: a velocity bump sin²(π τ / T) over `duration_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Gesture {
    start_s: f64,
    duration_s: f64,
    /// Peak rotation rate about the board normal, rad/s (signed).
    peak_rate_rad_s: f64,
    /// Peak in-plane velocity, board x/y, mm/s.
    peak_velocity_board_mm_s: [f64; 2],
}

impl Gesture {
    fn shape(&self, t_s: f64) -> f64 {
        let tau = (t_s - self.start_s) / self.duration_s;
        if (0.0..=1.0).contains(&tau) { (std::f64::consts::PI * tau).sin().powi(2) } else { 0.0 }
    }
}

/// Which kind of motion a gesture makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Motion {
    Rotate,
    Translate,
}

/// The disturbance script: when the human rotates or moves the board, and how fast.
#[derive(Debug, Clone)]
struct Script {
    kind: DisturbanceKind,
    max_rate_rad_s: f64,
    max_speed_mm_s: f64,
    rng: fastrand::Rng,
    current: Option<(Gesture, Motion)>,
}

impl Script {
    fn motion_for(&self, ctx: &WriterContext) -> Option<Motion> {
        match self.kind {
            DisturbanceKind::None | DisturbanceKind::Replay => None,
            DisturbanceKind::Rotate => ctx.stroke.map(|_| Motion::Rotate),
            DisturbanceKind::Translate => ctx.stroke.map(|_| Motion::Translate),
            // As in the paper's Fig. 14: rotations while some strokes are written, moves during others.
            DisturbanceKind::Paper => {
                ctx.stroke.map(|i| if i % 2 == 0 { Motion::Rotate } else { Motion::Translate })
            }
        }
    }

    /// The gesture in force at `t_s` (starting a new one when the last has ended).
    fn gesture(&mut self, t_s: f64, ctx: &WriterContext) -> Option<(Gesture, Motion)> {
        if let Some((g, m)) = self.current
            && t_s <= g.start_s + g.duration_s
        {
            return Some((g, m));
        }
        self.current = None;
        let motion = self.motion_for(ctx)?;
        let duration_s = 0.6 + 0.9 * self.rng.f64();
        let fraction = 0.4 + 0.6 * self.rng.f64();
        let g = match motion {
            Motion::Rotate => {
                let sign = if self.rng.bool() { 1.0 } else { -1.0 };
                Gesture {
                    start_s: t_s,
                    duration_s,
                    peak_rate_rad_s: sign * fraction * self.max_rate_rad_s,
                    peak_velocity_board_mm_s: [0.0, 0.0],
                }
            }
            Motion::Translate => {
                let dir = self.rng.f64() * std::f64::consts::TAU;
                let speed = fraction * self.max_speed_mm_s;
                Gesture {
                    start_s: t_s,
                    duration_s,
                    peak_rate_rad_s: 0.0,
                    peak_velocity_board_mm_s: [speed * dir.cos(), speed * dir.sin()],
                }
            }
        };
        self.current = Some((g, motion));
        self.current
    }
}

/// Board poses replayed from a file, interpolated in time.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayTrack {
    samples: Vec<(f64, Isometry3<f64>)>,
}

#[derive(Deserialize)]
struct ReplayLine {
    t_s: f64,
    #[serde(alias = "true_base_from_board")]
    base_from_board: Option<Isometry3<f64>>,
}

impl ReplayTrack {
    /// Reads JSON lines with `t_s` and `base_from_board` (a session log's tick lines, with
    /// `true_base_from_board`, work too; lines without a pose are skipped).
    pub fn load(path: &Path) -> Result<Self, BoardSimError> {
        let name = path.display().to_string();
        let file =
            std::fs::File::open(path).map_err(|source| BoardSimError::Read { path: name.clone(), source })?;
        let mut samples = Vec::new();
        for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
            let line = line.map_err(|source| BoardSimError::Read { path: name.clone(), source })?;
            if line.trim().is_empty() {
                continue;
            }
            let parsed: ReplayLine = serde_json::from_str(&line).map_err(|e| BoardSimError::Parse {
                path: name.clone(),
                line: i + 1,
                message: e.to_string(),
            })?;
            if let Some(pose) = parsed.base_from_board
                && parsed.t_s.is_finite()
                && samples.last().is_none_or(|(t, _)| parsed.t_s > *t)
            {
                samples.push((parsed.t_s, pose));
            }
        }
        if samples.is_empty() {
            return Err(BoardSimError::Empty(name));
        }
        Ok(Self { samples })
    }

    /// The pose at `t_s` (held before the first and after the last sample).
    pub fn pose_at(&self, t_s: f64) -> Isometry3<f64> {
        let i = self.samples.partition_point(|(t, _)| *t <= t_s);
        if i == 0 {
            return self.samples[0].1;
        }
        if i >= self.samples.len() {
            return self.samples[self.samples.len() - 1].1;
        }
        let (t0, a) = self.samples[i - 1];
        let (t1, b) = self.samples[i];
        a.lerp_slerp(&b, (t_s - t0) / (t1 - t0))
    }
}

/// The simulated board: its true pose in the base frame and its true velocity.
#[derive(Debug, Clone)]
pub struct BoardSim {
    base_from_board: Isometry3<f64>,
    /// Base-frame velocity of the board origin, mm/s.
    linear_velocity_mm_s: Vector3<f64>,
    /// Base-frame rotation rate, rad/s.
    angular_velocity_rad_s: Vector3<f64>,
    script: Script,
    replay: Option<ReplayTrack>,
    t_s: f64,
}

impl BoardSim {
    /// A board starting at `start` (normally `board.base_from_board`), moved by the profile's
    /// disturbance script with the profile's seed.
    pub fn new(start: Isometry3<f64>, cfg: &SessionConfig) -> Result<Self, BoardSimError> {
        let replay = match cfg.disturbance {
            DisturbanceKind::Replay => {
                let path = cfg.disturbance_file.as_deref().ok_or(BoardSimError::NoFile)?;
                Some(ReplayTrack::load(path)?)
            }
            _ => None,
        };
        let start = replay.as_ref().map_or(start, |r| r.pose_at(0.0));
        Ok(Self {
            base_from_board: start,
            linear_velocity_mm_s: Vector3::zeros(),
            angular_velocity_rad_s: Vector3::zeros(),
            script: Script {
                kind: cfg.disturbance,
                max_rate_rad_s: cfg.disturbance_max_rate_deg_s.to_radians(),
                max_speed_mm_s: cfg.disturbance_max_speed_mm_s,
                rng: fastrand::Rng::with_seed(cfg.seed ^ 0x5eed_b0a2d),
                current: None,
            },
            replay,
            t_s: 0.0,
        })
    }

    /// The true pose now (session time [`BoardSim::time_s`]).
    pub fn base_from_board(&self) -> Isometry3<f64> {
        self.base_from_board
    }

    /// Session time of the last step, s.
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// The true state as an estimate (what perfect tracking would publish).
    pub fn truth(&self) -> BoardEstimate {
        BoardEstimate {
            base_from_board: self.base_from_board,
            linear_velocity_mm_s: self.linear_velocity_mm_s,
            angular_velocity_rad_s: self.angular_velocity_rad_s,
            stamp_s: self.t_s,
            tracked: true,
        }
    }

    /// Moves the board to session time `t_s` (a no-op if `t_s` is not later than the last step).
    pub fn step_to(&mut self, t_s: f64, ctx: &WriterContext) {
        let dt = t_s - self.t_s;
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        if let Some(replay) = &self.replay {
            let next = replay.pose_at(t_s);
            (self.linear_velocity_mm_s, self.angular_velocity_rad_s) =
                super::pose::twist_between(&self.base_from_board, &next, dt);
            self.base_from_board = next;
            self.t_s = t_s;
            return;
        }
        // Midpoint velocity of the gesture over the step.
        let mid = 0.5 * (self.t_s + t_s);
        let Some((g, motion)) = self.script.gesture(mid, ctx) else {
            self.linear_velocity_mm_s = Vector3::zeros();
            self.angular_velocity_rad_s = Vector3::zeros();
            self.t_s = t_s;
            return;
        };
        let k = g.shape(mid);
        let normal: Unit<Vector3<f64>> = Unit::new_normalize(self.base_from_board.rotation * Vector3::z());
        let origin = self.base_from_board.translation.vector;
        let (v, w) = match motion {
            Motion::Rotate => {
                let pivot = ctx.pen_tip_base_mm.map_or(origin, |p| p.coords);
                let w = normal.into_inner() * (g.peak_rate_rad_s * k);
                // Velocity of the board origin under rotation about the pivot.
                (w.cross(&(origin - pivot)), w)
            }
            Motion::Translate => {
                let [vx, vy] = g.peak_velocity_board_mm_s;
                (self.base_from_board.rotation * Vector3::new(vx * k, vy * k, 0.0), Vector3::zeros())
            }
        };
        let q = UnitQuaternion::from_scaled_axis(w * dt);
        let pivot = match (motion, ctx.pen_tip_base_mm) {
            (Motion::Rotate, Some(p)) => p.coords,
            _ => origin,
        };
        let new_origin = pivot
            + q * (origin - pivot)
            + if motion == Motion::Translate { v * dt } else { Vector3::zeros() };
        self.base_from_board =
            Isometry3::from_parts(Translation3::from(new_origin), q * self.base_from_board.rotation);
        // Stamped with the new pose: under a rotation the origin's velocity has turned with it.
        self.linear_velocity_mm_s = if motion == Motion::Rotate { q * v } else { v };
        self.angular_velocity_rad_s = w;
        self.t_s = t_s;
    }
}

/// Normal deviates (Box-Muller) from a seeded generator.
fn gaussian(rng: &mut fastrand::Rng) -> f64 {
    let u1 = rng.f64().max(f64::MIN_POSITIVE);
    let u2 = rng.f64();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The simulated camera: frames at `camera.fps`, each delivered `camera.latency_ms` after it was
/// taken, with Gaussian pose noise (`sim_noise_mm` per axis, `sim_noise_deg` per rotation axis).
#[derive(Debug, Clone)]
pub struct SimCamera {
    period_s: f64,
    latency_s: f64,
    noise_mm: f64,
    noise_rad: f64,
    rng: fastrand::Rng,
    next_frame_s: f64,
    in_flight: VecDeque<(f64, PoseMeasurement)>,
    /// Intervals (session s) in which the markers are hidden: no frame yields a pose.
    occlusions: Vec<(f64, f64)>,
}

impl SimCamera {
    /// A camera from the profile's `camera` section, seeded.
    pub fn new(cfg: &CameraConfig, seed: u64) -> Self {
        Self {
            period_s: 1.0 / cfg.fps,
            latency_s: cfg.latency_ms / 1000.0,
            noise_mm: cfg.sim_noise_mm,
            noise_rad: cfg.sim_noise_deg.to_radians(),
            rng: fastrand::Rng::with_seed(seed ^ 0x00ca_3e1a),
            next_frame_s: 0.0,
            in_flight: VecDeque::new(),
            occlusions: Vec::new(),
        }
    }

    /// Hides the markers between `from_s` and `to_s` (session time): tracking-loss tests and demos.
    pub fn add_occlusion(&mut self, from_s: f64, to_s: f64) {
        self.occlusions.push((from_s, to_s));
    }

    /// Session time of the next frame, s.
    pub fn next_frame_s(&self) -> f64 {
        self.next_frame_s
    }

    /// Session time of the next delivery, if a frame is in flight, s.
    pub fn next_delivery_s(&self) -> Option<f64> {
        self.in_flight.front().map(|(t, _)| *t)
    }

    /// Takes the frame due at or before `t_s` of the board at `true_pose` (call when
    /// `t_s >= next_frame_s()`); the measurement is stamped `t_s` and delivered after the latency.
    pub fn capture(&mut self, t_s: f64, true_pose: &Isometry3<f64>) {
        if t_s < self.next_frame_s {
            return;
        }
        while self.next_frame_s <= t_s {
            self.next_frame_s += self.period_s;
        }
        if self.occlusions.iter().any(|(a, b)| (*a..*b).contains(&t_s)) {
            return;
        }
        let dt = Vector3::new(gaussian(&mut self.rng), gaussian(&mut self.rng), gaussian(&mut self.rng))
            * self.noise_mm;
        let dr = Vector3::new(gaussian(&mut self.rng), gaussian(&mut self.rng), gaussian(&mut self.rng))
            * self.noise_rad;
        let noisy = Isometry3::from_parts(
            Translation3::from(true_pose.translation.vector + dt),
            UnitQuaternion::from_scaled_axis(dr) * true_pose.rotation,
        );
        self.in_flight
            .push_back((t_s + self.latency_s, PoseMeasurement { base_from_board: noisy, stamp_s: t_s }));
    }

    /// The measurements delivered by session time `t_s`, oldest first.
    pub fn deliver(&mut self, t_s: f64) -> Vec<PoseMeasurement> {
        let mut out = Vec::new();
        while let Some((at, _)) = self.in_flight.front() {
            if *at > t_s {
                break;
            }
            if let Some((_, m)) = self.in_flight.pop_front() {
                out.push(m);
            }
        }
        out
    }
}

/// The tracker: the camera's measurements through the pose filter. Shared by the live tracker
/// task and the simulated-clock runner.
#[derive(Debug, Clone)]
pub struct Tracker {
    filter: PoseFilter,
    nominal: Isometry3<f64>,
    /// A gap between measurements longer than this restarts the track, s (`loss_timeout_ms`).
    restart_after_s: f64,
}

impl Tracker {
    /// A tracker with the profile's filter; `nominal` is published until the first fix.
    pub fn new(cfg: &crate::profile::TrackingConfig, nominal: Isometry3<f64>) -> Self {
        Self { filter: PoseFilter::new(cfg), nominal, restart_after_s: cfg.loss_timeout_ms / 1000.0 }
    }

    /// Folds in a measurement. After a gap longer than the loss timeout (tracking was lost) the
    /// track restarts from this measurement: the velocity from before the gap says nothing of
    /// where the board went meanwhile.
    pub fn update(&mut self, m: &PoseMeasurement) {
        if self.filter.estimate().is_some_and(|e| m.stamp_s - e.stamp_s > self.restart_after_s) {
            self.filter.reset();
        }
        self.filter.update(m);
    }

    /// The estimate to publish (untracked nominal pose before the first fix).
    pub fn estimate(&self) -> BoardEstimate {
        self.filter.estimate().unwrap_or_else(|| BoardEstimate::untracked(self.nominal, 0.0))
    }
}

/// The true board as published by the live simulation to the camera and the recorder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrueBoard {
    /// The true state (pose, velocity, time).
    pub state: BoardEstimate,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::Profile;

    fn sim(kind: DisturbanceKind) -> BoardSim {
        let p = Profile::default();
        let cfg = SessionConfig { disturbance: kind, ..p.session.clone() };
        BoardSim::new(p.board.base_from_board.isometry(), &cfg).unwrap()
    }

    #[test]
    fn a_track_restarts_after_a_gap_longer_than_the_loss_timeout() {
        let cfg = crate::profile::TrackingConfig::default();
        let mut tr = Tracker::new(&cfg, Isometry3::identity());
        // 30 mm/s along x for 2 s, then the markers are hidden for 1 s while the board stops.
        for i in 0..60 {
            let t = i as f64 / 30.0;
            tr.update(&PoseMeasurement {
                base_from_board: Isometry3::translation(30.0 * t, 0.0, 0.0),
                stamp_s: t,
            });
        }
        assert!(tr.estimate().linear_velocity_mm_s.x > 20.0);
        let back = PoseMeasurement { base_from_board: Isometry3::translation(60.0, 0.0, 0.0), stamp_s: 3.0 };
        tr.update(&back);
        let e = tr.estimate();
        // A fresh track at the new pose, at rest: not a 30 mm/s velocity carried across the gap.
        assert!((e.base_from_board.translation.vector.x - 60.0).abs() < 1e-9, "{e:?}");
        assert_eq!(e.linear_velocity_mm_s, Vector3::zeros());
    }

    #[test]
    fn rotate_keeps_the_pen_tip_fixed_and_respects_the_rate_limit() {
        let mut b = sim(DisturbanceKind::Rotate);
        let start = b.base_from_board();
        let tip_board = Point3::new(40.0, 40.0, 0.0);
        let tip = start * tip_board;
        let ctx = WriterContext { pen_tip_base_mm: Some(tip), stroke: Some(0) };
        let mut max_rate: f64 = 0.0;
        for i in 1..=2000 {
            b.step_to(i as f64 * 0.002, &ctx);
            max_rate = max_rate.max(b.truth().rate_deg_s());
        }
        assert!(b.base_from_board().rotation.angle_to(&start.rotation) > 0.01, "the board did rotate");
        let tip_now = b.base_from_board().inverse() * tip;
        assert!((tip_now - tip_board).norm() < 1e-6, "the pivot stays under the pen: {tip_now}");
        assert!(max_rate <= 30.0 + 1e-9 && max_rate > 5.0, "{max_rate}");
    }

    #[test]
    fn translate_stays_in_plane_and_none_stays_put() {
        let mut b = sim(DisturbanceKind::Translate);
        let start = b.base_from_board();
        let ctx = WriterContext { pen_tip_base_mm: None, stroke: Some(1) };
        let mut max_speed: f64 = 0.0;
        for i in 1..=2000 {
            b.step_to(i as f64 * 0.002, &ctx);
            max_speed = max_speed.max(b.truth().speed_mm_s());
        }
        let d = start.inverse() * b.base_from_board();
        assert!(d.translation.vector.norm() > 1.0);
        assert!(d.translation.vector.z.abs() < 1e-9 && d.rotation.angle() < 1e-12);
        assert!(max_speed <= 50.0 + 1e-9, "{max_speed}");
        let mut n = sim(DisturbanceKind::None);
        n.step_to(1.0, &ctx);
        assert_eq!(n.base_from_board(), start);
    }

    #[test]
    fn same_seed_same_motion() {
        let run = || {
            let mut b = sim(DisturbanceKind::Paper);
            for i in 1..=1000 {
                b.step_to(i as f64 * 0.004, &WriterContext { pen_tip_base_mm: None, stroke: Some(i / 300) });
            }
            b.base_from_board()
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn camera_has_rate_latency_and_occlusion() {
        let cfg = CameraConfig { sim_noise_mm: 0.0, sim_noise_deg: 0.0, ..CameraConfig::default() };
        let mut cam = SimCamera::new(&cfg, 1);
        cam.add_occlusion(0.5, 0.7);
        let pose = Isometry3::translation(1.0, 2.0, 3.0);
        let mut got = Vec::new();
        for i in 0..1000 {
            let t = i as f64 * 0.001;
            if t >= cam.next_frame_s() {
                cam.capture(t, &pose);
            }
            for m in cam.deliver(t) {
                got.push((t, m));
            }
        }
        // ~30 frames in 1 s, minus the occluded ones, minus those still in flight.
        assert!((20..=27).contains(&got.len()), "{}", got.len());
        for (t, m) in &got {
            assert!((t - m.stamp_s - 0.040).abs() < 0.0011, "latency {t} {}", m.stamp_s);
            assert!(!(0.5..0.7).contains(&m.stamp_s));
            assert_eq!(m.base_from_board, pose);
        }
    }

    #[test]
    fn replay_interpolates_and_reports_bad_lines() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.jsonl");
        let a = Isometry3::translation(0.0, 0.0, 0.0);
        let b = Isometry3::translation(10.0, 0.0, 0.0);
        let lines = format!(
            "{}\n{}\n",
            serde_json::json!({"t_s": 0.0, "base_from_board": a}),
            serde_json::json!({"t_s": 1.0, "true_base_from_board": b})
        );
        std::fs::write(&path, lines).unwrap();
        let r = ReplayTrack::load(&path).unwrap();
        assert!((r.pose_at(0.25).translation.vector.x - 2.5).abs() < 1e-12);
        std::fs::write(&path, "{\"t_s\": 0}\nnot json\n").unwrap();
        let e = ReplayTrack::load(&path).unwrap_err().to_string();
        assert!(e.contains(":2:"), "{e}");
    }
}
