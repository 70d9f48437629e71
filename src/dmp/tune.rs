//! Tuning support for the console: refit a stroke with changed gains (α_y, β_y, α_x, basis
//! count, overlap, writing speed) and get its reproduction and errors, fast enough to redraw on
//! every key press (a typical stroke refits and rolls out in well under a millisecond).

use super::DmpError;
use super::demo::Demo;
use super::fit::Dmp;
use super::frame::Frame;
use super::integrate::Rollout;
use crate::profile::DmpConfig;

/// A refitted DMP, its rollout at the demo's sample times, and its errors against the demo (mm).
#[derive(Debug, Clone, PartialEq)]
pub struct Reproduction {
    /// The refitted DMP.
    pub dmp: Dmp,
    /// The rollout at the demo's timestamps (demo frame, mm).
    pub rollout: Rollout,
    /// Root-mean-square Euclidean error over the samples, mm.
    pub rmse_mm: f64,
    /// Largest Euclidean error, mm.
    pub max_mm: f64,
    /// Euclidean error of the last sample, mm.
    pub end_mm: f64,
}

/// Fits `demo` with `cfg` and reproduces it.
pub fn refit(demo: &Demo, cfg: &DmpConfig) -> Result<Reproduction, DmpError> {
    let dmp = Dmp::fit(demo, cfg)?;
    reproduce(dmp, demo)
}

/// Rebuilds the demo from a board-mm path (so speed and timing changes apply), then refits.
pub fn refit_path(
    path_mm: &[[f64; 2]],
    widths: Option<&[f64]>,
    cfg: &DmpConfig,
) -> Result<(Demo, Reproduction), DmpError> {
    let demo = Demo::from_path_mm(path_mm, widths, cfg)?;
    let r = refit(&demo, cfg)?;
    Ok((demo, r))
}

/// Rolls `dmp` out at the demo's timestamps (identity frame) and measures its errors.
pub fn reproduce(dmp: Dmp, demo: &Demo) -> Result<Reproduction, DmpError> {
    let t0 = demo.t_s.first().copied().ok_or(DmpError::Empty)?;
    let times: Vec<f64> = demo.t_s.iter().map(|t| t - t0).collect();
    let rollout = dmp.rollout_at(&times, &Frame::identity(dmp.dim))?;
    let (rmse_mm, max_mm, end_mm) = errors(&rollout, demo);
    Ok(Reproduction { dmp, rollout, rmse_mm, max_mm, end_mm })
}

/// (RMSE, max, end) Euclidean errors of a rollout against the demo, sample by sample, mm.
pub fn errors(rollout: &Rollout, demo: &Demo) -> (f64, f64, f64) {
    let n = rollout.len().min(demo.len());
    if n == 0 {
        return (0.0, 0.0, 0.0);
    }
    let (mut sum, mut max, mut last) = (0.0, 0.0f64, 0.0);
    for k in 0..n {
        let e2: f64 = rollout.point(k).iter().zip(&demo.y_mm[k]).map(|(a, b)| (a - b) * (a - b)).sum();
        sum += e2;
        max = max.max(e2.sqrt());
        last = e2.sqrt();
    }
    ((sum / n as f64).sqrt(), max, last)
}
