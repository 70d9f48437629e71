//! Timestamped board pose estimates (`base_from_board`, mm), their velocity, constant-twist
//! prediction, and the tracker's pose filter (none, alpha-beta on position and rotation, or the
//! multiple-model bank of `board::multi_model`).
//!
//! Frames: `base` is the robot base (mm), `board` the writing surface (mm, z into the board).
//! Velocities are expressed in the base frame: `linear_velocity_mm_s` is the velocity of the
//! board origin, `angular_velocity_rad_s` the board's rotation rate (rotation vector per second).
//! Times are session-clock seconds.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::multi_model::{MultiModelConfig, MultiModelFilter};
use crate::profile::{FilterKind, TrackingConfig};

/// One pose measurement of the board (a camera frame), as the tracker receives it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseMeasurement {
    /// Measured board pose in the base frame (mm).
    pub base_from_board: Isometry3<f64>,
    /// Session-clock time at which the image was taken, s (not when it arrived).
    pub stamp_s: f64,
}

/// The tracker's latest belief about the board, as published to the control loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoardEstimate {
    /// Board pose in the base frame at `stamp_s` (translation in mm).
    pub base_from_board: Isometry3<f64>,
    /// Velocity of the board origin, base frame, mm/s.
    pub linear_velocity_mm_s: Vector3<f64>,
    /// Rotation rate of the board, base frame, rad/s (rotation vector per second).
    pub angular_velocity_rad_s: Vector3<f64>,
    /// Session-clock time of the measurement this estimate describes, s.
    pub stamp_s: f64,
    /// Whether the tracker has a fix (false before the first measurement).
    pub tracked: bool,
}

impl BoardEstimate {
    /// An estimate without a fix: the nominal pose, at rest, stamped at `stamp_s`.
    pub fn untracked(base_from_board: Isometry3<f64>, stamp_s: f64) -> Self {
        Self {
            base_from_board,
            linear_velocity_mm_s: Vector3::zeros(),
            angular_velocity_rad_s: Vector3::zeros(),
            stamp_s,
            tracked: false,
        }
    }

    /// A perfect, motionless estimate (tests, `perfect` tracking).
    pub fn exact(base_from_board: Isometry3<f64>, stamp_s: f64) -> Self {
        Self { tracked: true, ..Self::untracked(base_from_board, stamp_s) }
    }

    /// The pose predicted to session time `at_s` under a constant twist: the board keeps
    /// turning at `angular_velocity_rad_s` about the fixed axis that the origin's velocity
    /// implies (for a board turned about the pen tip, the axis through the tip) and slides along
    /// that axis. With no rotation this is constant velocity of the origin. Extrapolating the
    /// origin on a straight line instead would let the board drift off a pivot by ½·ω²·r·Δt²
    /// (r the pivot's distance from the origin, mm).
    pub fn predict(&self, at_s: f64) -> Isometry3<f64> {
        self.predicted(at_s).base_from_board
    }

    /// The whole estimate carried to session time `at_s` under the constant twist of
    /// [`Self::predict`]: pose, the origin's velocity (which turns with the board, base frame,
    /// mm/s) and the rotation rate (unchanged), stamped `at_s`.
    pub fn predicted(&self, at_s: f64) -> Self {
        let dt = at_s - self.stamp_s;
        let w = self.angular_velocity_rad_s;
        let v = self.linear_velocity_mm_s;
        let o = self.base_from_board.translation.vector;
        let q = UnitQuaternion::from_scaled_axis(w * dt);
        let rate = w.norm();
        let (origin, velocity) = if rate * dt.abs() < 1e-9 {
            (o + v * dt, v)
        } else {
            // The point of the axis nearest the origin, and the velocity split into the part
            // across the axis (turns with the board) and the slide along it.
            let axis = w / rate;
            let pivot = o + w.cross(&v) / (rate * rate);
            let along = axis * axis.dot(&v);
            (pivot + q * (o - pivot) + along * dt, q * (v - along) + along)
        };
        Self {
            base_from_board: Isometry3::from_parts(
                Translation3::from(origin),
                q * self.base_from_board.rotation,
            ),
            linear_velocity_mm_s: velocity,
            angular_velocity_rad_s: w,
            stamp_s: at_s,
            tracked: self.tracked,
        }
    }

