//! 2-D polylines (image px or board mm, the caller's frame): uniform resampling in arc length,
//! shared by the stroke extractor (one point per px) and the DMP demos (one point per
//! `sample_step_mm`).

/// Resamples `points` (with one value per point, e.g. the stroke width; missing values count as
/// 0) to `n` + 1 points evenly spaced in arc length, both ends kept, by linear interpolation.
/// `arc` is the cumulative length at each point (`arc[0]` = 0, non-decreasing, same length as
/// `points`). Fewer than 2 points are returned as they are.
pub fn resample_arc(points: &[[f64; 2]], values: &[f64], arc: &[f64], n: usize) -> (Vec<[f64; 2]>, Vec<f64>) {
    if points.len() < 2 || arc.len() != points.len() {
        return (points.to_vec(), values.to_vec());
    }
    let n = n.max(1);
    let length = arc[arc.len() - 1];
    let mut out = Vec::with_capacity(n + 1);
    let mut out_v = Vec::with_capacity(n + 1);
    let mut j = 0;
    for k in 0..=n {
        let s = length * k as f64 / n as f64;
        while j + 2 < points.len() && arc[j + 1] < s {
            j += 1;
        }
        let span = arc[j + 1] - arc[j];
        let t = if span > 0.0 { ((s - arc[j]) / span).clamp(0.0, 1.0) } else { 0.0 };
        let (a, b) = (points[j], points[j + 1]);
        out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        let (va, vb) = (values.get(j).copied().unwrap_or(0.0), values.get(j + 1).copied().unwrap_or(0.0));
        out_v.push(va + t * (vb - va));
    }
    (out, out_v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn even_spacing_keeps_the_ends_and_interpolates_values() {
        let p = [[0.0, 0.0], [3.0, 0.0], [3.0, 1.0]];
        let arc = [0.0, 3.0, 4.0];
        let (q, v) = resample_arc(&p, &[1.0, 4.0, 5.0], &arc, 4);
        assert_eq!(q, vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [3.0, 1.0]]);
        assert_eq!(v, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
        let (one, _) = resample_arc(&p[..1], &[], &arc[..1], 3);
        assert_eq!(one, vec![[0.0, 0.0]]);
    }
}
