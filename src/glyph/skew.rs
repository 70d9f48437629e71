//! Skew of a glyph: the dominant angle of its near-horizontal and near-vertical stroke edges, by
//! a projection-profile search (the angle at which the edge pixels pile up into the fewest rows
//! or columns). Angles are degrees in the `work` frame (x right, y down): positive turns the
//! x axis towards +y, i.e. clockwise on screen; a 横 rising to the right has a negative angle.

use super::Bitmap;
use super::components::{find_ne, rfind_ne};

/// The search range of [`estimate_skew`], ± degrees.
pub const MAX_SKEW_DEG: f64 = 12.0;

/// Coarse search step, degrees.
const COARSE_STEP_DEG: f64 = 2.0;

/// Fine search step around the coarse best (± one coarse step), degrees.
const FINE_STEP_DEG: f64 = 0.5;

/// The median angle of the top and bottom edges of the 801 reference glyphs (Kai: the 横 rise to
/// the right), degrees, work frame.
pub const UPRIGHT_HORIZONTAL_DEG: f64 = -10.0;

/// The median angle of their left and right edges (the 竖), degrees.
pub const UPRIGHT_VERTICAL_DEG: f64 = 0.45;

/// A glyph turned counter-clockwise by more than this is deskewed, degrees.
pub const DESKEW_MIN_CCW_DEG: f64 = 2.0;

/// A deskewed glyph is turned to this rotation from upright, degrees (slightly clockwise: the
/// stroke rules do better on flatter 横; tuned on the tuning 4/5 of the reference set).
pub const DESKEW_TARGET_DEG: f64 = 1.0;

/// The rotation to undo for a glyph estimated turned by `rotation_deg` from upright, degrees
/// (0: leave it). Only counter-clockwise skews beyond [`DESKEW_MIN_CCW_DEG`] are corrected, to
/// [`DESKEW_TARGET_DEG`]: clockwise ones flatten the 横, which the rules tolerate (measured on
/// the reference set at +3°, +5°, +8°: stroke count and precision at or above the upright ones).
pub fn correction_deg(rotation_deg: f64) -> f64 {
    if rotation_deg < -DESKEW_MIN_CCW_DEG { rotation_deg - DESKEW_TARGET_DEG } else { 0.0 }
}

/// The skew of a glyph: the rotation that best explains both its horizontal and its vertical
/// edges, relative to an upright glyph.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SkewEstimate {
    /// The glyph's rotation from upright, degrees (positive: clockwise on screen).
    pub rotation_deg: f64,
    /// The horizontal edges' own dominant angle (coarse search, ± 1°), degrees.
    pub horizontal_deg: f64,
    /// The vertical edges' own dominant angle (the turn of the vertical; coarse, ± 1°), degrees.
    pub vertical_deg: f64,
    /// Peak sharpness of the joint profile: its energy at `rotation_deg` over its mean over the
    /// range (1 = flat, no dominant direction).
    pub sharpness: f64,
    /// Horizontal and vertical edge pixels that voted.
    pub edges: [usize; 2],
}

