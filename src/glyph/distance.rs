//! Distance transform: for every ink pixel, the Euclidean-ish (chamfer 3-4) distance to the
//! nearest background pixel, work px. Twice the value at a skeleton pixel is the stroke width.
//!
//! The two raster passes work on integer chamfer values (i16 when the image is small enough for
//! every value to fit, which is every glyph at work size; i32 otherwise) in a buffer padded with
//! background. Each pass is split into a part from the previous row (independent per pixel, so
//! it vectorises: eight i16 lanes per SSE2 instruction), done over the row's span from its first
//! to its last ink pixel, and a part along the ink runs of the row ([`Runs`], found once, or
//! shared with the clean-up steps); background stays 0. The backward pass writes the px value
//! of each ink pixel as it finishes it.

use super::Bitmap;
use super::runs::Runs;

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
    distance_of_runs(&Runs::ink(b))
}

/// [`distance_transform`] of the image whose ink runs are `ink`.
pub(super) fn distance_of_runs(ink: &Runs) -> Vec<f32> {
    if ink.width.max(ink.height) <= MAX_SIDE_I16 {
        // The i16 buffer is kept per thread and reused from glyph to glyph.
        SCRATCH.with(|cell| match cell.try_borrow_mut() {
            Ok(mut d) => d.chamfer(ink),
            Err(_) => chamfer_in::<i16>(ink, &mut Vec::new()),
        })
    } else {
        chamfer_in::<i32>(ink, &mut Vec::new())
    }
}

/// The padded chamfer values of [`chamfer_in`], kept between calls: `values` is all background
/// (0) whenever `clean` is true, so a call need not clear it.
#[derive(Default)]
struct Scratch<T> {
    /// The padded values, of any length (grown as needed).
    values: Vec<T>,
    /// Whether every value is 0 (false while a call runs: a call that does not finish, a
    /// panic, leaves it false and the next call clears the buffer).
    clean: bool,
}

impl<T: Chamfer> Scratch<T> {
    /// [`chamfer_in`] in this buffer, which is left all background again.
    fn chamfer(&mut self, ink: &Runs) -> Vec<f32> {
        if !self.clean {
            self.values.fill(T::ZERO);
        }
        self.clean = false;
        let out = chamfer_in(ink, &mut self.values);
        clear_ink(&mut self.values, ink);
        self.clean = true;
        out
    }
}

thread_local! {
    /// The padded chamfer values of [`chamfer_in`] (i16), reused.
    static SCRATCH: std::cell::RefCell<Scratch<i16>> =
        const { std::cell::RefCell::new(Scratch { values: Vec::new(), clean: true }) };
}

/// [`distance_transform`] with i32 values whatever the size, for the equivalence test.
#[cfg(test)]
pub(super) fn distance_transform_i32(b: &Bitmap) -> Vec<f32> {
    chamfer_in::<i32>(&Runs::ink(b), &mut Vec::new())
}

/// Sets the values of the ink pixels of `ink` in the padded buffer `d` (laid out as
/// [`chamfer_in`] lays it out) back to 0: after the passes they are the only non-zero values
/// (background and padding stay 0), so `d` is then all background.
fn clear_ink<T: Chamfer>(d: &mut [T], ink: &Runs) {
    let pw = ink.width + 2;
    for y in 0..ink.height {
        let row = &mut d[(y + 1) * pw + 1..(y + 1) * pw + 1 + ink.width];
        for r in ink.row(y) {
            row[r[0] as usize..r[1] as usize].fill(T::ZERO);
        }
    }
}

/// The chamfer passes over the ink runs `ink`, with the padded values in `d`, which must hold
/// only background (0) values (of any length: it is grown as needed).
fn chamfer_in<T: Chamfer>(ink: &Runs, d: &mut Vec<T>) -> Vec<f32> {
    let (w, h) = (ink.width, ink.height);
    let mut out = vec![0.0f32; w * h];
    if w == 0 || h == 0 {
        return out;
    }
    // Padded with a background row above and below and a background column left and right
    // (outside the image counts as background): pixel (x, y) is d[(y + 1) · pw + x + 1].
    let pw = w + 2;
    if d.len() < pw * (h + 2) {
        d.resize(pw * (h + 2), T::ZERO);
    }
    debug_assert!(d.iter().all(|&v| v == T::ZERO), "the chamfer buffer must start as background");
    for y in 0..h {
        let row = &mut d[(y + 1) * pw + 1..(y + 1) * pw + 1 + w];
        for r in ink.row(y) {
            row[r[0] as usize..r[1] as usize].fill(T::INF);
        }
    }
    // The span of columns of row y from its first ink run to its last (None: no ink).
    let span = |y: usize| {
        let rs = ink.row(y);
        Some((rs.first()?[0] as usize, rs.last()?[1] as usize))
    };
    // Forward: d = min(d, W + 3, N + 3, NW + 4, NE + 4); the row above is final.
    for y in 0..h {
        let Some((x0, x1)) = span(y) else { continue };
        let (above, cur) = d.split_at_mut((y + 1) * pw);
        vertical(&mut cur[..pw], &above[y * pw..], x0, x1);
        for r in ink.row(y) {
            along_run(&mut cur[r[0] as usize + 1..r[1] as usize + 1]);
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
        for r in ink.row(y) {
            let (r0, r1) = (r[0] as usize, r[1] as usize);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The reused buffer is left all background after every call, whatever the sizes in turn
    /// (smaller and larger images than the last), and gives what a fresh buffer gives, bit for
    /// bit; a buffer left dirty (a call that did not finish) is cleared first.
    #[test]
    fn reused_buffer_is_left_background_and_changes_nothing() {
        let mut rng = fastrand::Rng::with_seed(0xd157);
        let mut scratch = Scratch::<i16> { values: Vec::new(), clean: true };
        for case in 0..200 {
            let (w, h) = (rng.usize(0..90), rng.usize(0..90));
            let mut b = Bitmap::new(w, h);
            for v in b.data.iter_mut() {
                *v = (rng.u8(..3) != 0) as u8;
            }
            let ink = Runs::ink(&b);
            if case % 50 == 7 {
                // As after a call that did not finish.
                scratch.values.iter_mut().for_each(|v| *v = 5);
                scratch.clean = false;
            }
            let got = scratch.chamfer(&ink);
            let want = chamfer_in::<i16>(&ink, &mut Vec::new());
            assert!(got.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()), "case {case}");
            assert_eq!(got.len(), want.len());
            assert!(scratch.clean && scratch.values.iter().all(|&v| v == 0), "case {case}");
        }
    }
}
