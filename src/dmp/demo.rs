//! Demos: timed samples (t, y, ẏ, ÿ) a DMP is fitted to, and how a pixel stroke becomes one:
//! image px → board mm ([`BoardMapping`], the whole glyph scaled uniformly and centred in the
//! writing box inside its margin) → arc-length resampling at `sample_step_mm` → a C¹
//! Catmull-Rom path → timing at the profile's writing speed with a smooth start and stop
//! (minimum-jerk progress, optionally paced by the stroke width) → samples every 2 ms.

use serde::{Deserialize, Serialize};

use super::{DmpError, check_finite};
use crate::profile::{BoardConfig, DmpConfig, Timing};

/// Sample period of demos built from paths, s.
pub const DEMO_DT_S: f64 = 0.002;
/// Duration of a dot (a stroke without length), s.
pub const DOT_DURATION_S: f64 = 0.2;
/// Shortest stroke duration, s.
pub const MIN_DURATION_S: f64 = 0.1;
/// Most samples along a path after resampling.
const MAX_PATH_SAMPLES: usize = 200_000;
/// Most time samples of a demo built from a path.
const MAX_TIME_SAMPLES: usize = 20_000;

/// A demonstration: one sample per row, positions in mm (demo frame, `board` for strokes),
/// velocities mm/s, accelerations mm/s², times s (strictly increasing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Demo {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// Positions, mm.
    pub y_mm: Vec<Vec<f64>>,
    /// Velocities, mm/s.
    pub yd: Vec<Vec<f64>>,
    /// Accelerations, mm/s².
    pub ydd: Vec<Vec<f64>>,
}

impl Demo {
    /// A demo from full samples; checked by [`Demo::validate`].
    pub fn new(
        t_s: Vec<f64>,
        y_mm: Vec<Vec<f64>>,
        yd: Vec<Vec<f64>>,
        ydd: Vec<Vec<f64>>,
    ) -> Result<Self, DmpError> {
        let d = Self { t_s, y_mm, yd, ydd };
        d.validate()?;
        Ok(d)
    }

