//! The learned DMP and its fit: batch least squares with a small ridge term on the normalised,
//! phase-gated basis (targets f = τ²ÿ − α_y(β_y(g − y) − τẏ), weights in the demo frame, no
//! (g − y0) factor, so closed strokes and dots fit like any other). Deterministic.

use nalgebra::{DMatrix, Dyn, SVD};
use serde::{Deserialize, Serialize};

use super::basis::Basis;
use super::demo::Demo;
use super::frame::{DEGENERATE_SPAN_MM, Frame};
use super::{DmpError, check_finite};
use crate::profile::{DmpConfig, Integrator};

/// A discrete DMP learned from one demo (positions mm in the demo frame, time s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dmp {
    /// Dimension D (2 for board strokes).
    pub dim: usize,
    /// Temporal scale τ = the execution time, s (the demo's duration unless rescaled).
    pub tau_s: f64,
    /// Demo start y0, mm (demo frame).
    pub start_mm: Vec<f64>,
    /// Demo goal g, mm (demo frame).
    pub goal_mm: Vec<f64>,
    /// Largest extent of the demo over its axes, mm (sets the closed-stroke threshold).
    pub extent_mm: f64,
    /// Spring gain α_y.
    pub alpha_y: f64,
    /// Damper gain β_y.
    pub beta_y: f64,
    /// Phase decay α_x.
    pub alpha_x: f64,
    /// Phase-stopping gain α_px, 1/mm² (0 = off).
    pub phase_stop_gain: f64,
    /// Integrator used by [`Dmp::step`].
    pub integrator: Integrator,
    /// The basis over the phase.
    pub basis: Basis,
    /// Weights, basis-major: `weights[i*dim + d]` (mm·s⁰; forcing units mm, as τ²ÿ).
    pub weights: Vec<f64>,
}

