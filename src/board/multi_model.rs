//! The multiple-model board filter (profile `tracking.filter: multi-model`): a bank of
//! constant-velocity Kalman filters that differ only in process noise — a "still" model that
//! averages a resting board over many frames and "moving" models that follow a push — run side
//! by side on every camera frame. Each frame re-weighs the models by how well each predicted the
//! measurement (Gaussian likelihood of the residuals, with a per-frame switching probability),
//! and the published estimate is the probability-weighted mix.
//!
//! This is the multiple-model adaptive estimator (MMAE) without state mixing: each model keeps
//! its own state, so the moving model is never dragged towards the still one. It replaces the
//! alpha-beta filter's hand-made maneuver test (residual thresholds, still speed): a push shows
//! as the still model's likelihood falling, at once and in proportion to the evidence.
//!
//! State per model, base frame: the board pose (`base_from_board`, mm), the velocity of the board
//! origin (mm/s) and the rotation rate (rad/s, rotation vector per second). Each of the six axes
//! is a position–velocity pair with the same measurement noise and process noise, so one 2×2
//! covariance serves the three translation axes and one the three rotation axes.

use nalgebra::{Isometry3, Matrix2, Translation3, UnitQuaternion, Vector2, Vector3};

use super::pose::{BoardEstimate, PoseMeasurement};

/// Settings of the multiple-model filter (from the profile's `tracking` section).
#[derive(Debug, Clone, PartialEq)]
pub struct MultiModelConfig {
    /// Process noise of each model: spectral density of the white acceleration, translation
    /// (mm²/s³) and rotation (rad²/s³); one entry per model, e.g. still and moving. An empty
    /// list is one model with [`FALLBACK_PROCESS_NOISE`].
    pub process_noise: Vec<(f64, f64)>,
    /// Probability per camera frame that the board switches from one model to another.
    pub switch_probability: f64,
    /// Measurement noise of a board pose, translation, mm (1 sigma per axis).
    pub noise_mm: f64,
    /// Measurement noise of a board pose, rotation, rad (1 sigma per axis).
    pub noise_rad: f64,
}

/// The single model used when the configuration lists none: (mm²/s³, rad²/s³), a moving board.
pub const FALLBACK_PROCESS_NOISE: (f64, f64) = (500.0, 0.03);
/// Smallest process noise a model runs with (mm²/s³ or rad²/s³): with none its covariance, and
/// so its gain, would shrink to zero and the model could never follow the board again.
const MIN_PROCESS_NOISE: f64 = 1e-9;

/// Velocity variance of a new track, translation (mm/s)²: the board may already be moving.
const INITIAL_VELOCITY_VAR_MM2_S2: f64 = 100.0 * 100.0;
/// Velocity variance of a new track, rotation (rad/s)².
const INITIAL_RATE_VAR_RAD2_S2: f64 = 1.0;

/// One constant-velocity Kalman filter of the bank.
#[derive(Debug, Clone)]
struct Model {
    base_from_board: Isometry3<f64>,
    velocity_mm_s: Vector3<f64>,
    rate_rad_s: Vector3<f64>,
    /// Covariance of (position, velocity) of each translation axis, mm², mm²/s, mm²/s².
    cov_t: Matrix2<f64>,
    /// Covariance of (angle, rate) of each rotation axis, rad², rad²/s, rad²/s².
    cov_r: Matrix2<f64>,
    q_t: f64,
    q_r: f64,
}

/// Predicts a per-axis (position, velocity) covariance over `dt_s` with white acceleration of
/// spectral density `q`.
fn predict_cov(cov: &Matrix2<f64>, dt_s: f64, q: f64) -> Matrix2<f64> {
    let f = Matrix2::new(1.0, dt_s, 0.0, 1.0);
    let (d2, d3) = (dt_s * dt_s, dt_s * dt_s * dt_s);
    let qm = Matrix2::new(d3 / 3.0, d2 / 2.0, d2 / 2.0, dt_s) * q;
    f * cov * f.transpose() + qm
}

/// The Kalman update of a per-axis covariance with a position measurement of variance `r`:
/// returns the gain (position, velocity), the innovation variance and the new covariance.
fn update_cov(cov: &Matrix2<f64>, r: f64) -> (Vector2<f64>, f64, Matrix2<f64>) {
    let s = cov[(0, 0)] + r;
    let k = Vector2::new(cov[(0, 0)], cov[(1, 0)]) / s;
    let row = nalgebra::RowVector2::new(cov[(0, 0)], cov[(0, 1)]);
    let c = cov - k * row;
    // Kept symmetric: over a long still period the entries get tiny and rounding would not.
    (k, s, (c + c.transpose()) * 0.5)
}

