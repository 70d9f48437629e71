//! Connected components of a binary image from its runs (maximal horizontal stretches of equal
//! pixels), joined row to row with a union-find: specks (small ink blobs) and pinholes (small
//! background holes). Work is proportional to the number of runs, not of pixels.

use super::Bitmap;

/// Index of the first pixel of `row` at or after `start` that differs from `v`, or `row.len()`.
/// Compares eight pixels at a time.
#[inline]
pub(super) fn find_ne(row: &[u8], mut start: usize, v: u8) -> usize {
    let pat = u64::from_ne_bytes([v; 8]);
    while start + 8 <= row.len() {
        let mut a = [0u8; 8];
        a.copy_from_slice(&row[start..start + 8]);
        let x = u64::from_le_bytes(a) ^ pat;
        if x != 0 {
            return start + (x.trailing_zeros() / 8) as usize;
        }
        start += 8;
    }
    while start < row.len() && row[start] == v {
        start += 1;
    }
    start
}

/// Index of the last pixel of `row` that differs from `v` (`row` must have one). Compares
/// eight pixels at a time.
#[inline]
pub(super) fn rfind_ne(row: &[u8], v: u8) -> usize {
    let pat = u64::from_ne_bytes([v; 8]);
    let mut end = row.len();
    while end >= 8 {
        let mut a = [0u8; 8];
        a.copy_from_slice(&row[end - 8..end]);
        let x = u64::from_le_bytes(a) ^ pat;
        if x != 0 {
            return end - 1 - (x.leading_zeros() / 8) as usize;
        }
        end -= 8;
    }
    while end > 0 && row[end - 1] == v {
        end -= 1;
    }
    end.saturating_sub(1)
}

/// A run of pixels `x0..x1` of one row.
#[derive(Debug, Clone, Copy)]
struct Run {
    x0: u32,
    x1: u32,
    row: u32,
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

/// Sets every pixel of each connected component of pixels equal to `value` (8- or 4-connected)
/// for which `keep(area, touches_border)` is false to `replace`. `touches_border`: a pixel of the
/// component is on the first or last row or column.
fn relabel(b: &mut Bitmap, value: u8, conn8: bool, replace: u8, keep: impl Fn(u32, bool) -> bool) {
    let (w, h) = (b.width, b.height);
    // About four runs of each kind per row is typical for a glyph: few reallocations.
    let mut runs: Vec<Run> = Vec::with_capacity(4 * h);
    // runs[row_start[y]..row_start[y + 1]] are the runs of row y, left to right.
    let mut row_start: Vec<usize> = Vec::with_capacity(h + 1);
    for y in 0..h {
        row_start.push(runs.len());
        let row = &b.data[y * w..(y + 1) * w];
        let mut x = 0;
        while x < w {
            if row[x] != value {
                // Skip the run of other pixels.
                x = find_ne(row, x, row[x]);
                continue;
            }
            let end = find_ne(row, x, value);
            runs.push(Run { x0: x as u32, x1: end as u32, row: y as u32 });
            x = end;
        }
    }
    row_start.push(runs.len());
    if runs.is_empty() {
        return;
    }
    let mut parent: Vec<u32> = (0..runs.len() as u32).collect();
    // Runs of consecutive rows touch when their spans overlap (4-connected) or overlap after
    // growing by one pixel (8-connected: diagonal neighbours).
    let reach = conn8 as u32;
    for y in 1..h {
        let (mut i, ie) = (row_start[y - 1], row_start[y]);
        let (mut j, je) = (row_start[y], row_start[y + 1]);
        while i < ie && j < je {
            let (a, c) = (runs[i], runs[j]);
            if a.x0 < c.x1 + reach && c.x0 < a.x1 + reach {
                let (ra, rc) = (find(&mut parent, i as u32), find(&mut parent, j as u32));
                if ra != rc {
                    parent[ra.max(rc) as usize] = ra.min(rc);
                }
            }
            // Advance the run that ends first.
            if a.x1 <= c.x1 {
                i += 1;
            } else {
                j += 1;
            }
        }
    }
    let mut area = vec![0u32; runs.len()];
    let mut border = vec![false; runs.len()];
    for (k, run) in runs.iter().enumerate() {
        // Afterwards parent[k] is the root of run k.
        let r = find(&mut parent, k as u32);
        parent[k] = r;
        area[r as usize] += run.x1 - run.x0;
        border[r as usize] |=
            run.x0 == 0 || run.x1 as usize == w || run.row == 0 || run.row as usize + 1 == h;
    }
    for (run, &r) in runs.iter().zip(&parent) {
        if !keep(area[r as usize], border[r as usize]) {
            let y = run.row as usize;
            b.data[y * w + run.x0 as usize..y * w + run.x1 as usize].fill(replace);
        }
    }
}

/// Removes 8-connected ink blobs smaller than `min_area` px².
pub fn remove_specks(b: &mut Bitmap, min_area: u32) {
    relabel(b, 1, true, 0, |area, _| area >= min_area);
}

/// Fills 4-connected background holes smaller than `max_area` px² that do not touch the border.
pub fn fill_pinholes(b: &mut Bitmap, max_area: u32) {
    relabel(b, 0, false, 1, |area, border| border || area >= max_area);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finding_the_next_and_last_different_pixel() {
        let mut rng = fastrand::Rng::with_seed(11);
        for _ in 0..2000 {
            let n = rng.usize(0..120);
            let sparse = rng.u8(..60) + 2;
            let row: Vec<u8> = (0..n).map(|_| (rng.u8(..sparse) == 0) as u8).collect();
            let v = rng.u8(..2);
            let start = rng.usize(0..=n);
            let slow = (start..n).find(|&i| row[i] != v).unwrap_or(n);
            assert_eq!(find_ne(&row, start, v), slow, "{row:?} {start} {v}");
            if let Some(last) = (0..n).rev().find(|&i| row[i] != v) {
                assert_eq!(rfind_ne(&row, v), last, "{row:?} {v}");
            }
        }
    }
}
