//! Distance transform: for every ink pixel, the Euclidean-ish (chamfer 3-4) distance to the
//! nearest background pixel, work px. Twice the value at a skeleton pixel is the stroke width.
//!
//! The two raster passes work in the output buffer itself (chamfer values are small integers,
//! exact in f32). Each pass is split into a part from the previous row (independent per pixel,
//! so it vectorises) and a part along the row, run only over the ink runs of the row.

use super::Bitmap;
use super::components::find_ne;

/// Chamfer (3, 4) distance to the background, in px (≈ Euclidean within 8 %); 0 on background.
/// Outside the image counts as background.
pub fn distance_transform(b: &Bitmap) -> Vec<f32> {
    let (w, h) = (b.width, b.height);
    // Larger than any chamfer distance, and still exact after adding 4.
    const INF: f32 = 8_000_000.0;
    let mut d: Vec<f32> = b.data.iter().map(|&v| if v != 0 { INF } else { 0.0 }).collect();
    if w == 0 || h == 0 {
        return d;
    }
    // The row outside the image: background.
    let outside = vec![0.0f32; w];
    // Forward: d = min(d, W + 3, N + 3, NW + 4, NE + 4); the row above is final.
    for y in 0..h {
        let (above, cur) = d.split_at_mut(y * w);
        let above = if y == 0 { &outside[..] } else { &above[(y - 1) * w..] };
        let cur = &mut cur[..w];
        vertical(cur, above);
        along_row(cur, &b.data[y * w..(y + 1) * w], false);
    }
    // Backward: d = min(d, E + 3, S + 3, SE + 4, SW + 4); the row below is final.
    for y in (0..h).rev() {
        let (cur, below) = d.split_at_mut((y + 1) * w);
        let below = if y + 1 == h { &outside[..] } else { &below[..w] };
        let cur = &mut cur[y * w..];
        vertical(cur, below);
        along_row(cur, &b.data[y * w..(y + 1) * w], true);
    }
    // A pixel next to the background is at distance ~0.5 px from the edge; chamfer gives 3 (=1 px).
    for v in d.iter_mut() {
        *v = if *v == 0.0 { 0.0 } else { *v / 3.0 - 0.5 };
    }
    d
}

/// `a.min(b)` for values that are never NaN; compiles to one `minps` lane.
#[inline(always)]
fn min(a: f32, b: f32) -> f32 {
    if b < a { b } else { a }
}

/// `cur[i] = min(cur[i], other[i] + 3, other[i - 1] + 4, other[i + 1] + 4)` over a row, with
/// background (0) outside it (background stays 0: it is the minimum).
#[inline]
fn vertical(cur: &mut [f32], other: &[f32]) {
    let n = cur.len();
    let side = |i: usize| if i < n { other[i] } else { 0.0 };
    if n <= 2 {
        for i in 0..n {
            let l = if i > 0 { other[i - 1] } else { 0.0 };
            cur[i] = min(min(min(cur[i], other[i] + 3.0), l + 4.0), side(i + 1) + 4.0);
        }
        return;
    }
    cur[0] = min(min(min(cur[0], other[0] + 3.0), 4.0), other[1] + 4.0);
    cur[n - 1] = min(min(min(cur[n - 1], other[n - 1] + 3.0), other[n - 2] + 4.0), 4.0);
    for ((c, o), (l, r)) in
        cur[1..n - 1].iter_mut().zip(&other[1..n - 1]).zip(other[..n - 2].iter().zip(&other[2..]))
    {
        *c = min(min(min(*c, o + 3.0), l + 4.0), r + 4.0);
    }
}

/// `cur[i] = min(cur[i], cur[i ∓ 1] + 3)` left to right (or right to left with `reverse`) along
/// each ink run of the row `cur`; `ink` is the row of the bitmap. Runs start next to background
/// (0) or the image edge (background outside), so each run is independent. The chain runs on
/// integers (the values are integers), which is quicker than on f32.
#[inline]
fn along_row(cur: &mut [f32], ink: &[u8], reverse: bool) {
    let w = ink.len();
    let mut x = 0;
    while x < w {
        if ink[x] == 0 {
            x = find_ne(ink, x, 0);
            continue;
        }
        let mut end = find_ne(ink, x, ink[x]);
        while end < w && ink[end] != 0 {
            end = find_ne(ink, end, ink[end]);
        }
        let run = &mut cur[x..end];
        let mut prev = 0i32;
        if reverse {
            for v in run.iter_mut().rev() {
                prev = (*v as i32).min(prev + 3);
                *v = prev as f32;
            }
        } else {
            for v in run.iter_mut() {
                prev = (*v as i32).min(prev + 3);
                *v = prev as f32;
            }
        }
        x = end;
    }
}
