//! Running a DMP: the state (preallocated, so [`Dmp::step`] does not allocate), RK4 or
//! semi-implicit Euler with sub-steps so that α_y·h/τ ≤ 1, the phase in closed form over each
//! sub-step, optional phase stopping, and rollouts for previews.
//!
//! Each call to `step` advances the DMP's own clock by `dt_s`, independent of how often the
//! controller calls it. The state lives in the output frame of the [`Frame`] passed to `step`:
//! the goal is L·g0 + t and the forcing L·f0(x), so a constant frame gives exactly L·y + t of the
//! demo-frame run, and a frame changing mid-stroke is followed smoothly (paper style, world-frame
//! online update). To write in board coordinates regardless of the board's motion, step with
//! `Frame::identity` and map the position through the current `base_from_board` instead.
//!
//! Phase stopping (gain α_px = `Dmp::phase_stop_gain`, 1/mm²): with a measured pen position ỹ
//! the whole system runs at τ_eff = τ·(1 + α_px‖ỹ − y‖²), held over one `step` call, so
//! τ_eff·ẋ = −α_x·x: the phase (and with it the commanded motion) slows and freezes while the pen
//! lags or is blocked, and the stroke resumes where it stopped when the pen is released.

use super::fit::Dmp;
use super::frame::Frame;
use super::{DmpError, check_finite};
use crate::profile::Integrator;

/// Sub-step bound: α_y·h/τ_eff ≤ this (RK4 is stable to 2.785, semi-implicit Euler to ~1.75).
const MAX_STIFFNESS: f64 = 1.0;
/// Longest accepted `dt_s` of one step call, s.
const MAX_DT_S: f64 = 3600.0;

/// The state of a running DMP (output frame, mm and mm/s) and its scratch buffers.
#[derive(Debug, Clone, PartialEq)]
pub struct DmpState {
    y: Vec<f64>,
    /// Scaled velocity v = τ·ẏ, mm.
    v: Vec<f64>,
    x: f64,
    t: f64,
    tau_eff: f64,
    // scratch
    f_x0: Vec<f64>,
    f_cached_at: f64,
    f_mid: Vec<f64>,
    f_end: Vec<f64>,
    lf0: Vec<f64>,
    lfm: Vec<f64>,
    lf1: Vec<f64>,
    goal: Vec<f64>,
}

impl DmpState {
    fn new(dmp: &Dmp, y: Vec<f64>) -> Self {
        let d = dmp.dim;
        Self {
            y,
            v: vec![0.0; d],
            x: 1.0,
            t: 0.0,
            tau_eff: dmp.tau_s,
            f_x0: vec![0.0; d],
            f_cached_at: f64::NAN,
            f_mid: vec![0.0; d],
            f_end: vec![0.0; d],
            lf0: vec![0.0; d],
            lfm: vec![0.0; d],
            lf1: vec![0.0; d],
            goal: vec![0.0; d],
        }
    }

    /// Position y, mm, in the output frame of the last step (the start frame before any step).
    pub fn position(&self) -> &[f64] {
        &self.y
    }

    /// Velocity ẏ = v/τ_eff, mm/s, in the output frame, written into `out`.
    pub fn velocity_into(&self, out: &mut [f64]) {
        for (o, v) in out.iter_mut().zip(&self.v) {
            *o = v / self.tau_eff;
        }
    }

    /// Velocity ẏ, mm/s, in the output frame.
    pub fn velocity(&self) -> Vec<f64> {
        self.v.iter().map(|v| v / self.tau_eff).collect()
    }

    /// Phase x ∈ (0, 1]: 1 at the start, e^−α_x when the stroke's time τ has run.
    pub fn phase(&self) -> f64 {
        self.x
    }

    /// Time on the DMP's own clock, s (the sum of the `dt_s` stepped).
    pub fn time_s(&self) -> f64 {
        self.t
    }
}

/// A sampled DMP run: times (s) and positions (mm, output frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    /// Dimension D.
    pub dim: usize,
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// Positions, mm, flat: sample k is `y_mm[k*dim..(k+1)*dim]`.
    pub y_mm: Vec<f64>,
}

impl Rollout {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Position of sample `k`, mm.
    pub fn point(&self, k: usize) -> &[f64] {
        &self.y_mm[k * self.dim..(k + 1) * self.dim]
    }

    /// (t, y) pairs.
    pub fn iter(&self) -> impl Iterator<Item = (f64, &[f64])> {
        self.t_s.iter().copied().zip(self.y_mm.chunks_exact(self.dim.max(1)))
    }
}

impl Dmp {
    /// A state at the demo start (demo frame), at rest, phase 1.
    pub fn initial_state(&self) -> DmpState {
        DmpState::new(self, self.start_mm.clone())
    }