/// Estimates the rotation of the binary glyph `b` (work px) from upright, within
/// ±[`MAX_SKEW_DEG`]: the rotation ρ maximising the sum of the normalised profile energies of
/// the horizontal edges at [`UPRIGHT_HORIZONTAL_DEG`] + ρ and the vertical ones at
/// [`UPRIGHT_VERTICAL_DEG`] + ρ; coarse, then fine around the best, then a parabola.
pub fn estimate_skew(b: &Bitmap) -> SkewEstimate {
    let (h, v) = edge_points(b);
    let edges = [h.len(), v.len()];
    let mut out = SkewEstimate {
        horizontal_deg: UPRIGHT_HORIZONTAL_DEG,
        vertical_deg: UPRIGHT_VERTICAL_DEG,
        sharpness: 1.0,
        edges,
        ..SkewEstimate::default()
    };
    if h.len() + v.len() < 16 {
        return out;
    }
    let mut hist = Scratch::default();
    let (bh, bv) = (bbox(&h), bbox(&v));
    // Energies of both at rotation ρ, each divided by its mean over the coarse range.
    let steps = (MAX_SKEW_DEG / COARSE_STEP_DEG).round() as i32;
    let coarse: Vec<(f64, [f64; 2])> = (-steps..=steps)
        .map(|k| {
            let r = k as f64 * COARSE_STEP_DEG;
            let eh = energy(&h, bh, UPRIGHT_HORIZONTAL_DEG + r, &mut hist);
            let ev = energy(&v, bv, UPRIGHT_VERTICAL_DEG + r, &mut hist);
            (r, [eh, ev])
        })
        .collect();
    let n = coarse.len() as f64;
    let mean = [0, 1].map(|i| (coarse.iter().map(|c| c.1[i]).sum::<f64>() / n).max(1.0));
    let joint = |e: [f64; 2]| e[0] / mean[0] + e[1] / mean[1];
    let best_of = |c: &[(f64, [f64; 2])], i: usize| {
        c.iter().max_by(|a, b| a.1[i].total_cmp(&b.1[i])).map(|c| c.0).unwrap_or(0.0)
    };
    out.horizontal_deg = UPRIGHT_HORIZONTAL_DEG + best_of(&coarse, 0);
    out.vertical_deg = UPRIGHT_VERTICAL_DEG + best_of(&coarse, 1);
    let centre = coarse.iter().max_by(|a, b| joint(a.1).total_cmp(&joint(b.1))).map(|c| c.0).unwrap_or(0.0);
    let fine = (COARSE_STEP_DEG / FINE_STEP_DEG).round() as i32;
    let fe: Vec<f64> = (-fine..=fine)
        .map(|k| {
            let r = centre + k as f64 * FINE_STEP_DEG;
            // The centre and the two ends (± one coarse step) are coarse angles, exactly (small
            // multiples of 0.5): their energies are the coarse search's.
            if let Some(c) = coarse.iter().find(|c| c.0 == r) {
                return joint(c.1);
            }
            joint([
                energy(&h, bh, UPRIGHT_HORIZONTAL_DEG + r, &mut hist),
                energy(&v, bv, UPRIGHT_VERTICAL_DEG + r, &mut hist),
            ])
        })
        .collect();
    let (mut bi, mut be) = (0usize, f64::NEG_INFINITY);
    for (i, &e) in fe.iter().enumerate() {
        if e > be {
            (bi, be) = (i, e);
        }
    }
    let mut r = centre + (bi as f64 - fine as f64) * FINE_STEP_DEG;
    if bi > 0 && bi + 1 < fe.len() {
        let (a, b, c) = (fe[bi - 1], fe[bi], fe[bi + 1]);
        let den = a - 2.0 * b + c;
        if den < 0.0 {
            r += 0.5 * (a - c) / den * FINE_STEP_DEG;
        }
    }
    out.rotation_deg = r;
    out.sharpness = be / 2.0;
    out
}

/// `[a_min, a_max, b_min, b_max]` of the points.
fn bbox(points: &[[f32; 2]]) -> [f32; 4] {
    let mut b = [f32::INFINITY, f32::NEG_INFINITY, f32::INFINITY, f32::NEG_INFINITY];
    for p in points {
        b = [b[0].min(p[0]), b[1].max(p[0]), b[2].min(p[1]), b[3].max(p[1])];
    }
    b
}

/// Every how many px along a line an edge pixel votes (the others are skipped: a stroke edge has
/// tens of pixels, a few suffice for its angle; measured on the 801 reference glyphs, 8 is as
/// accurate as 1).
const DECIMATION: usize = 8;

/// Edge pixels as `(a, b)` pairs whose lines at angle θ satisfy `a − b·tan θ = const`: top and
/// bottom edges (ink with ink on one side only, vertically) as `(y, x)`, on every
/// [`DECIMATION`]th column; left and right edges as `(x, −y)`, on every [`DECIMATION`]th row.
fn edge_points(b: &Bitmap) -> (Vec<[f32; 2]>, Vec<[f32; 2]>) {
    let dec = DECIMATION;
    let (w, hh) = (b.width, b.height);
    let mut horiz = Vec::new();
    let mut vert = Vec::new();
    let zero = vec![0u8; w];
    for y in 0..hh {
        let row = &b.data[y * w..(y + 1) * w];
        let first = find_ne(row, 0, 0);
        if first >= w {
            continue;
        }
        let up = if y > 0 { &b.data[(y - 1) * w..y * w] } else { &zero[..] };
        let down = if y + 1 < hh { &b.data[(y + 1) * w..(y + 2) * w] } else { &zero[..] };
        // Only the columns from the row's first ink pixel to its last can vote.
        let end = rfind_ne(row, 0) + 1;
        let mut x = first.div_ceil(dec) * dec;
        while x < end {
            if row[x] & (up[x] ^ down[x]) != 0 {
                horiz.push([y as f32, x as f32]);
            }
            x += dec;
        }
        if y % dec == 0 {
            // Run ends: the first and last pixel of every run of ink in the row.
            let mut x = first;
            loop {
                x = find_ne(row, x, 0);
                if x >= w {
                    break;
                }
                let end = find_ne(row, x, 1);
                vert.push([x as f32, -(y as f32)]);
                if end - 1 > x {
                    vert.push([(end - 1) as f32, -(y as f32)]);
                }
                x = end;
            }
        }
    }
    (horiz, vert)
}

