//! The output frame of a DMP: y_out = L·y_demo + t with L = s·R (frame-independent form, paper
//! eqs 7–9) or L = diag(k) (the `classic` per-axis x·(g − y0) scaling). The goal becomes
//! L·g_demo + t and the forcing term L·f0(x), so with a constant frame the output is exactly
//! L·y_repro + t.
//!
//! Units: translation mm; scale and rotation dimensionless. `D` is the DMP's dimension.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{DmpError, check_finite};

/// Below this |goal − start| (mm) the stroke counts as closed (or a dot) and the scale falls back.
pub const DEGENERATE_SPAN_MM: f64 = 1e-6;

/// Which forcing-term scaling a frame implements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ForcingForm {
    /// f = s·R·f0(x): shape rotated and scaled uniformly (the default, paper §II).
    FrameIndependent,
    /// f_d = f0_d(x)·(g_d − y0_d)/(g0_d − y00_d) per axis (Ijspeert's form; mirrors and warps
    /// under rotation, undefined for closed strokes). Kept for comparison.
    Classic,
}

/// A similarity (or, for `classic`, per-axis scaling) from the demo frame to the output frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    dim: usize,
    /// L, row-major D×D (s·R or diag(k)).
    linear: Vec<f64>,
    /// R, row-major D×D (identity for `classic`).
    rotation: Vec<f64>,
    /// s (1 for `classic`).
    scale: f64,
    /// t, mm.
    translation: Vec<f64>,
    identity_linear: bool,
    form: ForcingForm,
}

impl Frame {
    /// The identity frame in `dim` dimensions (output = demo frame).
    pub fn identity(dim: usize) -> Self {
        let eye = identity_vec(dim);
        Self {
            dim,
            linear: eye.clone(),
            rotation: eye,
            scale: 1.0,
            translation: vec![0.0; dim],
            identity_linear: true,
            form: ForcingForm::FrameIndependent,
        }
    }

    /// A rigid motion plus uniform scale: y_out = scale·R·y + t, with R a D×D rotation (checked
    /// orthonormal to 1e-6), t in mm. Use this with a measured board pose (exact in 3-D).
    pub fn from_rigid(
        rotation: &DMatrix<f64>,
        translation: &DVector<f64>,
        scale: f64,
    ) -> Result<Self, DmpError> {
        let dim = rotation.nrows();
        if rotation.ncols() != dim || dim == 0 {
            return Err(DmpError::Dimension {
                what: "rotation (square)".into(),
                expected: dim,
                got: rotation.ncols(),
            });
        }
        if translation.len() != dim {
            return Err(DmpError::Dimension {
                what: "translation".into(),
                expected: dim,
                got: translation.len(),
            });
        }
        check_finite(rotation.as_slice(), "rotation")?;
        check_finite(translation.as_slice(), "translation")?;
        if !scale.is_finite() || scale < 0.0 {
            return Err(DmpError::Config(format!("frame scale must be finite and ≥ 0, got {scale}")));
        }
        let err = (rotation.transpose() * rotation - DMatrix::identity(dim, dim)).abs().max();
        if err > 1e-6 {
            return Err(DmpError::Config(format!("rotation is not orthonormal (|RᵀR − I| = {err:e})")));
        }
        Ok(Self::build(rotation, scale, translation.as_slice().to_vec()))
    }

    /// A 2-D frame: rotation by `theta_rad` (counter-clockwise in x/y), scale, translation (mm).
    pub fn from_angle_2d(theta_rad: f64, translation: [f64; 2], scale: f64) -> Result<Self, DmpError> {
        let (s, c) = theta_rad.sin_cos();
        Self::from_rigid(
            &DMatrix::from_row_slice(2, 2, &[c, -s, s, c]),
            &DVector::from_row_slice(&translation),
            scale,
        )
    }

    /// Paper eqs (7)–(9): the minimal rotation R taking demo_goal − demo_start onto
    /// new_goal − new_start, s = ‖new span‖/‖demo span‖, t = new_start − s·R·demo_start. Exact in
    /// 2-D (including 180°); in 3-D a rotation about the start→goal axis cannot be seen from the
    /// endpoints (use [`Frame::from_rigid`] with a measured pose). When the demo span is below
    /// [`DEGENERATE_SPAN_MM`] (closed stroke, dot) R = I and s = 1.
    pub fn from_start_goal(
        demo_start: &[f64],
        demo_goal: &[f64],
        new_start: &[f64],
        new_goal: &[f64],
    ) -> Result<Self, DmpError> {
        Self::from_start_goal_eps(demo_start, demo_goal, new_start, new_goal, DEGENERATE_SPAN_MM, 1.0)
    }