    /// The pose predicted to session time `at_s` with the velocity decaying exponentially with
    /// time constant `decay_s` (s): the board moves v·τ·(1 − e^(−Δt/τ)) instead of v·Δt, as a
    /// person's push ends rather than going on; the rotation rate decays alike. `decay_s` ≤ 0,
    /// or a time before the estimate's stamp, is the undamped constant twist ([`Self::predict`]).
    pub fn predict_decaying(&self, at_s: f64, decay_s: f64) -> Isometry3<f64> {
        if decay_s <= 0.0 || at_s <= self.stamp_s {
            return self.predict(at_s);
        }
        let dt = at_s - self.stamp_s;
        self.predict(self.stamp_s + decay_s * (1.0 - (-dt / decay_s).exp()))
    }

    /// Age of the estimate at session time `now_s`, s.
    pub fn age_s(&self, now_s: f64) -> f64 {
        now_s - self.stamp_s
    }

    /// Board origin speed, mm/s.
    pub fn speed_mm_s(&self) -> f64 {
        self.linear_velocity_mm_s.norm()
    }

    /// Board rotation rate, degrees/s.
    pub fn rate_deg_s(&self) -> f64 {
        self.angular_velocity_rad_s.norm().to_degrees()
    }
}

/// The tracker's filter: turns measurements into estimates (profile `tracking.filter`).
///
/// `multi-model` (the default) runs the bank of still and moving Kalman models of
/// [`super::multi_model`].
///
/// `alpha-beta` runs on the position of the board origin and on the rotation (the residual
/// rotation vector), in the base frame. With `tracking.still_memory_frames` > 0 its gains adapt:
/// after a maneuver they restart at `alpha`, `beta` and then follow the growing-memory
/// least-squares gains α_k = 2(2k−1)/(k(k+1)), β_k = 6/(k(k+1)) (never above `alpha`, `beta`)
/// up to k = `still_memory_frames`, so a still board is averaged over many frames while a
/// moving one is followed with the fast gains. A maneuver is a residual beyond
/// `maneuver_sigma` times the expected noise, in translation or rotation, or a mean residual of
/// the last 4 frames beyond `maneuver_sigma` times the noise of such a mean (σ/2): the start of
/// a gentle push drifts away from the long-memory estimate a few frames before any single
/// residual is large. The gains stay fast
/// while the estimated speed or rate is above `still_speed_mm_s` / `still_rate_deg_s`.
#[derive(Debug, Clone)]
pub struct PoseFilter {
    kind: FilterKind,
    alpha: f64,
    beta: f64,
    memory_frames: u32,
    maneuver_mm: f64,
    maneuver_rad: f64,
    still_speed_mm_s: f64,
    still_rate_rad_s: f64,
    /// Frames since the last maneuver (growing-memory index).
    k: u32,
    /// Residuals (translation mm, rotation rad) of the last frames since the last maneuver.
    recent: [(Vector3<f64>, Vector3<f64>); RECENT_FRAMES],
    /// Frames written into `recent` since the last maneuver.
    recent_next: usize,
    /// The bank of models (`multi-model` only).
    multi: Option<MultiModelFilter>,
    state: Option<BoardEstimate>,
}

/// Frames over which the mean residual is checked for a slow maneuver.
const RECENT_FRAMES: usize = 4;

/// Growing-memory least-squares gains of frame `k` (k ≥ 1).
fn growing_memory_gains(k: u32) -> (f64, f64) {
    let k = f64::from(k.max(1));
    (2.0 * (2.0 * k - 1.0) / (k * (k + 1.0)), 6.0 / (k * (k + 1.0)))
}

