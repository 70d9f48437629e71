//! Gaussian basis functions ψ_i(x) = exp(−h_i (x − c_i)²) over the phase x ∈ (0, 1], with
//! centres evenly spaced in time (c_i = exp(−α_x·i/(N−1)), the phase at t = i·τ/(N−1)) and widths
//! from a neighbour-overlap height: ψ_i and ψ_{i+1} intersect at height `overlap`
//! (h_i = −4·ln(overlap)/(c_{i+1} − c_i)², the last width copies its neighbour's).
//!
//! Activations are normalised (ψ_i/Σψ) and computed in the log domain, so they never underflow to
//! 0/0; terms below e^−50 of the largest (relative weight < 2e-22, far below f64 rounding) are
//! skipped, which keeps the live step cheap.

use serde::{Deserialize, Serialize};

use super::DmpError;

/// Terms whose log-activation is this far below the largest are treated as zero.
const LOG_CUTOFF: f64 = -50.0;

/// The basis: centres and widths over the phase (dimensionless).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Basis {
    /// Centres c_i on the phase axis, decreasing from 1.
    pub centres: Vec<f64>,
    /// Widths h_i (1/phase²).
    pub widths: Vec<f64>,
}

impl Basis {
    /// `count` basis functions for phase decay `alpha_x`, neighbours intersecting at `overlap` (0..1).
    pub fn new(count: usize, alpha_x: f64, overlap: f64) -> Result<Self, DmpError> {
        if count == 0 || count > 10_000 {
            return Err(DmpError::Config(format!("basis_count must be 1..=10000, got {count}")));
        }
        if !(alpha_x.is_finite() && alpha_x > 0.0) {
            return Err(DmpError::Config(format!("alpha_x must be > 0, got {alpha_x}")));
        }
        if !(overlap > 0.0 && overlap < 1.0) {
            return Err(DmpError::Config(format!("width_overlap must be in (0, 1), got {overlap}")));
        }
        if count == 1 {
            return Ok(Self { centres: vec![1.0], widths: vec![1.0] });
        }
        let centres: Vec<f64> =
            (0..count).map(|i| (-alpha_x * i as f64 / (count - 1) as f64).exp()).collect();
        let k = -4.0 * overlap.ln();
        let mut widths: Vec<f64> = centres.windows(2).map(|c| k / ((c[1] - c[0]) * (c[1] - c[0]))).collect();
        let last = widths[widths.len() - 1];
        widths.push(last);
        Ok(Self { centres, widths })
    }

    /// Number of basis functions.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Whether there are no basis functions (never true for a built basis).
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Normalised activations ψ_i(x)/Σψ(x) into `out` (length N, zeros where skipped); returns
    /// the index range `lo..hi` outside which all entries are zero. `scratch` is N long.
    pub fn activations(&self, x: f64, out: &mut [f64]) -> (usize, usize) {
        let n = self.len();
        let mut amax = f64::NEG_INFINITY;
        for i in 0..n {
            let d = x - self.centres[i];
            let a = -self.widths[i] * d * d;
            out[i] = a;
            if a > amax {
                amax = a;
            }
        }
        let (mut lo, mut hi, mut sum) = (n, 0, 0.0);
        for (i, o) in out.iter_mut().enumerate().take(n) {
            let d = *o - amax;
            if d < LOG_CUTOFF {
                *o = 0.0;
            } else {
                let e = d.exp();
                *o = e;
                sum += e;
                lo = lo.min(i);
                hi = i + 1;
            }
        }
        // sum ≥ 1 (the largest term is e^0), so the division is safe.
        for o in &mut out[lo..hi] {
            *o /= sum;
        }
        (lo, hi)
    }

    /// f0(x) = x·Σψ_i w_i/Σψ_i for `dim` axes, weights basis-major (`w[i*dim + d]`), into `out`.
    /// `scratch` must be N long. Allocation-free; used by the live step.
    pub fn forcing(&self, x: f64, weights: &[f64], dim: usize, scratch: &mut [f64], out: &mut [f64]) {
        let (lo, hi) = self.activations(x, scratch);
        for o in out.iter_mut() {
            *o = 0.0;
        }
        for i in lo..hi {
            let a = scratch[i] * x;
            let w = &weights[i * dim..(i + 1) * dim];
            for d in 0..dim {
                out[d] += a * w[d];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_intersect_at_the_overlap_height() {
        let b = Basis::new(10, 4.6, 0.8).unwrap();
        let mid = 0.5 * (b.centres[3] + b.centres[4]);
        let p3 = (-b.widths[3] * (mid - b.centres[3]).powi(2)).exp();
        assert!((p3 - 0.8).abs() < 1e-12, "{p3}");
    }

    #[test]
    fn activations_sum_to_one_everywhere() {
        let b = Basis::new(50, 4.605170186, 0.8).unwrap();
        let mut out = vec![0.0; 50];
        for k in 0..=100 {
            let x = k as f64 / 100.0;
            b.activations(x, &mut out);
            let s: f64 = out.iter().sum();
            assert!((s - 1.0).abs() < 1e-12, "x={x} sum={s}");
        }
    }

    #[test]
    fn bad_settings_are_errors() {
        assert!(Basis::new(0, 4.6, 0.8).is_err());
        assert!(Basis::new(5, -1.0, 0.8).is_err());
        assert!(Basis::new(5, 4.6, 1.0).is_err());
        assert!(Basis::new(5, 4.6, f64::NAN).is_err());
    }
}