    /// As [`Frame::from_start_goal`] with the degenerate threshold `eps_mm` and the scale to use
    /// below it (`fallback_scale`: 1, or a scale measured by the camera).
    pub fn from_start_goal_eps(
        demo_start: &[f64],
        demo_goal: &[f64],
        new_start: &[f64],
        new_goal: &[f64],
        eps_mm: f64,
        fallback_scale: f64,
    ) -> Result<Self, DmpError> {
        let dim = check_points(demo_start, demo_goal, new_start, new_goal)?;
        let a = DVector::from_iterator(dim, demo_goal.iter().zip(demo_start).map(|(g, s)| g - s));
        let b = DVector::from_iterator(dim, new_goal.iter().zip(new_start).map(|(g, s)| g - s));
        let (na, nb) = (a.norm(), b.norm());
        let (rotation, scale) = if na < eps_mm {
            (DMatrix::identity(dim, dim), fallback_scale)
        } else if nb < eps_mm {
            (DMatrix::identity(dim, dim), nb / na)
        } else {
            (minimal_rotation(&(a / na), &(b / nb)), nb / na)
        };
        let mut f = Self::build(&rotation, scale, vec![0.0; dim]);
        f.set_translation_from(demo_start, new_start);
        Ok(f)
    }

    /// The classic per-axis form: L = diag((g_d − y0_d)/(g0_d − y00_d)), t = new_start − L·demo_start.
    /// Fails with [`DmpError::DegenerateClassic`] when an axis has demo start ≈ goal (it divides by zero).
    pub fn classic(
        demo_start: &[f64],
        demo_goal: &[f64],
        new_start: &[f64],
        new_goal: &[f64],
    ) -> Result<Self, DmpError> {
        let dim = check_points(demo_start, demo_goal, new_start, new_goal)?;
        let mut linear = vec![0.0; dim * dim];
        for d in 0..dim {
            let span = demo_goal[d] - demo_start[d];
            if span.abs() < DEGENERATE_SPAN_MM {
                return Err(DmpError::DegenerateClassic { axis: d, span_mm: span.abs() });
            }
            linear[d * dim + d] = (new_goal[d] - new_start[d]) / span;
        }
        let mut f = Self {
            dim,
            identity_linear: false,
            linear,
            rotation: identity_vec(dim),
            scale: 1.0,
            translation: vec![0.0; dim],
            form: ForcingForm::Classic,
        };
        f.set_translation_from(demo_start, new_start);
        Ok(f)
    }

    fn build(rotation: &DMatrix<f64>, scale: f64, translation: Vec<f64>) -> Self {
        let dim = rotation.nrows();
        let mut rot = vec![0.0; dim * dim];
        for r in 0..dim {
            for c in 0..dim {
                rot[r * dim + c] = rotation[(r, c)];
            }
        }
        let linear: Vec<f64> = rot.iter().map(|v| v * scale).collect();
        let identity_linear = linear == identity_vec(dim);
        Self {
            dim,
            linear,
            rotation: rot,
            scale,
            translation,
            identity_linear,
            form: ForcingForm::FrameIndependent,
        }
    }

    fn set_translation_from(&mut self, demo_start: &[f64], new_start: &[f64]) {
        for d in 0..self.dim {
            let ly: f64 = (0..self.dim).map(|j| self.linear[d * self.dim + j] * demo_start[j]).sum();
            self.translation[d] = new_start[d] - ly;
        }
    }

    /// Dimension D.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Which forcing form this frame implements.
    pub fn form(&self) -> ForcingForm {
        self.form
    }

    /// The scale s (1 for `classic`).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The rotation R (identity for `classic`).
    pub fn rotation(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.dim, self.dim, &self.rotation)
    }

    /// The linear part L = s·R (or diag(k) for `classic`).
    pub fn linear(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.dim, self.dim, &self.linear)
    }

    /// The translation t, mm.
    pub fn translation(&self) -> &[f64] {
        &self.translation
    }

    /// Maps a demo-frame point (mm) to the output frame: L·p + t, into `out`.
    pub fn apply_into(&self, p: &[f64], out: &mut [f64]) {
        self.linear_into(p, out);
        for (o, t) in out.iter_mut().zip(&self.translation) {
            *o += t;
        }
    }

    /// Maps a demo-frame point (mm) to the output frame: L·p + t.
    pub fn apply(&self, p: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.dim];
        self.apply_into(p, &mut out);
        out
    }

    /// L·v (a direction or forcing vector; no translation), into `out`.
    #[inline]
    pub fn linear_into(&self, v: &[f64], out: &mut [f64]) {
        if self.identity_linear {
            out[..self.dim].copy_from_slice(&v[..self.dim]);
            return;
        }
        for (d, o) in out.iter_mut().enumerate().take(self.dim) {
            let row = &self.linear[d * self.dim..(d + 1) * self.dim];
            *o = row.iter().zip(v).map(|(l, x)| l * x).sum();
        }
    }
}