impl PoseFilter {
    /// A filter configured from the profile's `tracking` section.
    pub fn new(cfg: &TrackingConfig) -> Self {
        // The residual norm of 3 axes of noise sigma: about sqrt(3)·sigma on average.
        let k3 = cfg.maneuver_sigma * 3f64.sqrt();
        Self {
            kind: cfg.filter,
            alpha: cfg.alpha,
            beta: cfg.beta,
            memory_frames: cfg.still_memory_frames,
            maneuver_mm: k3 * cfg.expected_noise_mm,
            maneuver_rad: k3 * cfg.expected_noise_deg.to_radians(),
            still_speed_mm_s: cfg.still_speed_mm_s,
            still_rate_rad_s: cfg.still_rate_deg_s.to_radians(),
            k: 0,
            recent: [(Vector3::zeros(), Vector3::zeros()); RECENT_FRAMES],
            recent_next: 0,
            multi: (cfg.filter == FilterKind::MultiModel).then(|| {
                let to_rad2 = std::f64::consts::PI.powi(2) / 180f64.powi(2);
                MultiModelFilter::new(MultiModelConfig {
                    process_noise: cfg
                        .process_noise_mm2_s3
                        .iter()
                        .zip(&cfg.process_noise_deg2_s3)
                        .map(|(qt, qr)| (*qt, qr * to_rad2))
                        .collect(),
                    switch_probability: cfg.switch_probability,
                    noise_mm: cfg.expected_noise_mm,
                    noise_rad: cfg.expected_noise_deg.to_radians(),
                })
            }),
            state: None,
        }
    }

    /// The current estimate, if any measurement was seen.
    pub fn estimate(&self) -> Option<BoardEstimate> {
        self.state
    }

    /// Forgets the state (after tracking was lost: the next measurement starts afresh).
    pub fn reset(&mut self) {
        self.state = None;
        self.k = 0;
        self.recent_next = 0;
        if let Some(mm) = self.multi.as_mut() {
            mm.reset();
        }
    }

    /// The gains for this update given the residual norms (mm, rad).
    fn gains(&mut self, rp: &Vector3<f64>, rr: &Vector3<f64>, prev: &BoardEstimate) -> (f64, f64) {
        if self.memory_frames == 0 {
            return (self.alpha, self.beta);
        }
        let moving = prev.speed_mm_s() > self.still_speed_mm_s
            || prev.angular_velocity_rad_s.norm() > self.still_rate_rad_s;
        // The mean residual of the last frames: a slow drift away from the long-memory
        // estimate shows there long before a single residual is large (noise shrinks by √n).
        self.recent[self.recent_next % RECENT_FRAMES] = (*rp, *rr);
        self.recent_next += 1;
        let drift = self.recent_next >= RECENT_FRAMES && {
            let n = RECENT_FRAMES as f64;
            let (sp, sr) = self
                .recent
                .iter()
                .fold((Vector3::zeros(), Vector3::zeros()), |(a, b), (p, r)| (a + p, b + r));
            (sp / n).norm() > self.maneuver_mm / n.sqrt() || (sr / n).norm() > self.maneuver_rad / n.sqrt()
        };
        if moving || drift || rp.norm() > self.maneuver_mm || rr.norm() > self.maneuver_rad {
            self.k = 0;
            self.recent_next = 0;
        }
        if self.k == 0 {
            // A maneuver (or the first update): the fast gains; memory grows from here.
            self.k = 4;
            return (self.alpha, self.beta);
        }
        let (a, b) = growing_memory_gains(self.k);
        self.k = (self.k + 1).min(self.memory_frames.max(4));
        (a.min(self.alpha), b.min(self.beta))
    }