impl Model {
    fn start(m: &PoseMeasurement, q_t: f64, q_r: f64, var_t: f64, var_r: f64) -> Self {
        Self {
            base_from_board: m.base_from_board,
            velocity_mm_s: Vector3::zeros(),
            rate_rad_s: Vector3::zeros(),
            cov_t: Matrix2::new(var_t, 0.0, 0.0, INITIAL_VELOCITY_VAR_MM2_S2),
            cov_r: Matrix2::new(var_r, 0.0, 0.0, INITIAL_RATE_VAR_RAD2_S2),
            q_t: q_t.max(MIN_PROCESS_NOISE),
            q_r: q_r.max(MIN_PROCESS_NOISE),
        }
    }

    fn estimate(&self, stamp_s: f64) -> BoardEstimate {
        BoardEstimate {
            base_from_board: self.base_from_board,
            linear_velocity_mm_s: self.velocity_mm_s,
            angular_velocity_rad_s: self.rate_rad_s,
            stamp_s,
            tracked: true,
        }
    }

    /// Folds in measurement `m`, `dt_s` after the model's state; returns the log-likelihood of
    /// the measurement under this model (up to a constant shared by all models).
    fn update(&mut self, m: &PoseMeasurement, dt_s: f64, prev_stamp_s: f64, var_t: f64, var_r: f64) -> f64 {
        let ahead = self.estimate(prev_stamp_s).predicted(m.stamp_s);
        let predicted = ahead.base_from_board;
        let rp = m.base_from_board.translation.vector - predicted.translation.vector;
        let rr = (m.base_from_board.rotation * predicted.rotation.inverse()).scaled_axis();
        let (kt, st, ct) = update_cov(&predict_cov(&self.cov_t, dt_s, self.q_t), var_t);
        let (kr, sr, cr) = update_cov(&predict_cov(&self.cov_r, dt_s, self.q_r), var_r);
        self.base_from_board = Isometry3::from_parts(
            Translation3::from(predicted.translation.vector + rp * kt[0]),
            UnitQuaternion::from_scaled_axis(rr * kr[0]) * predicted.rotation,
        );
        self.velocity_mm_s = ahead.linear_velocity_mm_s + rp * kt[1];
        self.rate_rad_s += rr * kr[1];
        self.cov_t = ct;
        self.cov_r = cr;
        -0.5 * (rp.norm_squared() / st + rr.norm_squared() / sr) - 1.5 * (st.ln() + sr.ln())
    }
}

/// The bank of models and their probabilities.
#[derive(Debug, Clone)]
pub struct MultiModelFilter {
    cfg: MultiModelConfig,
    models: Vec<Model>,
    /// Model probabilities (sum 1).
    weights: Vec<f64>,
    stamp_s: f64,
}

impl MultiModelFilter {
    /// A filter without a track yet, one model per entry of `cfg.process_noise`.
    pub fn new(cfg: MultiModelConfig) -> Self {
        Self { cfg, models: Vec::new(), weights: Vec::new(), stamp_s: 0.0 }
    }

    /// Forgets the track.
    pub fn reset(&mut self) {
        self.models.clear();
        self.weights.clear();
    }