fn identity_vec(dim: usize) -> Vec<f64> {
    let mut v = vec![0.0; dim * dim];
    for d in 0..dim {
        v[d * dim + d] = 1.0;
    }
    v
}

fn check_points(a: &[f64], b: &[f64], c: &[f64], d: &[f64]) -> Result<usize, DmpError> {
    let dim = a.len();
    if dim == 0 {
        return Err(DmpError::Dimension { what: "frame points".into(), expected: 1, got: 0 });
    }
    for (p, name) in [(b, "demo goal"), (c, "new start"), (d, "new goal")] {
        if p.len() != dim {
            return Err(DmpError::Dimension { what: name.into(), expected: dim, got: p.len() });
        }
    }
    for (p, name) in [(a, "demo start"), (b, "demo goal"), (c, "new start"), (d, "new goal")] {
        check_finite(p, name)?;
    }
    Ok(dim)
}

/// The rotation of least angle taking unit vector `a` onto unit vector `b`: in 2-D from
/// atan2(a × b, a · b) (exact at 180°); in n-D a rotation in the plane spanned by a and b (for
/// anti-parallel vectors, the plane through a and a deterministic perpendicular).
fn minimal_rotation(a: &DVector<f64>, b: &DVector<f64>) -> DMatrix<f64> {
    let dim = a.len();
    if dim == 1 {
        return DMatrix::from_element(1, 1, if a[0] * b[0] < 0.0 { -1.0 } else { 1.0 });
    }
    if dim == 2 {
        // θ = atan2(a × b, a · b): exact at any angle, including 180°.
        let (c, s) = (a[0] * b[0] + a[1] * b[1], a[0] * b[1] - a[1] * b[0]);
        let r = c.hypot(s);
        let (c, s) = if r > 0.0 { (c / r, s / r) } else { (1.0, 0.0) };
        return DMatrix::from_row_slice(2, 2, &[c, -s, s, c]);
    }
    let cos = a.dot(b).clamp(-1.0, 1.0);
    let mut v = b - a * cos;
    let sin = v.norm();
    if sin < 1e-12 {
        if cos > 0.0 {
            return DMatrix::identity(dim, dim);
        }
        // Anti-parallel: a deterministic perpendicular (from the axis least aligned with a).
        let k = (0..dim).min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs())).unwrap_or(0);
        let mut e = DVector::zeros(dim);
        e[k] = 1.0;
        v = e - a * a[k];
        let n = v.norm();
        v /= n;
        // R = I + (cos − 1)(uuᵀ + vvᵀ) + sin(vuᵀ − uvᵀ) with cos = −1, sin = 0.
        return DMatrix::identity(dim, dim) - (a * a.transpose() + &v * v.transpose()) * 2.0;
    }
    v /= sin;
    let u = a;
    DMatrix::identity(dim, dim)
        + (u * u.transpose() + &v * v.transpose()) * (cos - 1.0)
        + (&v * u.transpose() - u * v.transpose()) * sin
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_start_goal_maps_the_endpoints() {
        for deg in [0.0f64, 30.0, 90.0, 179.9, 180.0, -120.0] {
            let th = deg.to_radians();
            let (s, c) = th.sin_cos();
            let a = [1.0, 2.0];
            let g = [11.0, -3.0];
            let map = |p: [f64; 2]| [1.5 * (c * p[0] - s * p[1]) + 4.0, 1.5 * (s * p[0] + c * p[1]) - 7.0];
            let f = Frame::from_start_goal(&a, &g, &map(a), &map(g)).unwrap();
            let out = f.apply(&g);
            let want = map(g);
            assert!((out[0] - want[0]).abs() < 1e-11 && (out[1] - want[1]).abs() < 1e-11, "{deg}: {out:?}");
            let r = f.rotation();
            assert!((r[(0, 0)] - c).abs() < 1e-12 && (r[(1, 0)] - s).abs() < 1e-12, "{deg}: {r}");
        }
    }

    #[test]
    fn three_d_anti_parallel_is_a_rotation() {
        let a = DVector::from_row_slice(&[0.0, 0.0, 1.0]);
        let b = -&a;
        let r = minimal_rotation(&a, &b);
        assert!((&r * &a - &b).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_span_falls_back_to_unit_scale() {
        let f = Frame::from_start_goal(&[1.0, 1.0], &[1.0, 1.0], &[5.0, 5.0], &[5.0, 5.0]).unwrap();
        assert_eq!(f.scale(), 1.0);
        assert_eq!(f.apply(&[1.0, 1.0]), vec![5.0, 5.0]);
        assert!(Frame::classic(&[1.0, 1.0], &[1.0, 2.0], &[0.0, 0.0], &[1.0, 1.0]).is_err());
    }
}