    /// A demo from positions only; velocities and accelerations by finite differences (second
    /// order inside, first order at the ends, like `numpy.gradient`).
    pub fn from_positions(t_s: Vec<f64>, y_mm: Vec<Vec<f64>>) -> Result<Self, DmpError> {
        let n = t_s.len();
        if n == 0 || y_mm.is_empty() {
            return Err(DmpError::Empty);
        }
        if y_mm.len() != n {
            return Err(DmpError::Dimension { what: "demo positions".into(), expected: n, got: y_mm.len() });
        }
        check_finite(&t_s, "demo times")?;
        check_times(&t_s)?;
        let yd = gradient(&t_s, &y_mm)?;
        let ydd = gradient(&t_s, &yd)?;
        Self::new(t_s, y_mm, yd, ydd)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Dimension D (0 when empty).
    pub fn dim(&self) -> usize {
        self.y_mm.first().map_or(0, Vec::len)
    }

    /// Duration (last − first time), s.
    pub fn duration_s(&self) -> f64 {
        match (self.t_s.first(), self.t_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Checks shapes, finiteness, strictly increasing time and a non-zero duration.
    pub fn validate(&self) -> Result<(), DmpError> {
        let n = self.t_s.len();
        if n == 0 {
            return Err(DmpError::Empty);
        }
        let dim = self.dim();
        if dim == 0 {
            return Err(DmpError::Dimension { what: "demo sample".into(), expected: 1, got: 0 });
        }
        for (rows, what) in
            [(&self.y_mm, "positions"), (&self.yd, "velocities"), (&self.ydd, "accelerations")]
        {
            if rows.len() != n {
                return Err(DmpError::Dimension {
                    what: format!("demo {what} (rows)"),
                    expected: n,
                    got: rows.len(),
                });
            }
            for r in rows.iter() {
                if r.len() != dim {
                    return Err(DmpError::Dimension {
                        what: format!("demo {what}"),
                        expected: dim,
                        got: r.len(),
                    });
                }
                if !r.iter().all(|v| v.is_finite()) {
                    return Err(DmpError::NonFinite { what: format!("demo {what}") });
                }
            }
        }
        check_finite(&self.t_s, "demo times")?;
        if n < 2 || self.duration_s() <= 0.0 {
            return Err(DmpError::ZeroDuration);
        }
        check_times(&self.t_s)
    }

    /// A 2-D demo (board mm) from a path: arc-length resampling at `cfg.sample_step_mm`, a
    /// Catmull-Rom path through the samples, then minimum-jerk timing at the mean speed
    /// `cfg.writing_speed_mm_s` (or, with `Timing::Width` and widths given, a pace proportional
    /// to the local width, so the pen is slower where the ink is wider), sampled every
    /// [`DEMO_DT_S`]. A path without length (a dot) stays at its point for [`DOT_DURATION_S`].
    /// `widths` (any unit, > 0) has one entry per point.
    pub fn from_path_mm(
        points: &[[f64; 2]],
        widths: Option<&[f64]>,
        cfg: &DmpConfig,
    ) -> Result<Demo, DmpError> {
        if points.is_empty() {
            return Err(DmpError::Empty);
        }
        for p in points {
            check_finite(p, "stroke point")?;
        }
        if let Some(w) = widths {
            if w.len() != points.len() {
                return Err(DmpError::Dimension {
                    what: "stroke widths".into(),
                    expected: points.len(),
                    got: w.len(),
                });
            }
            if !w.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(DmpError::Config("stroke widths must be finite and > 0".into()));
            }
        }
        if !(cfg.writing_speed_mm_s.is_finite() && cfg.writing_speed_mm_s > 0.0) {
            return Err(DmpError::Config(format!(
                "writing_speed_mm_s must be > 0, got {}",
                cfg.writing_speed_mm_s
            )));
        }
        if !(cfg.sample_step_mm.is_finite() && cfg.sample_step_mm > 0.0) {
            return Err(DmpError::Config(format!("sample_step_mm must be > 0, got {}", cfg.sample_step_mm)));
        }
        // Drop repeated points; keep widths aligned.
        let mut pts: Vec<[f64; 2]> = Vec::with_capacity(points.len());
        let mut wid: Vec<f64> = Vec::with_capacity(points.len());
        for (i, p) in points.iter().enumerate() {
            if pts.last() != Some(p) {
                pts.push(*p);
                wid.push(widths.map_or(1.0, |w| w[i]));
            }
        }
        let mut arc = vec![0.0; pts.len()];
        for i in 1..pts.len() {
            arc[i] = arc[i - 1] + dist(pts[i - 1], pts[i]);
        }
        let length = arc[arc.len() - 1];
        if length <= 1e-9 {
            return dot_demo(pts[0]);
        }
        let segments = (length / cfg.sample_step_mm).ceil().max(1.0);
        if segments > MAX_PATH_SAMPLES as f64 {
            return Err(DmpError::Config(format!(
                "stroke too long for sample_step_mm {}: {length:.1} mm",
                cfg.sample_step_mm
            )));
        }
        let m = segments as usize;
        // Resample uniformly in arc length (linear interpolation between the given points).
        let (q, qw) = crate::polyline::resample_arc(&pts, &wid, &arc, m);
        // Pace per resampled segment: 1 (min-jerk) or width / mean width.
        let use_width = cfg.timing == Timing::Width && widths.is_some();
        let mean_w = qw.iter().sum::<f64>() / qw.len() as f64;
        let mut pace_u = vec![0.0; m + 1];
        for j in 1..=m {
            let p = if use_width { 0.5 * (qw[j - 1] + qw[j]) / mean_w } else { 1.0 };
            pace_u[j] = pace_u[j - 1] + p * (length / m as f64);
        }
        let total_u = pace_u[m];
        let duration = (total_u / cfg.writing_speed_mm_s).max(MIN_DURATION_S);
        let k_steps = ((duration / DEMO_DT_S).ceil() as usize).clamp(50, MAX_TIME_SAMPLES);
        let dt = duration / k_steps as f64;
        let mut t_s = Vec::with_capacity(k_steps + 1);
        let mut y_mm = Vec::with_capacity(k_steps + 1);
        let mut j = 0;
        for k in 0..=k_steps {
            let r = k as f64 / k_steps as f64;
            let sigma = r * r * r * (10.0 - 15.0 * r + 6.0 * r * r);
            let u = (sigma * total_u).min(total_u);
            while j + 1 < m && pace_u[j + 1] < u {
                j += 1;
            }
            let du = pace_u[j + 1] - pace_u[j];
            let frac = if du > 0.0 { ((u - pace_u[j]) / du).clamp(0.0, 1.0) } else { 0.0 };
            let p = catmull_rom(&q, j, frac);
            t_s.push(k as f64 * dt);
            y_mm.push(vec![p[0], p[1]]);
        }
        // Central differences inside; the min-jerk ends are at rest.
        let n = y_mm.len();
        let mut yd = vec![vec![0.0; 2]; n];
        let mut ydd = vec![vec![0.0; 2]; n];
        for k in 1..n - 1 {
            for d in 0..2 {
                yd[k][d] = (y_mm[k + 1][d] - y_mm[k - 1][d]) / (2.0 * dt);
                ydd[k][d] = (y_mm[k + 1][d] - 2.0 * y_mm[k][d] + y_mm[k - 1][d]) / (dt * dt);
            }
        }
        Demo::new(t_s, y_mm, yd, ydd)
    }
}

fn dot_demo(p: [f64; 2]) -> Result<Demo, DmpError> {
    let n = (DOT_DURATION_S / DEMO_DT_S).round() as usize + 1;
    let t_s = (0..n).map(|k| k as f64 * DEMO_DT_S).collect();
    Demo::new(t_s, vec![p.to_vec(); n], vec![vec![0.0; 2]; n], vec![vec![0.0; 2]; n])
}

fn check_times(t: &[f64]) -> Result<(), DmpError> {
    for k in 1..t.len() {
        if t[k] <= t[k - 1] {
            return Err(DmpError::NonIncreasingTime { index: k });
        }
    }
    Ok(())
}

/// Finite-difference derivative of rows `y` over times `t` (numpy.gradient, edge order 1).
fn gradient(t: &[f64], y: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, DmpError> {
    let n = t.len();
    let dim = y[0].len();
    for r in y {
        if r.len() != dim {
            return Err(DmpError::Dimension { what: "demo positions".into(), expected: dim, got: r.len() });
        }
        check_finite(r, "demo positions")?;
    }
    if n < 2 {
        return Err(DmpError::ZeroDuration);
    }
    let mut out = vec![vec![0.0; dim]; n];
    for d in 0..dim {
        out[0][d] = (y[1][d] - y[0][d]) / (t[1] - t[0]);
        out[n - 1][d] = (y[n - 1][d] - y[n - 2][d]) / (t[n - 1] - t[n - 2]);
        for k in 1..n - 1 {
            let (h0, h1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
            // Differences first, so a constant gives exactly zero.
            out[k][d] = (h0 * h0 * (y[k + 1][d] - y[k][d]) + h1 * h1 * (y[k][d] - y[k - 1][d]))
                / (h0 * h1 * (h0 + h1));
        }
    }
    Ok(out)
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Uniform Catmull-Rom between q[j] and q[j+1] at fraction u (ends use mirrored neighbours).
fn catmull_rom(q: &[[f64; 2]], j: usize, u: f64) -> [f64; 2] {
    let last = q.len() - 1;
    let p1 = q[j];
    let p2 = q[(j + 1).min(last)];
    let p0 = if j == 0 { [2.0 * p1[0] - p2[0], 2.0 * p1[1] - p2[1]] } else { q[j - 1] };
    let p3 = if j + 2 > last { [2.0 * p2[0] - p1[0], 2.0 * p2[1] - p1[1]] } else { q[j + 2] };
    let (u2, u3) = (u * u, u * u * u);
    let mut out = [0.0; 2];
    for d in 0..2 {
        out[d] = 0.5
            * (2.0 * p1[d]
                + (-p0[d] + p2[d]) * u
                + (2.0 * p0[d] - 5.0 * p1[d] + 4.0 * p2[d] - p3[d]) * u2
                + (-p0[d] + 3.0 * p1[d] - 3.0 * p2[d] + p3[d]) * u3);
    }
    out
}

/// Maps a whole glyph from image px (x right, y down) to board mm (x right, y down): one uniform
/// scale so the glyph's box fits the writing box shrunk by `glyph_margin_mm` on every side, centred.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoardMapping {
    /// Scale, mm per px.
    pub mm_per_px: f64,
    /// Centre of the glyph box, image px.
    pub center_px: [f64; 2],
    /// Centre of the writing box, board mm.
    pub center_mm: [f64; 2],
}

impl BoardMapping {
    /// Fits the glyph box `bbox_px` = [x0, y0, x1, y1] (image px) into the board's writing box.
    /// A box with no width (or no height) is scaled by its other side; a box with neither (a
    /// single dot) maps at 1 mm/px, centred.
    pub fn fit_glyph(bbox_px: [f64; 4], board: &BoardConfig) -> Result<BoardMapping, DmpError> {
        check_finite(&bbox_px, "glyph box")?;
        check_finite(&board.writing_box_origin_mm, "writing box origin")?;
        check_finite(&board.writing_box_size_mm, "writing box size")?;
        let [x0, y0, x1, y1] = bbox_px;
        let (w, h) = (x1 - x0, y1 - y0);
        if w < 0.0 || h < 0.0 {
            return Err(DmpError::Mapping(format!("glyph box {bbox_px:?} has x1 < x0 or y1 < y0")));
        }
        let avail_w = board.writing_box_size_mm[0] - 2.0 * board.glyph_margin_mm;
        let avail_h = board.writing_box_size_mm[1] - 2.0 * board.glyph_margin_mm;
        if !(avail_w > 0.0 && avail_h > 0.0) {
            return Err(DmpError::Mapping(format!(
                "writing box {:?} mm leaves no room inside a {} mm margin",
                board.writing_box_size_mm, board.glyph_margin_mm
            )));
        }
        let mm_per_px = match (w > 0.0, h > 0.0) {
            (true, true) => (avail_w / w).min(avail_h / h),
            (true, false) => avail_w / w,
            (false, true) => avail_h / h,
            (false, false) => 1.0,
        };
        Ok(BoardMapping {
            mm_per_px,
            center_px: [0.5 * (x0 + x1), 0.5 * (y0 + y1)],
            center_mm: [
                board.writing_box_origin_mm[0] + 0.5 * board.writing_box_size_mm[0],
                board.writing_box_origin_mm[1] + 0.5 * board.writing_box_size_mm[1],
            ],
        })
    }

    /// Image px → board mm.
    pub fn to_board_mm(&self, p: [f64; 2]) -> [f64; 2] {
        [
            self.center_mm[0] + (p[0] - self.center_px[0]) * self.mm_per_px,
            self.center_mm[1] + (p[1] - self.center_px[1]) * self.mm_per_px,
        ]
    }

    /// Scale, mm per px.
    pub fn mm_per_px(&self) -> f64 {
        self.mm_per_px
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glyph_is_centred_and_fits_inside_the_margin() {
        let board = BoardConfig::default();
        let m = BoardMapping::fit_glyph([10.0, 20.0, 110.0, 70.0], &board).unwrap();
        // 100 × 50 px into (80 − 2·5) mm: 0.7 mm/px, centred at (40, 40) mm.
        assert!((m.mm_per_px() - 0.7).abs() < 1e-12);
        assert_eq!(m.to_board_mm([60.0, 45.0]), [40.0, 40.0]);
        assert!((m.to_board_mm([10.0, 20.0])[0] - 5.0).abs() < 1e-12);
        assert!(BoardMapping::fit_glyph([10.0, 20.0, 5.0, 70.0], &board).is_err());
        assert!(BoardMapping::fit_glyph([f64::NAN, 0.0, 1.0, 1.0], &board).is_err());
        let tight = BoardConfig { glyph_margin_mm: 40.0, ..BoardConfig::default() };
        assert!(BoardMapping::fit_glyph([0.0, 0.0, 1.0, 1.0], &tight).is_err());
        let dot = BoardMapping::fit_glyph([5.0, 5.0, 5.0, 5.0], &board).unwrap();
        assert_eq!(dot.to_board_mm([5.0, 5.0]), [40.0, 40.0]);
    }

    #[test]
    fn bad_paths_are_errors() {
        let cfg = DmpConfig::default();
        assert!(Demo::from_path_mm(&[[0.0, 0.0], [1.0, 0.0]], Some(&[1.0]), &cfg).is_err());
        assert!(Demo::from_path_mm(&[[0.0, 0.0], [1.0, 0.0]], Some(&[1.0, -1.0]), &cfg).is_err());
        let slow = DmpConfig { writing_speed_mm_s: 0.0, ..DmpConfig::default() };
        assert!(Demo::from_path_mm(&[[0.0, 0.0], [1.0, 0.0]], None, &slow).is_err());
        let d = Demo::from_path_mm(&[[0.0, 0.0], [0.0, 0.0]], None, &cfg).unwrap();
        assert!((d.duration_s() - DOT_DURATION_S).abs() < 1e-9);
    }
}