impl Dmp {
    /// Fits a DMP to `demo` with the gains, basis and ridge of `cfg`.
    pub fn fit(demo: &Demo, cfg: &DmpConfig) -> Result<Dmp, DmpError> {
        demo.validate()?;
        check_config(cfg)?;
        let n = demo.len();
        let dim = demo.dim();
        let t0 = demo.t_s[0];
        let tau = demo.t_s[n - 1] - t0;
        let basis = Basis::new(cfg.basis_count, cfg.alpha_x, cfg.width_overlap)?;
        let nb = basis.len();
        let start = demo.y_mm[0].clone();
        let goal = demo.y_mm[n - 1].clone();
        let (ay, by) = (cfg.alpha_y, cfg.beta_y);

        // Normal equations A w = B, A = ΦᵀΦ (nb×nb), B = ΦᵀF (nb×dim).
        let mut a = vec![0.0; nb * nb];
        let mut b = vec![0.0; nb * dim];
        let mut act = vec![0.0; nb];
        let mut target = vec![0.0; dim];
        for k in 0..n {
            let x = (-cfg.alpha_x * (demo.t_s[k] - t0) / tau).exp();
            let (lo, hi) = basis.activations(x, &mut act);
            for i in lo..hi {
                act[i] *= x;
            }
            let (y, yd, ydd) = (&demo.y_mm[k], &demo.yd[k], &demo.ydd[k]);
            for d in 0..dim {
                target[d] = tau * tau * ydd[d] - ay * (by * (goal[d] - y[d]) - tau * yd[d]);
            }
            for i in lo..hi {
                let pi = act[i];
                for j in i..hi {
                    a[i * nb + j] += pi * act[j];
                }
                for d in 0..dim {
                    b[i * dim + d] += pi * target[d];
                }
            }
        }
        for i in 0..nb {
            for j in 0..i {
                a[i * nb + j] = a[j * nb + i];
            }
        }
        let max_diag = (0..nb).map(|i| a[i * nb + i]).fold(0.0, f64::max);
        let lambda = cfg.ridge * max_diag;
        for i in 0..nb {
            a[i * nb + i] += lambda;
        }
        let am = DMatrix::from_row_slice(nb, nb, &a);
        let bm = DMatrix::from_row_slice(nb, dim, &b);
        let w = match am.clone().cholesky() {
            Some(ch) => ch.solve(&bm),
            None => {
                let svd: SVD<f64, Dyn, Dyn> = am.svd(true, true);
                svd.solve(&bm, 1e-12 * max_diag.max(f64::MIN_POSITIVE)).map_err(|_| DmpError::Singular)?
            }
        };
        let mut weights = vec![0.0; nb * dim];
        for i in 0..nb {
            for d in 0..dim {
                weights[i * dim + d] = w[(i, d)];
            }
        }
        check_finite(&weights, "fitted weights").map_err(|_| DmpError::Singular)?;
        let extent_mm = (0..dim)
            .map(|d| {
                let (lo, hi) = demo
                    .y_mm
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| (lo.min(y[d]), hi.max(y[d])));
                hi - lo
            })
            .fold(0.0, f64::max);
        Ok(Dmp {
            dim,
            tau_s: tau,
            start_mm: start,
            goal_mm: goal,
            extent_mm,
            alpha_y: ay,
            beta_y: by,
            alpha_x: cfg.alpha_x,
            phase_stop_gain: cfg.phase_stop_gain,
            integrator: cfg.integrator,
            basis,
            weights,
        })
    }

    /// Execution time τ, s.
    pub fn duration_s(&self) -> f64 {
        self.tau_s
    }

    /// Temporal scaling: the same DMP executed in `duration_s` seconds (τ' = duration_s).
    pub fn set_duration_s(&mut self, duration_s: f64) -> Result<(), DmpError> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(DmpError::Config(format!("duration must be > 0 s, got {duration_s}")));
        }
        self.tau_s = duration_s;
        Ok(())
    }

    /// Demo start, mm (demo frame).
    pub fn start_mm(&self) -> &[f64] {
        &self.start_mm
    }

    /// Demo goal, mm (demo frame).
    pub fn goal_mm(&self) -> &[f64] {
        &self.goal_mm
    }

    /// Dimension D.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The frame (eqs 7–9) that moves this DMP's start and goal to `new_start`/`new_goal` (mm),
    /// with the closed-stroke fallback s = 1, R = I when |g0 − y00| < 1e-6 × the stroke extent.
    pub fn frame_to(&self, new_start: &[f64], new_goal: &[f64]) -> Result<Frame, DmpError> {
        let eps = (1e-6 * self.extent_mm).max(DEGENERATE_SPAN_MM);
        Frame::from_start_goal_eps(&self.start_mm, &self.goal_mm, new_start, new_goal, eps, 1.0)
    }

    /// Checks a deserialised DMP (shapes and values), so stepping it cannot panic.
    pub fn validate(&self) -> Result<(), DmpError> {
        let nb = self.basis.len();
        if self.dim == 0 {
            return Err(DmpError::Dimension { what: "DMP".into(), expected: 1, got: 0 });
        }
        for (len, what) in [(self.start_mm.len(), "start"), (self.goal_mm.len(), "goal")] {
            if len != self.dim {
                return Err(DmpError::Dimension { what: what.into(), expected: self.dim, got: len });
            }
        }
        if nb == 0 || self.basis.widths.len() != nb {
            return Err(DmpError::Config(
                "basis centres and widths must be non-empty and equal in length".into(),
            ));
        }
        if self.weights.len() != nb * self.dim {
            return Err(DmpError::Dimension {
                what: "weights".into(),
                expected: nb * self.dim,
                got: self.weights.len(),
            });
        }
        check_finite(&self.weights, "weights")?;
        check_finite(&self.start_mm, "start")?;
        check_finite(&self.goal_mm, "goal")?;
        check_finite(&self.basis.centres, "basis centres")?;
        check_finite(&self.basis.widths, "basis widths")?;
        if self.basis.centres.windows(2).any(|c| c[1] >= c[0]) || self.basis.widths.iter().any(|w| *w <= 0.0)
        {
            return Err(DmpError::Config("basis centres must decrease strictly and widths be > 0".into()));
        }
        for (v, what) in [
            (self.tau_s, "tau_s"),
            (self.alpha_y, "alpha_y"),
            (self.beta_y, "beta_y"),
            (self.alpha_x, "alpha_x"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DmpError::Config(format!("{what} must be > 0, got {v}")));
            }
        }
        if !(self.phase_stop_gain.is_finite() && self.phase_stop_gain >= 0.0) {
            return Err(DmpError::Config(format!(
                "phase_stop_gain must be ≥ 0, got {}",
                self.phase_stop_gain
            )));
        }
        Ok(())
    }
}

/// Range checks of the gains used by a fit.
pub(crate) fn check_config(cfg: &DmpConfig) -> Result<(), DmpError> {
    for (v, what) in [(cfg.alpha_y, "alpha_y"), (cfg.beta_y, "beta_y"), (cfg.alpha_x, "alpha_x")] {
        if !(v.is_finite() && v > 0.0) {
            return Err(DmpError::Config(format!("{what} must be > 0, got {v}")));
        }
    }
    if !(cfg.ridge.is_finite() && cfg.ridge >= 0.0) {
        return Err(DmpError::Config(format!("ridge must be ≥ 0, got {}", cfg.ridge)));
    }
    if !(cfg.phase_stop_gain.is_finite() && cfg.phase_stop_gain >= 0.0) {
        return Err(DmpError::Config(format!("phase_stop_gain must be ≥ 0, got {}", cfg.phase_stop_gain)));
    }
    Ok(())
}
