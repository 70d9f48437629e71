//! Upscaling a small glyph without its pixel steps. A glyph whose ink box is much smaller than
//! the work size (a 128 px image scaled up about 2.4×) shows every pixel step of its outline as
//! a step of several work px after the bilinear upscale, and each step thins to a skeleton spur
//! or kink. Such a glyph is sampled from its mask blurred by a small Gaussian (the outline
//! smoothed over [`SMOOTH_SIGMA_PX`] input px), and a work pixel is ink only where the bilinear
//! interpolation of both the mask and its blur is at least one half: the steps' corners are cut
//! off, but no ink is added (up to the f32 rounding of a value at exactly one half, against the
//! f64 and 16.16 fixed-point interpolation of the unsmoothed samplers), so the narrow gaps
//! between strokes (one input px) stay open. A hairline glyph is not smoothed
//! ([`SMOOTH_MIN_RUN_PX`]): the blur would take its strokes away.

use super::runs::Runs;
use super::{Bitmap, Similarity};

/// A glyph is smoothed when its upscale puts fewer than this many input px on one work px
/// (`image_from_work.scale`), i.e. it is scaled up by more than 2×: at the default 256 px work
/// size, a glyph whose ink box (crop margin included) is under 128 px, so every reference glyph
/// rendered at 128 px (ink box about 105 px); at 256 px one is not (ink box about 210 px, scale
/// about 0.82; 口's about 150 px, scale 0.59).
pub const SMOOTH_MAX_SCALE: f64 = 0.5;

/// Shortest median horizontal ink run (input px) of a glyph that is smoothed: a glyph written
/// with a 1–2 px pen is not, as the blur of σ [`SMOOTH_SIGMA_PX`] peaks under one half on a
/// 1 px diagonal (about 0.41) and a 1 px dot (about 0.28), which would vanish. The reference
/// glyphs rendered at 128 px have strokes about 3.5 input px wide.
pub const SMOOTH_MIN_RUN_PX: u32 = 3;

/// Standard deviation of the Gaussian that smooths a small glyph's outline, input px.
pub const SMOOTH_SIGMA_PX: f64 = 0.7;

/// Whether a glyph cropped to work size by `image_from_work` is scaled up enough to be smoothed
/// ([`SMOOTH_MAX_SCALE`]).
pub fn smooths(image_from_work: &Similarity) -> bool {
    image_from_work.scale < SMOOTH_MAX_SCALE
}

/// Whether the ink `runs` (input px) are wide enough to be smoothed: their median length is at
/// least [`SMOOTH_MIN_RUN_PX`] (false without runs).
pub fn wide_enough(runs: &Runs) -> bool {
    let mut len: Vec<u32> = runs.all().iter().map(|r| r[1] - r[0]).collect();
    if len.is_empty() {
        return false;
    }
    let k = len.len() / 2;
    *len.select_nth_unstable(k).1 >= SMOOTH_MIN_RUN_PX
}

/// The smoothing field of a glyph with ink `runs` in `ink_box` (input px) cropped to work size
/// by `image_from_work`, when it is smoothed ([`smooths`] and [`wide_enough`]).
pub(super) fn smooth_field(
    runs: &Runs,
    ink_box: [usize; 4],
    image_from_work: &Similarity,
) -> Option<SmoothField> {
    (smooths(image_from_work) && wide_enough(runs)).then(|| SmoothField::new(runs, ink_box))
}

/// The mask of the ink box (with a margin of background) and its blur, input px.
pub(super) struct SmoothField {
    /// Input px of the buffers' pixel (0, 0).
    origin: [i64; 2],
    /// Buffer width and height, px.
    size: [usize; 2],
    /// The mask, 0 or 1.
    mask: Vec<f32>,
    /// The mask blurred by the Gaussian of [`SMOOTH_SIGMA_PX`].
    blurred: Vec<f32>,
}

impl SmoothField {
    /// From the ink runs (`runs`, input px) and their box `ink_box` `[x0, y0, x1, y1]` (exclusive
    /// ends).
    pub(super) fn new(runs: &Runs, ink_box: [usize; 4]) -> Self {
        let [x0, y0, x1, y1] = ink_box;
        let r = (2.0 * SMOOTH_SIGMA_PX).ceil() as usize;
        // r px of background around the box, and one more for the bilinear reads.
        let pad = r + 1;
        let (pw, ph) = (x1 - x0 + 2 * pad, y1 - y0 + 2 * pad);
        let mut mask = vec![0f32; pw * ph];
        for y in y0..y1 {
            let row = &mut mask[(y - y0 + pad) * pw..(y - y0 + pad + 1) * pw];
            for run in runs.row(y) {
                row[run[0] as usize - x0 + pad..run[1] as usize - x0 + pad].fill(1.0);
            }
        }
        let blurred = blur(&mask, pw, ph, &gaussian(SMOOTH_SIGMA_PX, r));
        Self { origin: [x0 as i64 - pad as i64, y0 as i64 - pad as i64], size: [pw, ph], mask, blurred }
    }