    /// A state at the demo start mapped into `frame`, at rest, phase 1.
    pub fn initial_state_in(&self, frame: &Frame) -> Result<DmpState, DmpError> {
        self.check_frame(frame)?;
        Ok(DmpState::new(self, frame.apply(&self.start_mm)))
    }

    /// A state at `position_mm` (output frame), at rest, phase 1: starting from where the pen is.
    pub fn initial_state_at(&self, position_mm: &[f64]) -> Result<DmpState, DmpError> {
        if position_mm.len() != self.dim {
            return Err(DmpError::Dimension {
                what: "start position".into(),
                expected: self.dim,
                got: position_mm.len(),
            });
        }
        check_finite(position_mm, "start position")?;
        Ok(DmpState::new(self, position_mm.to_vec()))
    }

    /// Resets `state` to the demo start mapped into `frame`, at rest, phase 1, clock 0, reusing its
    /// buffers (no allocation).
    pub fn reset_state(&self, state: &mut DmpState, frame: &Frame) -> Result<(), DmpError> {
        self.check_frame(frame)?;
        self.check_state(state)?;
        frame.apply_into(&self.start_mm, &mut state.y);
        state.v.iter_mut().for_each(|v| *v = 0.0);
        state.x = 1.0;
        state.t = 0.0;
        state.tau_eff = self.tau_s;
        state.f_cached_at = f64::NAN;
        Ok(())
    }

    /// Whether the stroke's time has run: the phase has reached e^−α_x (the end of the demo).
    /// The position then is within the fit error of the goal and converges to it.
    pub fn is_done(&self, state: &DmpState) -> bool {
        state.x <= (-self.alpha_x).exp() * (1.0 + 1e-9)
    }

    /// Shapes the step relies on (cheap; the fields are public, so checked on every call).
    fn check_state(&self, state: &DmpState) -> Result<(), DmpError> {
        let nb = self.basis.centres.len();
        if self.basis.widths.len() != nb
            || self.weights.len() != nb * self.dim
            || self.goal_mm.len() != self.dim
        {
            return Err(DmpError::Config("DMP basis, weights and goal shapes disagree".into()));
        }
        if state.y.len() != self.dim || state.f_x0.len() != self.dim {
            return Err(DmpError::Dimension { what: "state".into(), expected: self.dim, got: state.y.len() });
        }
        Ok(())
    }

    fn check_frame(&self, frame: &Frame) -> Result<(), DmpError> {
        if frame.dim() != self.dim {
            return Err(DmpError::Dimension { what: "frame".into(), expected: self.dim, got: frame.dim() });
        }
        Ok(())
    }