    /// Folds in one measurement and returns the new estimate. Out-of-order or non-finite
    /// measurements are ignored (the previous estimate is returned).
    pub fn update(&mut self, m: &PoseMeasurement) -> Option<BoardEstimate> {
        let finite = m.stamp_s.is_finite()
            && m.base_from_board.translation.vector.iter().all(|v| v.is_finite())
            && m.base_from_board.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return self.state;
        }
        if self.state.is_some_and(|prev| m.stamp_s <= prev.stamp_s) {
            return self.state;
        }
        if let Some(mm) = self.multi.as_mut() {
            self.state = Some(mm.update(m));
            return self.state;
        }
        let Some(prev) = self.state else {
            self.state = Some(BoardEstimate::exact(m.base_from_board, m.stamp_s));
            return self.state;
        };
        let dt = m.stamp_s - prev.stamp_s;
        let next = match self.kind {
            FilterKind::None => {
                let (v, w) = twist_between(&prev.base_from_board, &m.base_from_board, dt);
                BoardEstimate {
                    base_from_board: m.base_from_board,
                    linear_velocity_mm_s: v,
                    angular_velocity_rad_s: w,
                    stamp_s: m.stamp_s,
                    tracked: true,
                }
            }
            // `multi-model` returned above (its bank exists whenever it is the kind).
            FilterKind::AlphaBeta | FilterKind::MultiModel => {
                let ahead = prev.predicted(m.stamp_s);
                let predicted = ahead.base_from_board;
                let rp = m.base_from_board.translation.vector - predicted.translation.vector;
                let rr = (m.base_from_board.rotation * predicted.rotation.inverse()).scaled_axis();
                let (alpha, beta) = self.gains(&rp, &rr, &prev);
                let t = predicted.translation.vector + rp * alpha;
                let r = UnitQuaternion::from_scaled_axis(rr * alpha) * predicted.rotation;
                BoardEstimate {
                    base_from_board: Isometry3::from_parts(Translation3::from(t), r),
                    linear_velocity_mm_s: ahead.linear_velocity_mm_s + rp * (beta / dt),
                    angular_velocity_rad_s: prev.angular_velocity_rad_s + rr * (beta / dt),
                    stamp_s: m.stamp_s,
                    tracked: true,
                }
            }
        };
        self.state = Some(next);
        self.state
    }
}