    /// The work image `ww × wh` px through `image_from_work` (any rotation): ink where the
    /// bilinear interpolation at the work pixel's centre is at least one half in both the mask
    /// and its blur.
    pub(super) fn sample(&self, image_from_work: &Similarity, ww: usize, wh: usize) -> Bitmap {
        if image_from_work.angle_rad == 0.0 {
            return self.sample_upright(image_from_work, ww, wh);
        }
        let mut out = Bitmap::new(ww, wh);
        let [pw, ph] = self.size;
        let (s, c) = image_from_work.angle_rad.sin_cos();
        let ex = [image_from_work.scale * c, image_from_work.scale * s];
        // The source of work column i in row j, in the buffers' pixel-centre coordinates.
        let (ox, oy) = (self.origin[0] as f64 + 0.5, self.origin[1] as f64 + 0.5);
        for j in 0..wh {
            let p0 = image_from_work.apply([0.5, j as f64 + 0.5]);
            let (bx, by) = (p0[0] - ox, p0[1] - oy);
            let row = &mut out.data[j * ww..(j + 1) * ww];
            for (i, o) in row.iter_mut().enumerate() {
                let (sx, sy) = (bx + i as f64 * ex[0], by + i as f64 * ex[1]);
                // Outside the buffers (less the last row and column) all four reads are
                // background (the margin is wider than the bilinear reach).
                if !(sx >= 0.0 && sy >= 0.0 && sx < (pw - 1) as f64 && sy < (ph - 1) as f64) {
                    continue;
                }
                let (fx, fy) = (sx as usize, sy as usize);
                let k = fy * pw + fx;
                let m = &self.mask;
                // No ink among the four mask pixels: background (most of the frame).
                if m[k] + m[k + 1] + m[k + pw] + m[k + pw + 1] == 0.0 {
                    continue;
                }
                let (ax, ay) = ((sx - fx as f64) as f32, (sy - fy as f64) as f32);
                *o = self.ink_at(k, ax, ay) as u8;
            }
        }
        out
    }

    /// Whether the bilinear interpolation at weights `ax`, `ay` (0–1) between buffer pixel `k`
    /// and its right, lower and lower-right neighbours is at least one half in both the mask
    /// and its blur (`k` is not in the buffers' last row or column).
    fn ink_at(&self, k: usize, ax: f32, ay: f32) -> bool {
        let pw = self.size[0];
        let at = |v: &[f32]| {
            let top = (1.0 - ax) * v[k] + ax * v[k + 1];
            let bottom = (1.0 - ax) * v[k + pw] + ax * v[k + pw + 1];
            (1.0 - ay) * top + ay * bottom
        };
        at(&self.mask) >= 0.5 && at(&self.blurred) >= 0.5
    }

    /// [`Self::sample`] for an unrotated `image_from_work`: the source column of each work column
    /// and the source row of each work row found once, and only the work columns whose four
    /// source pixels can hold ink visited (from each source row's first to last ink pixel).
    fn sample_upright(&self, image_from_work: &Similarity, ww: usize, wh: usize) -> Bitmap {
        let mut out = Bitmap::new(ww, wh);
        let [pw, ph] = self.size;
        let m = &self.mask;
        // First and last + 1 ink column of every buffer row ((pw, 0) when none).
        let spans: Vec<(usize, usize)> = m
            .chunks_exact(pw)
            .map(|r| match (r.iter().position(|&v| v != 0.0), r.iter().rposition(|&v| v != 0.0)) {
                (Some(a), Some(b)) => (a, b + 1),
                _ => (pw, 0),
            })
            .collect();
        let scale = image_from_work.scale;
        // Floor source column (buffer px, may be negative) and weight of every work column.
        let cols: Vec<(i64, f32)> = (0..ww)
            .map(|i| {
                let sx = image_from_work.tx + (i as f64 + 0.5) * scale - 0.5 - self.origin[0] as f64;
                let f = sx.floor();
                (f as i64, (sx - f) as f32)
            })
            .collect();
        for j in 0..wh {
            let sy = image_from_work.ty + (j as f64 + 0.5) * scale - 0.5 - self.origin[1] as f64;
            let f = sy.floor();
            if f < 0.0 || f >= (ph - 1) as f64 {
                continue;
            }
            let (fy, ay) = (f as usize, (sy - f) as f32);
            let (a, b) = (spans[fy].0.min(spans[fy + 1].0), spans[fy].1.max(spans[fy + 1].1));
            if a >= b {
                continue;
            }
            // Work columns whose floor source column is in a - 1 ..= b - 1 (inside the buffer).
            let lo = cols.partition_point(|c| c.0 < a as i64 - 1);
            let hi = cols.partition_point(|c| c.0 < b as i64);
            let row = &mut out.data[j * ww..(j + 1) * ww];
            for (o, &(fx, ax)) in row[lo..hi].iter_mut().zip(&cols[lo..hi]) {
                if fx < 0 || fx as usize >= pw - 1 {
                    continue;
                }
                *o = self.ink_at(fy * pw + fx as usize, ax, ay) as u8;
            }
        }
        out
    }
}

