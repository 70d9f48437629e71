//! Connected components of a binary image from its runs (maximal horizontal stretches of equal
//! pixels, [`Runs`]), joined row to row with a union-find: specks (small ink blobs) and pinholes
//! (small background holes). Work is proportional to the number of runs, not of pixels.

use super::Bitmap;
use super::runs::Runs;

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

/// Sets every pixel of each connected component of pixels equal to `value` (0 or 1; 8- or
/// 4-connected) for which `keep(area, touches_border)` is false to `replace`, from the runs of
/// `value` ([`Runs::components_kept`]).
fn relabel(b: &mut Bitmap, value: u8, conn8: bool, replace: u8, keep: impl Fn(u32, bool) -> bool) {
    let runs = if value == 0 { Runs::background(b) } else { Runs::ink(b) };
    if runs.is_empty() {
        return;
    }
    let kept = runs.components_kept(conn8, keep);
    runs.paint(b, replace, |k| !kept[k]);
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