/// The reused buffers of [`energy`].
#[derive(Default)]
struct Scratch {
    /// The two half histograms, all zero between calls (of any length).
    hist: Vec<u32>,
    /// The bin of each point.
    bins: Vec<u32>,
}

/// Profile energy Σ count² of the points binned by `a − b·tan θ` (1 px bins); `bbox` =
/// `[a_min, a_max, b_min, b_max]` of the points.
fn energy(points: &[[f32; 2]], bbox: [f32; 4], deg: f64, scratch: &mut Scratch) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    let t = deg.to_radians().tan() as f32;
    let (b0, b1) = (bbox[2] * t, bbox[3] * t);
    let lo = bbox[0] - b0.max(b1);
    let hi = bbox[1] - b0.min(b1);
    let n = (hi - lo) as usize + 2;
    // The bins first, in a loop of their own that vectorises. `max(0.0)` then `as i32` gives
    // what `as usize` gives (0 below 0 and for NaN, the truncation above) for every bin below
    // 2³¹, far above `n`; larger values stay out of range either way.
    let off = 0.5 - lo;
    let bins = &mut scratch.bins;
    bins.clear();
    bins.extend(points.iter().map(|p| (p[0] - p[1] * t + off).max(0.0) as i32 as u32));
    // Two half histograms, filled by alternate points (consecutive points mostly share a bin:
    // one histogram would wait for each increment before the next), added bin by bin.
    // The histograms are all zero between calls (the sum below sets every bin back to 0), so
    // only a longer buffer needs new zeros.
    let hist = &mut scratch.hist;
    if hist.len() < 2 * n {
        hist.resize(2 * n, 0);
    }
    let (even, odd) = hist[..2 * n].split_at_mut(n);
    let mut pairs = bins.chunks_exact(2);
    for pq in &mut pairs {
        if let Some(c) = even.get_mut(pq[0] as usize) {
            *c += 1;
        }
        if let Some(c) = odd.get_mut(pq[1] as usize) {
            *c += 1;
        }
    }
    for &b in pairs.remainder() {
        if let Some(c) = even.get_mut(b as usize) {
            *c += 1;
        }
    }
    // Σ count², summed as integers: exactly the f64 sum of the squares, which are integers far
    // below 2⁵³ in total, whatever the order. Each bin is read once and left 0.
    let sum: u64 = even
        .iter_mut()
        .zip(odd.iter_mut())
        .map(|(a, b)| {
            let c = std::mem::take(a) + std::mem::take(b);
            (c * c) as u64
        })
        .sum();
    sum as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bar of `len × thick` px through (cx, cy), turned by `deg` (image frame).
    fn bar(b: &mut Bitmap, cx: f64, cy: f64, len: f64, thick: f64, deg: f64) {
        let (s, c) = deg.to_radians().sin_cos();
        for y in 0..b.height {
            for x in 0..b.width {
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
                if u.abs() <= len / 2.0 && v.abs() <= thick / 2.0 {
                    b.set(x, y, true);
                }
            }
        }
    }

    #[test]
    fn finds_the_rotation_of_horizontal_and_vertical_bars() {
        for deg in [-9.0, -4.0, 0.0, 2.5, 7.0] {
            let mut b = Bitmap::new(200, 200);
            bar(&mut b, 100.0, 60.0, 150.0, 12.0, UPRIGHT_HORIZONTAL_DEG + deg);
            bar(&mut b, 100.0, 140.0, 120.0, 12.0, UPRIGHT_HORIZONTAL_DEG + deg);
            bar(&mut b, 100.0, 100.0, 150.0, 12.0, 90.0 + UPRIGHT_VERTICAL_DEG + deg);
            let s = estimate_skew(&b);
            assert!((s.rotation_deg - deg).abs() < 0.3, "{deg}: {s:?}");
            // The per-direction angles are the coarse search's (2° steps).
            assert!((s.horizontal_deg - UPRIGHT_HORIZONTAL_DEG - deg).abs() <= 1.01, "{deg}: {s:?}");
            assert!((s.vertical_deg - UPRIGHT_VERTICAL_DEG - deg).abs() <= 1.01, "{deg}: {s:?}");
            assert!(s.sharpness > 2.0, "{s:?}");
        }
    }

    #[test]
    fn only_counter_clockwise_skews_are_corrected() {
        assert_eq!(correction_deg(0.0), 0.0);
        assert_eq!(correction_deg(-1.9), 0.0);
        assert_eq!(correction_deg(6.0), 0.0);
        assert_eq!(correction_deg(-8.0), -8.0 - DESKEW_TARGET_DEG);
    }

    #[test]
    fn energy_matches_the_single_histogram_sum() {
        let mut rng = fastrand::Rng::with_seed(0x5e3);
        let mut hist = Scratch::default();
        for _ in 0..500 {
            let n = rng.usize(0..400);
            // Clustered points, many in the same bin.
            let points: Vec<[f32; 2]> = (0..n)
                .map(|_| [(rng.f32() * 40.0).floor() + rng.f32() * 0.2, rng.f32() * 300.0 - 50.0])
                .collect();
            let deg = rng.f64() * 40.0 - 20.0;
            let b = bbox(&points);
            let t = deg.to_radians().tan() as f32;
            // The plain version: one histogram, the squares summed as f64 in bin order.
            let slow = if points.is_empty() {
                0.0
            } else {
                let (b0, b1) = (b[2] * t, b[3] * t);
                let (lo, hi) = (b[0] - b0.max(b1), b[1] - b0.min(b1));
                let mut h = vec![0u32; (hi - lo) as usize + 2];
                for p in &points {
                    if let Some(c) = h.get_mut((p[0] - p[1] * t + 0.5 - lo) as usize) {
                        *c += 1;
                    }
                }
                h.iter().map(|&c| (c * c) as f64).sum::<f64>()
            };
            assert_eq!(energy(&points, b, deg, &mut hist).to_bits(), slow.to_bits(), "{n} points at {deg}");
            // The reused histograms are left all zero for the next call.
            assert!(hist.hist.iter().all(|&c| c == 0), "{n} points at {deg}");
        }
    }

    /// The bins computed apart (`max(0.0) as i32`) are those of `as usize` on the same f32
    /// expression, also for points outside the box (bins below 0 and past the end, NaN-free).
    #[test]
    fn energy_bins_match_the_usize_cast() {
        let mut rng = fastrand::Rng::with_seed(0x5e3);
        let mut scratch = Scratch::default();
        for case in 0..2000 {
            let n = rng.usize(1..300);
            let points: Vec<[f32; 2]> =
                (0..n).map(|_| [rng.f32() * 400.0 - 100.0, rng.f32() * 400.0 - 100.0]).collect();
            // A box that need not hold the points.
            let (a, b) = (rng.f32() * 200.0, rng.f32() * 200.0);
            let bb = [a.min(b), a.max(b), rng.f32() * 100.0 - 50.0, rng.f32() * 100.0 + 50.0];
            let deg = rng.f64() * 40.0 - 20.0;
            let t = deg.to_radians().tan() as f32;
            let (b0, b1) = (bb[2] * t, bb[3] * t);
            let (lo, hi) = (bb[0] - b0.max(b1), bb[1] - b0.min(b1));
            let m = (hi - lo) as usize + 2;
            let off = 0.5 - lo;
            let mut h = vec![0u64; m];
            for p in &points {
                if let Some(c) = h.get_mut((p[0] - p[1] * t + off) as usize) {
                    *c += 1;
                }
            }
            let want = h.iter().map(|&c| c * c).sum::<u64>() as f64;
            assert_eq!(energy(&points, bb, deg, &mut scratch).to_bits(), want.to_bits(), "case {case}");
        }
    }

    /// The edge points scanned from each row's ink span are those of a scan of every pixel.
    #[test]
    fn edge_points_match_a_pixel_scan() {
        let mut rng = fastrand::Rng::with_seed(0xed6e);
        for case in 0..300 {
            let b = crate::glyph::equivalence_tests::random_shape(&mut rng);
            let (w, hh) = (b.width, b.height);
            let px = |x: usize, y: i64| y >= 0 && (y as usize) < hh && b.data[y as usize * w + x] != 0;
            let (mut horiz, mut vert) = (Vec::new(), Vec::new());
            for y in 0..hh {
                let yi = y as i64;
                for x in (0..w).step_by(DECIMATION) {
                    if px(x, yi) && px(x, yi - 1) != px(x, yi + 1) {
                        horiz.push([y as f32, x as f32]);
                    }
                }
                if y % DECIMATION == 0 {
                    for x in 0..w {
                        let start = px(x, yi) && (x == 0 || !px(x - 1, yi));
                        let end = px(x, yi) && (x + 1 == w || !px(x + 1, yi));
                        if start || end {
                            vert.push([x as f32, -(y as f32)]);
                        }
                    }
                }
            }
            assert_eq!(edge_points(&b), (horiz, vert), "case {case}");
        }
    }

    #[test]
    fn no_ink_gives_no_skew() {
        let s = estimate_skew(&Bitmap::new(30, 30));
        assert_eq!((s.rotation_deg, s.edges), (0.0, [0, 0]));
    }
}