    /// Model probabilities, in the order of the profile's process-noise lists (empty before
    /// the first measurement).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    fn variances(&self) -> (f64, f64) {
        (self.cfg.noise_mm.powi(2).max(1e-12), self.cfg.noise_rad.powi(2).max(1e-18))
    }

    /// Folds in `m` (finite, and later than the last measurement: the caller checks) and
    /// returns the mixed estimate.
    pub fn update(&mut self, m: &PoseMeasurement) -> BoardEstimate {
        let (var_t, var_r) = self.variances();
        if self.models.is_empty() {
            let qs = if self.cfg.process_noise.is_empty() {
                vec![FALLBACK_PROCESS_NOISE]
            } else {
                self.cfg.process_noise.clone()
            };
            self.models = qs.iter().map(|&(qt, qr)| Model::start(m, qt, qr, var_t, var_r)).collect();
            self.weights = vec![1.0 / self.models.len() as f64; self.models.len()];
            self.stamp_s = m.stamp_s;
            return self.mixed();
        }
        let dt_s = m.stamp_s - self.stamp_s;
        let log_lik: Vec<f64> =
            self.models.iter_mut().map(|model| model.update(m, dt_s, self.stamp_s, var_t, var_r)).collect();
        self.stamp_s = m.stamp_s;
        let n = self.models.len();
        if n > 1 {
            let stay = 1.0 - self.cfg.switch_probability;
            let switch = self.cfg.switch_probability / (n - 1) as f64;
            // Prior of each model this frame (Markov switching), times its likelihood.
            let best = log_lik.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mut post: Vec<f64> = (0..n)
                .map(|j| {
                    let prior = self.weights[j] * stay + (1.0 - self.weights[j]) * switch;
                    prior * (log_lik[j] - best).exp()
                })
                .collect();
            let sum: f64 = post.iter().sum();
            if sum.is_finite() && sum > 0.0 {
                post.iter_mut().for_each(|w| *w /= sum);
            } else {
                post = vec![1.0 / n as f64; n];
            }
            self.weights = post;
        }
        self.mixed()
    }

    /// The probability-weighted mix of the models' estimates (rotations averaged in the
    /// tangent space of the most probable model's rotation).
    fn mixed(&self) -> BoardEstimate {
        let Some((best, _)) = self
            .weights
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.partial_cmp(b.1).unwrap_or(std::cmp::Ordering::Equal))
        else {
            return BoardEstimate::untracked(Isometry3::identity(), self.stamp_s);
        };
        let anchor = self.models[best].base_from_board.rotation;
        let (mut t, mut v, mut w, mut dr) =
            (Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        for (model, &p) in self.models.iter().zip(&self.weights) {
            t += model.base_from_board.translation.vector * p;
            v += model.velocity_mm_s * p;
            w += model.rate_rad_s * p;
            dr += (model.base_from_board.rotation * anchor.inverse()).scaled_axis() * p;
        }
        BoardEstimate {
            base_from_board: Isometry3::from_parts(
                Translation3::from(t),
                UnitQuaternion::from_scaled_axis(dr) * anchor,
            ),
            linear_velocity_mm_s: v,
            angular_velocity_rad_s: w,
            stamp_s: self.stamp_s,
            tracked: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> MultiModelConfig {
        MultiModelConfig {
            process_noise: vec![(0.1, 1e-5), (1000.0, 0.1)],
            switch_probability: 0.02,
            noise_mm: 0.2,
            noise_rad: 0.1f64.to_radians(),
        }
    }

    fn gaussian(rng: &mut fastrand::Rng) -> f64 {
        let u1 = rng.f64().max(f64::MIN_POSITIVE);
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * rng.f64()).cos()
    }

    fn noisy(x_mm: f64, t_s: f64, rng: &mut fastrand::Rng) -> PoseMeasurement {
        let n = Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng)) * 0.2;
        PoseMeasurement {
            base_from_board: Isometry3::translation(x_mm + n.x, n.y, 500.0 + n.z),
            stamp_s: t_s,
        }
    }

    #[test]
    fn the_kalman_covariance_update_matches_the_textbook_formula() {
        let p = Matrix2::new(4.0, 1.0, 1.0, 9.0);
        let (k, s, c) = update_cov(&p, 1.0);
        assert!((s - 5.0).abs() < 1e-12);
        assert!((k - Vector2::new(0.8, 0.2)).norm() < 1e-12);
        // (I − K H) P
        let expected = (Matrix2::identity() - Matrix2::new(k[0], 0.0, k[1], 0.0)) * p;
        assert!((c - expected).norm() < 1e-12);
    }

    #[test]
    fn a_still_board_is_averaged_by_the_still_model_and_a_push_switches_to_the_moving_one() {
        let mut f = MultiModelFilter::new(cfg());
        let mut rng = fastrand::Rng::with_seed(11);
        let mut sq = 0.0;
        for i in 0..150 {
            let e = f.update(&noisy(0.0, i as f64 / 30.0, &mut rng));
            if i >= 60 {
                sq += e.base_from_board.translation.vector.x.powi(2);
            }
        }
        // Far below the 0.2 mm noise of one frame.
        let rms = (sq / 90.0).sqrt();
        assert!(rms < 0.07, "still board estimate rms {rms} mm");
        assert!(f.weights()[0] > 0.9, "{:?}", f.weights());
        // Now 40 mm/s along x: within 6 frames the moving model dominates and the velocity
        // estimate is within 25 % of the truth.
        let t0 = 150.0 / 30.0;
        let mut e = None;
        for i in 0..6 {
            let t = t0 + i as f64 / 30.0;
            e = Some(f.update(&noisy(40.0 * (t - t0), t, &mut rng)));
        }
        let e = e.unwrap();
        assert!(f.weights()[1] > 0.9, "{:?}", f.weights());
        assert!((e.linear_velocity_mm_s.x - 40.0).abs() < 10.0, "{e:?}");
    }

    #[test]
    fn a_rotation_is_followed() {
        let mut f = MultiModelFilter::new(cfg());
        let rate = 0.4; // rad/s about base z
        let mut e = None;
        for i in 0..90 {
            let t = i as f64 / 30.0;
            let pose = Isometry3::from_parts(
                Translation3::new(0.0, 0.0, 500.0),
                UnitQuaternion::from_scaled_axis(Vector3::z() * (rate * t)),
            );
            e = Some(f.update(&PoseMeasurement { base_from_board: pose, stamp_s: t }));
        }
        let e = e.unwrap();
        assert!((e.angular_velocity_rad_s.z - rate).abs() < 0.01, "{e:?}");
        assert!((e.base_from_board.rotation.angle() - rate * 89.0 / 30.0).abs() < 1e-3);
    }
}