/// The normalised Gaussian of `sigma_px` over `-r..=r` px.
fn gaussian(sigma_px: f64, r: usize) -> Vec<f32> {
    let k: Vec<f64> =
        (0..=2 * r).map(|i| (-(i as f64 - r as f64).powi(2) / (2.0 * sigma_px * sigma_px)).exp()).collect();
    let sum: f64 = k.iter().sum();
    k.iter().map(|v| (v / sum) as f32).collect()
}

/// `v` (`w × h`, row-major) blurred by the separable `kernel` (odd length), zero outside.
fn blur(v: &[f32], w: usize, h: usize, kernel: &[f32]) -> Vec<f32> {
    let r = kernel.len() / 2;
    let mut across = vec![0f32; w * h];
    for y in 0..h {
        let (row, dst) = (&v[y * w..(y + 1) * w], &mut across[y * w..(y + 1) * w]);
        // Each ink pixel spreads its kernel over its neighbours (most pixels are background).
        for (x, _) in row.iter().enumerate().filter(|e| *e.1 != 0.0) {
            let (a, b) = (x.saturating_sub(r), (x + r + 1).min(w));
            for (q, d) in dst[a..b].iter_mut().enumerate() {
                *d += kernel[a + q + r - x] * row[x];
            }
        }
    }
    let mut out = vec![0f32; w * h];
    for y in 0..h {
        let (a, b) = (y.saturating_sub(r), (y + r + 1).min(h));
        for q in a..b {
            let c = kernel[q + r - y];
            for (o, &s) in out[y * w..(y + 1) * w].iter_mut().zip(&across[q * w..(q + 1) * w]) {
                *o += c * s;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::glyph::clean::scale_to_work;

    /// A mask `w × h` px with ink where `ink(x, y)`.
    fn mask(w: usize, h: usize, ink: impl Fn(usize, usize) -> bool) -> Bitmap {
        let mut b = Bitmap::new(w, h);
        for y in 0..h {
            for x in 0..w {
                b.set(x, y, ink(x, y));
            }
        }
        b
    }

    /// The ink box of `b`, `[x0, y0, x1, y1]`.
    fn ink_box(b: &Bitmap) -> [usize; 4] {
        let on: Vec<[usize; 2]> = (0..b.height)
            .flat_map(|y| (0..b.width).map(move |x| [x, y]))
            .filter(|p| b.get(p[0] as i32, p[1] as i32))
            .collect();
        let x0 = on.iter().map(|p| p[0]).min().unwrap_or(0);
        let y0 = on.iter().map(|p| p[1]).min().unwrap_or(0);
        [
            x0,
            y0,
            on.iter().map(|p| p[0] + 1).max().unwrap_or(0),
            on.iter().map(|p| p[1] + 1).max().unwrap_or(0),
        ]
    }

    /// The smoothed and the plain upscale of `b` by 1/`scale`.
    fn both(b: &Bitmap, scale: f64) -> (Bitmap, Bitmap) {
        let t = Similarity { scale, tx: -2.0, ty: -2.0, angle_rad: 0.0 };
        let (ww, wh) = (((b.width + 4) as f64 / scale) as usize, ((b.height + 4) as f64 / scale) as usize);
        let f = SmoothField::new(&Runs::ink(b), ink_box(b));
        (f.sample(&t, ww, wh), scale_to_work(b, &t, ww, wh))
    }

    /// Roughness of the left edge of the ink over work rows `rows`: the sum of the second
    /// differences of each row's first ink column, px.
    fn roughness(b: &Bitmap, rows: std::ops::Range<usize>) -> i64 {
        let first: Vec<i64> = rows
            .map(|y| b.data[y * b.width..(y + 1) * b.width].iter().position(|&v| v != 0).unwrap_or(0) as i64)
            .collect();
        first.windows(3).map(|w| (w[0] - 2 * w[1] + w[2]).abs()).sum()
    }

    #[test]
    fn only_a_glyph_scaled_up_a_lot_is_smoothed() {
        let t = |scale| Similarity { scale, tx: 0.0, ty: 0.0, angle_rad: 0.0 };
        // 256 px image (ink box about 210 px on 256 work px; 口's 150 px), 512 px, 128 px.
        assert!(!smooths(&t(0.82)) && !smooths(&t(0.59)) && !smooths(&t(1.7)));
        assert!(smooths(&t(0.41)));
        // Exactly 2× (a 128 px ink box on 256 work px) is not more than 2×.
        assert!(!smooths(&t(0.5)) && smooths(&t(0.499)));
    }

    #[test]
    fn a_hairline_glyph_is_not_smoothed() {
        // A 1 px diagonal and a 1 px vertical: the blur would take both away.
        let hair = mask(40, 40, |x, y| x == y || (x == 30 && y > 5));
        let t = Similarity { scale: 0.4, tx: -2.0, ty: -2.0, angle_rad: 0.0 };
        assert!(!wide_enough(&Runs::ink(&hair)));
        assert!(smooth_field(&Runs::ink(&hair), ink_box(&hair), &t).is_none());
        // What the blur would have done to it: the diagonal gone.
        let (smooth, plain) = both(&hair, 0.4);
        let diagonal = |b: &Bitmap| {
            (0..b.height).filter(|&y| b.data[y * b.width..y * b.width + 60].contains(&1)).count()
        };
        assert!(
            diagonal(&plain) > 40 && diagonal(&smooth) < diagonal(&plain) / 2,
            "{} {}",
            diagonal(&plain),
            diagonal(&smooth)
        );
        // Strokes 4 px wide are smoothed.
        let wide = mask(40, 30, |x, y| (5..9).contains(&(x as i32 - y as i32 / 2)));
        assert!(wide_enough(&Runs::ink(&wide)));
        assert!(smooth_field(&Runs::ink(&wide), ink_box(&wide), &t).is_some());
        assert!(!wide_enough(&Runs::ink(&Bitmap::new(4, 4))));
    }

    #[test]
    fn smoothing_takes_ink_off_and_keeps_a_one_pixel_gap_open() {
        // Two slanted bars, 4 px wide, one px apart: every row steps.
        let b = mask(40, 30, |x, y| {
            let u = x as i32 - y as i32 / 2;
            (5..9).contains(&u) || (10..14).contains(&u)
        });
        let (smooth, plain) = both(&b, 0.4);
        assert!(smooth.data.iter().zip(&plain.data).all(|(&s, &p)| s <= p), "ink added");
        assert!(smooth.count() < plain.count(), "the steps' corners are not cut off");
        // The gap stays open: in every work row across the bars' middle, two separate runs of ink.
        for y in 20..55 {
            let row = &smooth.data[y * smooth.width..(y + 1) * smooth.width];
            let starts = row.windows(2).filter(|p| p[0] == 0 && p[1] == 1).count();
            assert_eq!(starts, 2, "row {y}: {row:?}");
        }
    }

    #[test]
    fn the_turned_sampling_agrees_with_the_upright_one() {
        // The deskew's resampling (any angle) and the upright one on the same frame.
        let b = mask(40, 30, |x, y| (x as i32 - y as i32 / 2).rem_euclid(9) < 4 && y > 2 && y < 27);
        let f = SmoothField::new(&Runs::ink(&b), ink_box(&b));
        let t = Similarity { scale: 0.4, tx: -2.0, ty: -2.0, angle_rad: 0.0 };
        let turned = Similarity { angle_rad: 1e-12, ..t };
        let (up, tu) = (f.sample(&t, 110, 85), f.sample(&turned, 110, 85));
        let differ = up.data.iter().zip(&tu.data).filter(|(a, b)| a != b).count();
        assert!(up.count() > 500 && differ <= 2, "{differ} px differ");
    }

    #[test]
    fn a_stepped_slant_gets_a_smoother_edge() {
        // A bar 3 px wide, one px across per row: the plain upscale keeps every step.
        let b = mask(40, 40, |x, y| (4 + y..7 + y).contains(&x) && (3..37).contains(&y));
        let (smooth, plain) = both(&b, 0.4);
        let (s, p) = (roughness(&smooth, 20..80), roughness(&plain, 20..80));
        assert!(2 * s <= p, "left edge roughness smoothed {s} px, plain {p} px");
    }
}