/// The constant twist that carries `from` to `to` in `dt_s` seconds (> 0; the inverse of
/// [`BoardEstimate::predict`]): the velocity of the board origin at `to` (base frame, mm/s) and
/// the rotation rate (base frame, rad/s). With no rotation it is the chord velocity.
pub fn twist_between(from: &Isometry3<f64>, to: &Isometry3<f64>, dt_s: f64) -> (Vector3<f64>, Vector3<f64>) {
    let d = to.translation.vector - from.translation.vector;
    let turn = (to.rotation * from.rotation.inverse()).scaled_axis();
    let angle = turn.norm();
    if angle < 1e-9 {
        return (d / dt_s, turn / dt_s);
    }
    // In the plane across the axis the motion is a turn by `angle` about a pivot; the chord d⊥
    // fixes the pivot, and the origin's velocity at `to` is ω × (o − pivot) plus the slide.
    let axis = turn / angle;
    let along = axis * axis.dot(&d);
    let across = d - along;
    let half = 0.5 * angle;
    let v = (across * (half / half.tan()) + axis.cross(&across) * half + along) / dt_s;
    (v, turn / dt_s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    /// Pivot of [`moving`], base frame, mm, and its rotation rate, rad/s.
    const PIVOT_MM: [f64; 3] = [60.0, 20.0, 50.0];
    const RATE_RAD_S: f64 = 0.4;

    /// A constant twist: turning at 0.4 rad/s about the base z axis through [`PIVOT_MM`] while
    /// sliding along it at −2 mm/s (the origin starts at (10, 0, 50)).
    fn moving(t: f64) -> Isometry3<f64> {
        let pivot = Vector3::from(PIVOT_MM);
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, RATE_RAD_S * t));
        let origin = pivot + q * (Vector3::new(10.0, 0.0, 50.0) - pivot) + Vector3::new(0.0, 0.0, -2.0 * t);
        Isometry3::from_parts(Translation3::from(origin), q)
    }

    /// The velocity of [`moving`]'s origin at `t`, mm/s.
    fn moving_velocity(t: f64) -> Vector3<f64> {
        let w = Vector3::new(0.0, 0.0, RATE_RAD_S);
        w.cross(&(moving(t).translation.vector - Vector3::from(PIVOT_MM))) + Vector3::new(0.0, 0.0, -2.0)
    }

    fn cfg(filter: FilterKind) -> TrackingConfig {
        TrackingConfig { filter, ..TrackingConfig::default() }
    }

    #[test]
    fn predict_extrapolates_constant_velocity_and_turns_about_the_implied_pivot() {
        let e = BoardEstimate {
            base_from_board: Isometry3::identity(),
            linear_velocity_mm_s: Vector3::new(10.0, 0.0, 0.0),
            angular_velocity_rad_s: Vector3::zeros(),
            stamp_s: 1.0,
            tracked: true,
        };
        let p = e.predict(1.5);
        assert!((p.translation.vector - Vector3::new(5.0, 0.0, 0.0)).norm() < 1e-12);
        // Turning at 1 rad/s, the origin moving at (10, 0, 0): the pivot is ω × v / |ω|² =
        // (0, 10, 0), and half a second turns the origin 0.5 rad about it.
        let e = BoardEstimate { angular_velocity_rad_s: Vector3::new(0.0, 0.0, 1.0), ..e };
        let p = e.predict(1.5);
        let expected = Vector3::new(10.0 * 0.5f64.sin(), 10.0 - 10.0 * 0.5f64.cos(), 0.0);
        assert!((p.translation.vector - expected).norm() < 1e-12, "{}", p.translation.vector);
        assert!((p.rotation.angle() - 0.5).abs() < 1e-12);
        // The twist between two poses is the one that predicts the second from the first.
        let (v, w) = twist_between(&e.base_from_board, &p, 0.5);
        assert!((w - e.angular_velocity_rad_s).norm() < 1e-12);
        assert!((v - e.predicted(1.5).linear_velocity_mm_s).norm() < 1e-9, "{v}");
    }

    #[test]
    fn a_board_turned_about_a_pivot_is_predicted_to_turn_about_it() {
        // Turning at 0.5 rad/s about the base z axis through (100, 0, 0), the origin at 0: the
        // origin moves at ω × (o − pivot) = (0, −50, 0) mm/s.
        let pivot = Vector3::new(100.0, 0.0, 0.0);
        let w = Vector3::new(0.0, 0.0, 0.5);
        let e = BoardEstimate {
            base_from_board: Isometry3::identity(),
            linear_velocity_mm_s: w.cross(&(Vector3::zeros() - pivot)),
            angular_velocity_rad_s: w,
            stamp_s: 0.0,
            tracked: true,
        };
        let ahead = e.predicted(0.2);
        // The pivot stays put (a straight-line origin would put it 0.5·ω²·r·t² = 0.5 mm off).
        let pivot_board = Point3::from(pivot);
        let moved = ahead.base_from_board * pivot_board;
        assert!((moved - pivot_board).norm() < 1e-9, "{moved}");
        assert!((ahead.base_from_board.rotation.angle() - 0.1).abs() < 1e-12);
        // The origin's velocity turned with the board; the rate is unchanged.
        let v = ahead.linear_velocity_mm_s;
        let expected = w.cross(&(ahead.base_from_board.translation.vector - pivot));
        assert!((v - expected).norm() < 1e-9, "{v} vs {expected}");
        assert_eq!(ahead.angular_velocity_rad_s, w);
        assert_eq!(ahead.stamp_s, 0.2);
        // A slide along the axis is kept.
        let screw =
            BoardEstimate { linear_velocity_mm_s: e.linear_velocity_mm_s + Vector3::new(0.0, 0.0, 7.0), ..e };
        let z = screw.predict(0.2).translation.vector.z;
        assert!((z - 1.4).abs() < 1e-9, "{z}");
    }

    #[test]
    fn the_twist_between_two_poses_predicts_one_from_the_other_both_ways() {
        // A tilted board screwing about an oblique axis: turning and sliding along it.
        let from = Isometry3::from_parts(
            Translation3::new(-40.0, -480.0, 50.0),
            UnitQuaternion::from_euler_angles(3.0, 0.2, -0.4),
        );
        let axis = Vector3::new(0.3, -0.2, 1.0).normalize();
        let pivot = Vector3::new(10.0, -470.0, 40.0);
        let (rate, slide, dt) = (0.6, 5.0, 0.25);
        let q = UnitQuaternion::from_scaled_axis(axis * (rate * dt));
        let to = Isometry3::from_parts(
            Translation3::from(pivot + q * (from.translation.vector - pivot) + axis * (slide * dt)),
            q * from.rotation,
        );
        let (v, w) = twist_between(&from, &to, dt);
        assert!((w - axis * rate).norm() < 1e-9, "{w}");
        let expected_v = (axis * rate).cross(&(to.translation.vector - pivot)) + axis * slide;
        assert!((v - expected_v).norm() < 1e-9, "{v} vs {expected_v}");
        // Forward from `from` (its velocity turned back by the twist) and backward from `to`.
        let at_to = BoardEstimate {
            base_from_board: to,
            linear_velocity_mm_s: v,
            angular_velocity_rad_s: w,
            stamp_s: 1.0,
            tracked: true,
        };
        let back = at_to.predicted(1.0 - dt);
        assert!((back.base_from_board.translation.vector - from.translation.vector).norm() < 1e-9);
        assert!(back.base_from_board.rotation.angle_to(&from.rotation) < 1e-12);
        let ahead = back.predict(1.0);
        assert!((ahead.translation.vector - to.translation.vector).norm() < 1e-9);
        // No rotation: the chord velocity.
        let moved = Isometry3::from_parts(Translation3::new(-38.0, -481.0, 50.0), from.rotation);
        let (v0, w0) = twist_between(&from, &moved, 0.1);
        assert!((v0 - Vector3::new(20.0, -10.0, 0.0)).norm() < 1e-9 && w0.norm() < 1e-12);
    }

    #[test]
    fn a_decaying_prediction_moves_less_than_constant_velocity_and_the_same_at_first() {
        let e = BoardEstimate {
            base_from_board: Isometry3::identity(),
            linear_velocity_mm_s: Vector3::new(40.0, 0.0, 0.0),
            angular_velocity_rad_s: Vector3::zeros(),
            stamp_s: 2.0,
            tracked: true,
        };
        let x = |at: f64, tau: f64| e.predict_decaying(at, tau).translation.vector.x;
        // 0.1 s ahead with τ = 0.3 s: 40 · 0.3 · (1 − e^(−1/3)) = 3.401 mm instead of 4 mm.
        assert!((x(2.1, 0.3) - 40.0 * 0.3 * (1.0 - (-0.1f64 / 0.3).exp())).abs() < 1e-9);
        assert!(x(2.1, 0.3) < x(2.1, 0.0));
        assert!((x(2.1, 0.0) - 4.0).abs() < 1e-12);
        // A short horizon is almost constant velocity; the limit is v·τ.
        assert!((x(2.001, 0.3) - 0.04).abs() < 1e-4);
        assert!((x(100.0, 0.3) - 12.0).abs() < 1e-9);
    }

    #[test]
    fn every_filter_locks_onto_a_constant_twist() {
        for kind in [FilterKind::None, FilterKind::AlphaBeta, FilterKind::MultiModel] {
            let mut f = PoseFilter::new(&cfg(kind));
            for i in 0..300 {
                let t = i as f64 / 30.0;
                f.update(&PoseMeasurement { base_from_board: moving(t), stamp_s: t });
            }
            let e = f.estimate().unwrap();
            let v = moving_velocity(e.stamp_s);
            assert!((e.linear_velocity_mm_s - v).norm() < 1e-3, "{kind:?} {e:?} {v}");
            assert!((e.angular_velocity_rad_s - Vector3::new(0.0, 0.0, 0.4)).norm() < 1e-4, "{kind:?}");
            let ahead = e.predict(10.1);
            let truth = moving(10.1);
            assert!((ahead.translation.vector - truth.translation.vector).norm() < 1e-3, "{kind:?}");
            assert!(ahead.rotation.angle_to(&truth.rotation) < 1e-5, "{kind:?}");
        }
    }

    #[test]
    fn adaptive_gains_average_a_still_board_and_follow_a_moving_one() {
        let cfg = cfg(FilterKind::AlphaBeta);
        let mut rng = fastrand::Rng::with_seed(3);
        let mut noisy = |t: f64, go: bool| {
            let mut p = if go { moving(t - 10.0) } else { moving(0.0) };
            p.translation.vector += Vector3::new(rng.f64() - 0.5, rng.f64() - 0.5, rng.f64() - 0.5) * 0.6;
            PoseMeasurement { base_from_board: p, stamp_s: t }
        };
        let mut f = PoseFilter::new(&cfg);
        let mut fixed = PoseFilter::new(&TrackingConfig { still_memory_frames: 0, ..cfg.clone() });
        let (mut e_adapt, mut e_fixed) = (0.0, 0.0);
        for i in 0..300 {
            let m = noisy(i as f64 / 30.0, false);
            f.update(&m);
            fixed.update(&m);
            if i > 60 {
                let truth = moving(0.0).translation.vector;
                e_adapt += (f.estimate().unwrap().base_from_board.translation.vector - truth).norm_squared();
                e_fixed +=
                    (fixed.estimate().unwrap().base_from_board.translation.vector - truth).norm_squared();
            }
        }
        assert!(e_adapt < 0.3 * e_fixed, "still board: adaptive {e_adapt} vs fixed {e_fixed}");
        // Now the board turns (its origin at about 20 mm/s): the estimate follows.
        for i in 300..400 {
            f.update(&noisy(i as f64 / 30.0, true));
        }
        let e = f.estimate().unwrap();
        let v = moving_velocity(e.stamp_s - 10.0);
        assert!((e.linear_velocity_mm_s - v).norm() < 5.0, "{e:?} vs {v}");
    }

    #[test]
    fn a_gentle_push_from_rest_is_noticed_within_a_few_frames() {
        // Still for 4 s (the memory grows long), then 6 mm/s: below the still speed, and no
        // single residual is beyond the maneuver threshold at first.
        for kind in [FilterKind::AlphaBeta, FilterKind::MultiModel] {
            let worst = worst_lag_after_a_gentle_push(kind);
            // Alpha-beta: 0.48 mm with the mean-residual check, 0.72 mm with single residuals
            // only; multi-model: the still model's likelihood falls as the push builds up.
            assert!(worst < 0.6, "{kind:?}: the estimate lags the push by {worst} mm");
        }
    }

    fn worst_lag_after_a_gentle_push(kind: FilterKind) -> f64 {
        let mut rng = fastrand::Rng::with_seed(5);
        let mut f = PoseFilter::new(&cfg(kind));
        let pos = |t: f64| if t < 4.0 { 0.0 } else { 6.0 * (t - 4.0) };
        let mut worst_after: f64 = 0.0;
        for i in 0..240 {
            let t = i as f64 / 30.0;
            let mut p = Isometry3::translation(pos(t), 0.0, 0.0);
            p.translation.vector += Vector3::new(rng.f64() - 0.5, rng.f64() - 0.5, rng.f64() - 0.5) * 0.6;
            let e = f.update(&PoseMeasurement { base_from_board: p, stamp_s: t }).unwrap();
            if t > 4.0 {
                worst_after = worst_after.max((e.base_from_board.translation.vector.x - pos(t)).abs());
            }
        }
        worst_after
    }

    #[test]
    fn stale_and_non_finite_measurements_are_ignored() {
        for kind in [FilterKind::None, FilterKind::AlphaBeta, FilterKind::MultiModel] {
            let mut f = PoseFilter::new(&cfg(kind));
            f.update(&PoseMeasurement { base_from_board: moving(1.0), stamp_s: 1.0 });
            let before = f.estimate();
            f.update(&PoseMeasurement { base_from_board: moving(0.5), stamp_s: 0.5 });
            let mut bad = moving(2.0);
            bad.translation.vector.x = f64::NAN;
            f.update(&PoseMeasurement { base_from_board: bad, stamp_s: 2.0 });
            assert_eq!(f.estimate(), before, "{kind:?}");
        }
    }
}
