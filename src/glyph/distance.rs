//! Distance transform: for every ink pixel, the Euclidean-ish (chamfer 3-4) distance to the
//! nearest background pixel, work px. Twice the value at a skeleton pixel is the stroke width.
//!
//! The two raster passes work on integer chamfer values (i16 when the image is small enough for
//! every value to fit, which is every glyph at work size; i32 otherwise) in a buffer padded with
//! background. Each pass is split into a part from the previous row (independent per pixel, so
//! it vectorises: eight i16 lanes per SSE2 instruction), done over the row's span from its first
//! to its last ink pixel, and a part along the ink runs of the row (found once); background stays
//! 0. The backward pass writes the px value of each ink pixel as it finishes it.

use super::Bitmap;
use super::components::find_ne;

/// Images whose longer side is at most this many px use i16 chamfer values: every value the
/// passes compute is at most 3 · (side) + 4 ≤ 30 004 < `i16::MAX`.
const MAX_SIDE_I16: usize = 10_000;

/// An integer chamfer value (i16 or i32).
trait Chamfer: Copy + Ord + std::ops::Add<Output = Self> {
    /// Background.
    const ZERO: Self;
    /// Straight step.
    const THREE: Self;
    /// Diagonal step.
    const FOUR: Self;
    /// Not reached yet: above every value a pass computes.
    const INF: Self;
    /// The value as f32 (exact: the values are far below 2²⁴).
    fn to_f32(self) -> f32;
    /// The value as an index (values are never negative).
    fn index(self) -> usize;
}

/// Implements [`Chamfer`] for an integer type with the given "not reached" value.
macro_rules! chamfer_int {
    ($t:ty, $inf:expr) => {
        impl Chamfer for $t {
            const ZERO: Self = 0;
            const THREE: Self = 3;
            const FOUR: Self = 4;
            const INF: Self = $inf;
            #[inline(always)]
            fn to_f32(self) -> f32 {
                self as f32
            }
            #[inline(always)]
            fn index(self) -> usize {
                self as usize
            }
        }
    };
}

chamfer_int!(i16, i16::MAX);
// Larger than any chamfer distance of an image within `extraction.max_pixels`, and exact in f32.
chamfer_int!(i32, 1 << 30);

/// Chamfer (3, 4) distance to the background, in px (≈ Euclidean within 8 %); 0 on background.
/// Outside the image counts as background.
pub fn distance_transform(b: &Bitmap) -> Vec<f32> {
    if b.width.max(b.height) <= MAX_SIDE_I16 {
        // The i16 buffers are kept per thread and reused from glyph to glyph.
        SCRATCH.with(|cell| match cell.try_borrow_mut() {
            Ok(mut s) => chamfer_in::<i16>(b, &mut s),
            Err(_) => chamfer_in::<i16>(b, &mut Scratch::default()),
        })
    } else {
        chamfer::<i32>(b)
    }
}

/// The working buffers of [`chamfer_in`]: the padded chamfer values and the ink runs.
struct Scratch<T> {
    /// Padded chamfer values.
    d: Vec<T>,
    /// Ink runs `(x0, x1)` of all rows.
    runs: Vec<(usize, usize)>,
    /// Where each row's runs start in `runs`.
    row_start: Vec<usize>,
}

impl<T> Default for Scratch<T> {
    fn default() -> Self {
        Self { d: Vec::new(), runs: Vec::new(), row_start: Vec::new() }
    }
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch<i16>> = std::cell::RefCell::new(Scratch::default());
}

/// [`distance_transform`] with i32 values whatever the size, for the equivalence test.
#[cfg(test)]
pub(super) fn distance_transform_i32(b: &Bitmap) -> Vec<f32> {
    chamfer::<i32>(b)
}

fn chamfer<T: Chamfer>(b: &Bitmap) -> Vec<f32> {
    chamfer_in::<T>(b, &mut Scratch::default())
}