    /// Advances `state` by `dt_s` on the DMP's clock in the output frame `frame`, sub-stepping so
    /// that α_y·h/τ_eff ≤ 1. `measured` is the pen position (mm, same frame) for phase stopping,
    /// used when `phase_stop_gain > 0`. Allocation-free.
    pub fn step(
        &self,
        state: &mut DmpState,
        dt_s: f64,
        frame: &Frame,
        measured: Option<&[f64]>,
    ) -> Result<(), DmpError> {
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= MAX_DT_S) {
            return Err(DmpError::Step(format!("dt must be in (0, {MAX_DT_S}] s, got {dt_s}")));
        }
        self.check_frame(frame)?;
        self.check_state(state)?;
        let mut coupling = 1.0;
        if let Some(m) = measured {
            if m.len() != self.dim {
                return Err(DmpError::Dimension {
                    what: "measured position".into(),
                    expected: self.dim,
                    got: m.len(),
                });
            }
            check_finite(m, "measured position")?;
            if self.phase_stop_gain > 0.0 {
                let e2: f64 = m.iter().zip(&state.y).map(|(a, b)| (a - b) * (a - b)).sum();
                coupling = 1.0 + self.phase_stop_gain * e2;
            }
        }
        let tau = self.tau_s * coupling;
        state.tau_eff = tau;
        frame.apply_into(&self.goal_mm, &mut state.goal);
        let n_sub = (self.alpha_y * dt_s / tau / MAX_STIFFNESS).ceil().max(1.0) as usize;
        let h = dt_s / n_sub as f64;
        let e_half = (-self.alpha_x * 0.5 * h / tau).exp();
        let e_full = e_half * e_half;
        match self.integrator {
            Integrator::Rk4 => {
                for _ in 0..n_sub {
                    self.rk4_substep(state, frame, h, tau, e_half, e_full);
                }
            }
            Integrator::Euler => {
                for _ in 0..n_sub {
                    self.euler_substep(state, frame, h, tau, e_full);
                }
            }
        }
        state.t += dt_s;
        Ok(())
    }

    #[inline]
    fn forcing_at_x0(&self, state: &mut DmpState) {
        if state.f_cached_at != state.x {
            self.basis.forcing(state.x, &self.weights, self.dim, &mut state.f_x0);
            state.f_cached_at = state.x;
        }
    }

    #[inline]
    fn rk4_substep(&self, s: &mut DmpState, frame: &Frame, h: f64, tau: f64, e_half: f64, e_full: f64) {
        let dim = self.dim;
        let x0 = s.x;
        let (xm, x1) = (x0 * e_half, x0 * e_full);
        self.forcing_at_x0(s);
        self.basis.forcing(xm, &self.weights, dim, &mut s.f_mid);
        self.basis.forcing(x1, &self.weights, dim, &mut s.f_end);
        frame.linear_into(&s.f_x0, &mut s.lf0);
        frame.linear_into(&s.f_mid, &mut s.lfm);
        frame.linear_into(&s.f_end, &mut s.lf1);
        let (ay, by) = (self.alpha_y, self.beta_y);
        let inv_tau = 1.0 / tau;
        let (hh, h6) = (0.5 * h, h / 6.0);
        for d in 0..dim {
            let (y, v, g) = (s.y[d], s.v[d], s.goal[d]);
            let acc = |y: f64, v: f64, f: f64| (ay * (by * (g - y) - v) + f) * inv_tau;
            let k1y = v * inv_tau;
            let k1v = acc(y, v, s.lf0[d]);
            let (y2, v2) = (y + hh * k1y, v + hh * k1v);
            let k2y = v2 * inv_tau;
            let k2v = acc(y2, v2, s.lfm[d]);
            let (y3, v3) = (y + hh * k2y, v + hh * k2v);
            let k3y = v3 * inv_tau;
            let k3v = acc(y3, v3, s.lfm[d]);
            let (y4, v4) = (y + h * k3y, v + h * k3v);
            let k4y = v4 * inv_tau;
            let k4v = acc(y4, v4, s.lf1[d]);
            s.y[d] = y + h6 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
            s.v[d] = v + h6 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        s.x = x1;
        // f_end is the forcing at the new phase: keep it for the next sub-step.
        std::mem::swap(&mut s.f_x0, &mut s.f_end);
        s.f_cached_at = x1;
    }

    #[inline]
    fn euler_substep(&self, s: &mut DmpState, frame: &Frame, h: f64, tau: f64, e_full: f64) {
        self.forcing_at_x0(s);
        frame.linear_into(&s.f_x0, &mut s.lf0);
        let (ay, by) = (self.alpha_y, self.beta_y);
        for d in 0..self.dim {
            let acc = (ay * (by * (s.goal[d] - s.y[d]) - s.v[d]) + s.lf0[d]) / tau;
            s.v[d] += h * acc;
            s.y[d] += h * s.v[d] / tau;
        }
        s.x *= e_full;
    }

    /// Runs the DMP from its start (mapped into `frame`) for its duration τ in steps of `dt_s`:
    /// samples at t = 0, dt, 2dt, … up to the first t ≥ τ − 1e-9 s.
    pub fn rollout(&self, dt_s: f64, frame: &Frame) -> Result<Rollout, DmpError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(DmpError::Step(format!("rollout dt must be > 0 s, got {dt_s}")));
        }
        let steps = ((self.tau_s - 1e-9) / dt_s).ceil().max(0.0) as usize;
        if steps > 50_000_000 {
            return Err(DmpError::Step(format!("rollout of {steps} steps is too long (dt {dt_s} s)")));
        }
        let times: Vec<f64> = (0..=steps).map(|k| k as f64 * dt_s).collect();
        self.rollout_at(&times, frame)
    }

    /// Runs the DMP from its start (mapped into `frame`) and samples it at `times_s` (increasing,
    /// the first is the start time 0 or later; each interval is one `step` call).
    pub fn rollout_at(&self, times_s: &[f64], frame: &Frame) -> Result<Rollout, DmpError> {
        let mut state = self.initial_state_in(frame)?;
        let mut out = Rollout { dim: self.dim, t_s: Vec::with_capacity(times_s.len()), y_mm: Vec::new() };
        out.y_mm.reserve(times_s.len() * self.dim);
        let mut t = 0.0;
        for &tk in times_s {
            if !tk.is_finite() || tk < t {
                return Err(DmpError::Step(format!(
                    "rollout times must be finite and increasing, got {tk} after {t}"
                )));
            }
            if tk > t {
                self.step(&mut state, tk - t, frame, None)?;
                t = tk;
            }
            out.t_s.push(tk);
            out.y_mm.extend_from_slice(state.position());
        }
        Ok(out)
    }
}
