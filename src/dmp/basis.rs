//! Gaussian basis functions ψ_i(x) = exp(−h_i (x − c_i)²) over the phase x ∈ (0, 1], with
//! centres evenly spaced in time (c_i = exp(−α_x·i/(N−1)), the phase at t = i·τ/(N−1)) and widths
//! from a neighbour-overlap height: ψ_i and ψ_{i+1} intersect at height `overlap`
//! (h_i = −4·ln(overlap)/(c_{i+1} − c_i)², the last width copies its neighbour's).
//!
//! Activations are normalised (ψ_i/Σψ) and computed in the log domain, so they never underflow to
//! 0/0; terms below e^−36 of the largest (relative weight < 2.3e-16, below f64 rounding of the
//! largest term) are skipped, which keeps the live step cheap.

use serde::{Deserialize, Serialize};

use super::DmpError;

/// Terms whose log-activation is this far below the largest are treated as zero.
const LOG_CUTOFF: f64 = -36.0;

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

    #[inline]
    fn arg(&self, i: usize, x: f64) -> f64 {
        let d = x - self.centres[i];
        -self.widths[i] * d * d
    }

    /// The index of the largest log-activation at `x` and its value. The log-activations are
    /// unimodal in i (centres decrease, widths grow as 1/c²), so a binary search for x among the
    /// centres and a short hill-climb find it.
    #[inline]
    fn peak(&self, x: f64) -> (usize, f64) {
        let n = self.len();
        let mut j = self.centres.partition_point(|&c| c > x).min(n - 1);
        let mut aj = self.arg(j, x);
        while j > 0 {
            let a = self.arg(j - 1, x);
            if a > aj {
                j -= 1;
                aj = a;
            } else {
                break;
            }
        }
        while j + 1 < n {
            let a = self.arg(j + 1, x);
            if a > aj {
                j += 1;
                aj = a;
            } else {
                break;
            }
        }
        (j, aj)
    }

    /// Visits every term within [`LOG_CUTOFF`] of the peak, from the peak outwards, with its
    /// un-normalised activation e^(a_i − a_max) (the peak's is exactly 1); returns `lo..hi` and the sum.
    #[inline]
    fn visit(&self, x: f64, mut f: impl FnMut(usize, f64)) -> (usize, usize, f64) {
        let (j, amax) = self.peak(x);
        f(j, 1.0);
        let mut sum = 1.0;
        let mut lo = j;
        while lo > 0 {
            let d = self.arg(lo - 1, x) - amax;
            if d < LOG_CUTOFF {
                break;
            }
            lo -= 1;
            let e = d.exp();
            sum += e;
            f(lo, e);
        }
        let mut hi = j + 1;
        while hi < self.len() {
            let d = self.arg(hi, x) - amax;
            if d < LOG_CUTOFF {
                break;
            }
            let e = d.exp();
            sum += e;
            f(hi, e);
            hi += 1;
        }
        (lo, hi, sum)
    }

    /// Normalised activations ψ_i(x)/Σψ(x) into `out` (length N, zeros outside the returned
    /// index range `lo..hi`).
    pub fn activations(&self, x: f64, out: &mut [f64]) -> (usize, usize) {
        out.iter_mut().for_each(|o| *o = 0.0);
        if self.is_empty() {
            return (0, 0);
        }
        let (lo, hi, sum) = self.visit(x, |i, e| out[i] = e);
        for o in &mut out[lo..hi] {
            *o /= sum;
        }
        (lo, hi)
    }

    /// f0(x) = x·Σψ_i w_i/Σψ_i for `dim` axes, weights basis-major (`w[i*dim + d]`, N·dim long),
    /// into `out` (dim long). Allocation-free; used by the live step.
    #[inline]
    pub fn forcing(&self, x: f64, weights: &[f64], dim: usize, out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        if self.is_empty() {
            return;
        }
        let (_, _, sum) = self.visit(x, |i, e| {
            for (o, w) in out.iter_mut().zip(&weights[i * dim..(i + 1) * dim]) {
                *o += e * w;
            }
        });
        let scale = x / sum;
        out.iter_mut().for_each(|o| *o *= scale);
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
        let w: Vec<f64> = (0..50).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut f = [0.0];
        for k in 0..=100 {
            let x = k as f64 / 100.0;
            b.activations(x, &mut out);
            let s: f64 = out.iter().sum();
            assert!((s - 1.0).abs() < 1e-12, "x={x} sum={s}");
            // Against the full, untruncated sum.
            let psi: Vec<f64> = (0..50).map(|i| (-b.widths[i] * (x - b.centres[i]).powi(2)).exp()).collect();
            let full = x * psi.iter().zip(&w).map(|(p, w)| p * w).sum::<f64>() / psi.iter().sum::<f64>();
            b.forcing(x, &w, 1, &mut f);
            if psi.iter().sum::<f64>() > 1e-200 {
                assert!((f[0] - full).abs() < 1e-12 * (1.0 + full.abs()), "x={x}: {} vs {full}", f[0]);
            }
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