/// [`chamfer`] with its working buffers in `scratch` (any previous content is overwritten).
fn chamfer_in<T: Chamfer>(b: &Bitmap, scratch: &mut Scratch<T>) -> Vec<f32> {
    let (w, h) = (b.width, b.height);
    let mut out = vec![0.0f32; w * h];
    if w == 0 || h == 0 {
        return out;
    }
    // Padded with a background row above and below and a background column left and right
    // (outside the image counts as background): pixel (x, y) is d[(y + 1) · pw + x + 1].
    let pw = w + 2;
    let Scratch { d, runs, row_start } = scratch;
    d.clear();
    d.resize(pw * (h + 2), T::ZERO);
    // The ink runs of every row, found once: runs[row_start[y]..row_start[y + 1]] are row y's,
    // as (x0, x1) in image columns.
    runs.clear();
    row_start.clear();
    for y in 0..h {
        row_start.push(runs.len());
        let row = &b.data[y * w..(y + 1) * w];
        ink_runs(row, runs);
        let dst = &mut d[(y + 1) * pw + 1..(y + 1) * pw + 1 + w];
        for (o, &v) in dst.iter_mut().zip(row) {
            *o = if v != 0 { T::INF } else { T::ZERO };
        }
    }
    row_start.push(runs.len());
    // The span of columns of row y from its first ink run to its last (None: no ink).
    let span = |y: usize| {
        let rs = &runs[row_start[y]..row_start[y + 1]];
        Some((rs.first()?.0, rs.last()?.1))
    };
    // Forward: d = min(d, W + 3, N + 3, NW + 4, NE + 4); the row above is final.
    for y in 0..h {
        let Some((x0, x1)) = span(y) else { continue };
        let (above, cur) = d.split_at_mut((y + 1) * pw);
        vertical(&mut cur[..pw], &above[y * pw..], x0, x1);
        for &(r0, r1) in &runs[row_start[y]..row_start[y + 1]] {
            along_run(&mut cur[r0 + 1..r1 + 1]);
        }
    }
    // A pixel next to the background is at distance ~0.5 px from the edge; chamfer gives 3 (= 1 px).
    // `px[v]` is that conversion of every value the passes can give (at most 3 · side + 4), for
    // i16 values; i32 values (huge images) are converted one by one.
    let px: Vec<f32> = if w.max(h) <= MAX_SIDE_I16 {
        (0..3 * w.max(h) as u32 + 5).map(|v| v as f32 / 3.0 - 0.5).collect()
    } else {
        Vec::new()
    };
    // Backward: d = min(d, E + 3, S + 3, SE + 4, SW + 4); the row below is final. The final value
    // of an ink pixel goes to `out` at once. Background stays 0.
    for y in (0..h).rev() {
        let Some((x0, x1)) = span(y) else { continue };
        let (cur, below) = d.split_at_mut((y + 2) * pw);
        let cur = &mut cur[(y + 1) * pw..];
        vertical(cur, &below[..pw], x0, x1);
        let out = &mut out[y * w..(y + 1) * w];
        for &(r0, r1) in &runs[row_start[y]..row_start[y + 1]] {
            let mut prev = T::ZERO;
            for (v, o) in cur[r0 + 1..r1 + 1].iter_mut().zip(&mut out[r0..r1]).rev() {
                prev = (*v).min(prev + T::THREE);
                *v = prev;
                *o = match px.get(prev.index()) {
                    Some(&p) => p,
                    None => prev.to_f32() / 3.0 - 0.5,
                };
            }
        }
    }
    out
}

/// `cur[i] = min(cur[i], other[i] + 3, other[i - 1] + 4, other[i + 1] + 4)` for the image
/// columns `x0..x1` of one padded row (`cur`, `other`: `w + 2` values, column x at x + 1).
/// Background pixels in the span stay 0 (every other value is positive), so the span is done
/// whole, in one loop that vectorises.
#[inline]
fn vertical<T: Chamfer>(cur: &mut [T], other: &[T], x0: usize, x1: usize) {
    let (a, b) = (x0 + 1, x1 + 1);
    for ((c, &o), (&l, &r)) in
        cur[a..b].iter_mut().zip(&other[a..b]).zip(other[a - 1..b - 1].iter().zip(&other[a + 1..b + 1]))
    {
        *c = (*c).min(o + T::THREE).min(l + T::FOUR).min(r + T::FOUR);
    }
}

/// Appends the ink runs `(x0, x1)` of `row` to `runs`.
fn ink_runs(row: &[u8], runs: &mut Vec<(usize, usize)>) {
    let w = row.len();
    let mut x = 0;
    while x < w {
        if row[x] == 0 {
            x = find_ne(row, x, 0);
            continue;
        }
        let mut end = find_ne(row, x, row[x]);
        while end < w && row[end] != 0 {
            end = find_ne(row, end, row[end]);
        }
        runs.push((x, end));
        x = end;
    }
}

/// `run[i] = min(run[i], run[i - 1] + 3)` left to right along one ink run, which starts next to
/// background (0), so each run is independent.
#[inline]
fn along_run<T: Chamfer>(run: &mut [T]) {
    let mut prev = T::ZERO;
    for v in run.iter_mut() {
        prev = (*v).min(prev + T::THREE);
        *v = prev;
    }
}
