//! Timestamped board pose estimates (`base_from_board`, mm), their velocity, constant-velocity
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

    /// The pose predicted to session time `at_s` with constant linear and angular velocity.
    pub fn predict(&self, at_s: f64) -> Isometry3<f64> {
        let dt = at_s - self.stamp_s;
        let t = self.base_from_board.translation.vector + self.linear_velocity_mm_s * dt;
        let r = UnitQuaternion::from_scaled_axis(self.angular_velocity_rad_s * dt)
            * self.base_from_board.rotation;
        Isometry3::from_parts(Translation3::from(t), r)
    }

    /// The pose predicted to session time `at_s` with the velocity decaying exponentially with
    /// time constant `decay_s` (s): the board moves v·τ·(1 − e^(−Δt/τ)) instead of v·Δt, as a
    /// person's push ends rather than going on; the rotation rate decays alike. `decay_s` ≤ 0,
    /// or a time before the estimate's stamp, is constant velocity ([`Self::predict`]).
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
                let dp = m.base_from_board.translation.vector - prev.base_from_board.translation.vector;
                let dr = (m.base_from_board.rotation * prev.base_from_board.rotation.inverse()).scaled_axis();
                BoardEstimate {
                    base_from_board: m.base_from_board,
                    linear_velocity_mm_s: dp / dt,
                    angular_velocity_rad_s: dr / dt,
                    stamp_s: m.stamp_s,
                    tracked: true,
                }
            }
            // `multi-model` returned above (its bank exists whenever it is the kind).
            FilterKind::AlphaBeta | FilterKind::MultiModel => {
                let predicted = prev.predict(m.stamp_s);
                let rp = m.base_from_board.translation.vector - predicted.translation.vector;
                let rr = (m.base_from_board.rotation * predicted.rotation.inverse()).scaled_axis();
                let (alpha, beta) = self.gains(&rp, &rr, &prev);
                let t = predicted.translation.vector + rp * alpha;
                let r = UnitQuaternion::from_scaled_axis(rr * alpha) * predicted.rotation;
                BoardEstimate {
                    base_from_board: Isometry3::from_parts(Translation3::from(t), r),
                    linear_velocity_mm_s: prev.linear_velocity_mm_s + rp * (beta / dt),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn moving(t: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(10.0 + 30.0 * t, -5.0 * t, 50.0),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 0.4 * t)),
        )
    }

    fn cfg(filter: FilterKind) -> TrackingConfig {
        TrackingConfig { filter, ..TrackingConfig::default() }
    }

    #[test]
    fn predict_extrapolates_constant_velocity() {
        let e = BoardEstimate {
            base_from_board: Isometry3::identity(),
            linear_velocity_mm_s: Vector3::new(10.0, 0.0, 0.0),
            angular_velocity_rad_s: Vector3::new(0.0, 0.0, 1.0),
            stamp_s: 1.0,
            tracked: true,
        };
        let p = e.predict(1.5);
        assert!((p.translation.vector - Vector3::new(5.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((p.rotation.angle() - 0.5).abs() < 1e-12);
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
    fn both_filters_lock_onto_a_constant_velocity_motion() {
        for kind in [FilterKind::None, FilterKind::AlphaBeta, FilterKind::MultiModel] {
            let mut f = PoseFilter::new(&cfg(kind));
            for i in 0..300 {
                let t = i as f64 / 30.0;
                f.update(&PoseMeasurement { base_from_board: moving(t), stamp_s: t });
            }
            let e = f.estimate().unwrap();
            assert!((e.linear_velocity_mm_s - Vector3::new(30.0, -5.0, 0.0)).norm() < 1e-3, "{kind:?} {e:?}");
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
        // Now the board moves at 30 mm/s: the estimate follows within a few frames.
        for i in 300..400 {
            f.update(&noisy(i as f64 / 30.0, true));
        }
        let e = f.estimate().unwrap();
        assert!((e.linear_velocity_mm_s.x - 30.0).abs() < 5.0, "{e:?}");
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
