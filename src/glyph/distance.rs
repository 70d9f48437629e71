//! Distance transform: for every ink pixel, the Euclidean-ish (chamfer 3-4) distance to the
//! nearest background pixel, work px. Twice the value at a skeleton pixel is the stroke width.
//!
//! The two raster passes are split into a part from the previous row (independent per pixel, so
//! it vectorises) and a part along the row, run only over the ink runs of the row.

use super::Bitmap;
use super::components::find_ne;

/// Chamfer (3, 4) distance to the background, in px (≈ Euclidean within 8 %); 0 on background.
/// Outside the image counts as background.
pub fn distance_transform(b: &Bitmap) -> Vec<f32> {
    let (w, h) = (b.width, b.height);
    const INF: u32 = u32::MAX / 4;
    // Padded by one pixel of background on every side, so the passes need no bounds checks.
    let pw = w + 2;
    let mut d = vec![0u32; pw * (h + 2)];
    for y in 0..h {
        let (src, dst) = (&b.data[y * w..(y + 1) * w], &mut d[(y + 1) * pw + 1..(y + 1) * pw + 1 + w]);
        for (di, &bi) in dst.iter_mut().zip(src) {
            *di = if bi != 0 { INF } else { 0 };
        }
    }
    // Forward: d = min(d, W + 3, N + 3, NW + 4, NE + 4); the row above is final.
    for y in 1..=h {
        let (above, cur) = d.split_at_mut(y * pw);
        let above = &above[(y - 1) * pw..];
        let cur = &mut cur[..pw];
        vertical(cur, above);
        along_row(cur, &b.data[(y - 1) * w..y * w], false);
    }
    // Backward: d = min(d, E + 3, S + 3, SE + 4, SW + 4); the row below is final.
    for y in (1..=h).rev() {
        let (cur, below) = d.split_at_mut((y + 1) * pw);
        let cur = &mut cur[y * pw..];
        vertical(cur, &below[..pw]);
        along_row(cur, &b.data[(y - 1) * w..y * w], true);
    }
    // A pixel next to the background is at distance ~0.5 px from the edge; chamfer gives 3 (=1 px).
    let mut out = Vec::with_capacity(w * h);
    for y in 1..=h {
        out.extend(
            d[y * pw + 1..y * pw + 1 + w].iter().map(|&v| if v == 0 { 0.0 } else { v as f32 / 3.0 - 0.5 }),
        );
    }
    out
}

/// `cur[i] = min(cur[i], other[i] + 3, other[i - 1] + 4, other[i + 1] + 4)` for the inner
/// pixels of a padded row (background stays 0: it is the minimum).
#[inline]
fn vertical(cur: &mut [u32], other: &[u32]) {
    let n = cur.len();
    for ((c, o), (l, r)) in
        cur[1..n - 1].iter_mut().zip(&other[1..n - 1]).zip(other[..n - 2].iter().zip(&other[2..]))
    {
        *c = (*c).min(o + 3).min(l + 4).min(r + 4);
    }
}

/// `cur[i] = min(cur[i], cur[i ∓ 1] + 3)` left to right (or right to left with `reverse`) along
/// each ink run of the padded row `cur`; `ink` is the unpadded row of the bitmap. Runs start
/// next to background (0), so each run is independent.
#[inline]
fn along_row(cur: &mut [u32], ink: &[u8], reverse: bool) {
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
        // Padded indices x + 1 ..= end of the run; the pixel before (after) it is background.
        let run = &mut cur[x + 1..end + 1];
        if reverse {
            let mut prev = 0u32;
            for v in run.iter_mut().rev() {
                prev = (*v).min(prev + 3);
                *v = prev;
            }
        } else {
            let mut prev = 0u32;
            for v in run.iter_mut() {
                prev = (*v).min(prev + 3);
                *v = prev;
            }
        }
        x = end;
    }
}
