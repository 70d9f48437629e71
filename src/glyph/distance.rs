//! Distance transform: for every ink pixel, the Euclidean-ish (chamfer 3-4) distance to the
//! nearest background pixel, work px. Twice the value at a skeleton pixel is the stroke width.
//!
//! The two raster passes work in the output buffer itself (chamfer values are small integers,
//! exact in f32). Each pass is split into a part from the previous row (independent per pixel,
//! so it vectorises) and a part along the row; both run only over the ink runs of the row
//! (found once), as background stays 0.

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
    // The ink runs of every row (background stays 0 in both passes: it is the minimum), found
    // once: runs[row_start[y]..row_start[y + 1]] are row y's, as (x0, x1).
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut row_start = Vec::with_capacity(h + 1);
    for y in 0..h {
        row_start.push(runs.len());
        ink_runs(&b.data[y * w..(y + 1) * w], &mut runs);
    }
    row_start.push(runs.len());
    // The row outside the image: background.
    let outside = vec![0.0f32; w];
    // Forward: d = min(d, W + 3, N + 3, NW + 4, NE + 4); the row above is final.
    for y in 0..h {
        let (above, cur) = d.split_at_mut(y * w);
        let above = if y == 0 { &outside[..] } else { &above[(y - 1) * w..] };
        let cur = &mut cur[..w];
        for &(x0, x1) in &runs[row_start[y]..row_start[y + 1]] {
            vertical(cur, above, x0, x1);
            along_run(&mut cur[x0..x1], false);
        }
    }
    // Backward: d = min(d, E + 3, S + 3, SE + 4, SW + 4); the row below is final.
    for y in (0..h).rev() {
        let (cur, below) = d.split_at_mut((y + 1) * w);
        let below = if y + 1 == h { &outside[..] } else { &below[..w] };
        let cur = &mut cur[y * w..];
        for &(x0, x1) in &runs[row_start[y]..row_start[y + 1]] {
            vertical(cur, below, x0, x1);
            along_run(&mut cur[x0..x1], true);
        }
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

/// `cur[i] = min(cur[i], other[i] + 3, other[i - 1] + 4, other[i + 1] + 4)` for `i` in
/// `x0..x1`, with background (0) outside the row.
#[inline]
fn vertical(cur: &mut [f32], other: &[f32], x0: usize, x1: usize) {
    let n = cur.len();
    let one = |cur: &mut [f32], i: usize| {
        let l = if i > 0 { other[i - 1] } else { 0.0 };
        let r = if i + 1 < n { other[i + 1] } else { 0.0 };
        cur[i] = min(min(min(cur[i], other[i] + 3.0), l + 4.0), r + 4.0);
    };
    // The pixels with both neighbours inside the row, in one loop that vectorises.
    let (a, b) = (x0.max(1), x1.min(n.saturating_sub(1)));
    if a >= b {
        for i in x0..x1 {
            one(cur, i);
        }
        return;
    }
    for i in x0..a {
        one(cur, i);
    }
    for ((c, o), (l, r)) in
        cur[a..b].iter_mut().zip(&other[a..b]).zip(other[a - 1..b - 1].iter().zip(&other[a + 1..b + 1]))
    {
        *c = min(min(min(*c, o + 3.0), l + 4.0), r + 4.0);
    }
    for i in b..x1 {
        one(cur, i);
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

/// `run[i] = min(run[i], run[i ∓ 1] + 3)` left to right (or right to left with `reverse`) along
/// one ink run, which starts next to background (0) or the image edge (background outside), so
/// each run is independent. The chain runs on integers (the values are integers), which is
/// quicker than on f32.
#[inline]
fn along_run(run: &mut [f32], reverse: bool) {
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
}
