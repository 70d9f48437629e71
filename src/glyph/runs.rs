//! The runs of a binary image: per row, the maximal horizontal stretches `x0..x1` of ink (work
//! or image px, x1 exclusive), found once and shared by the steps that work on runs rather than
//! pixels (speck removal, pinhole filling, the distance transform, the packing for thinning).
//!
//! A row's runs are found 64 pixels at a time: the row is packed to words (bit i = pixel i) and
//! the run boundaries are the set bits of `word ^ (word << 1)`, so the cost is one step per word
//! and one per boundary, with no per-pixel branch.

use super::Bitmap;
use super::packed::{at_or_below64, pack64};

/// The runs of one pixel value of a binary image, row by row, left to right.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Runs {
    /// Width, px.
    pub width: usize,
    /// Height, px.
    pub height: usize,
    /// Run boundaries: run k is `bounds[2k]..bounds[2k + 1]`, px.
    bounds: Vec<u32>,
    /// Row y's runs are `row_start[y]..row_start[y + 1]` (run indices); `height + 1` entries.
    row_start: Vec<u32>,
}

impl Runs {
    /// The runs of ink (any non-zero value) of `b`.
    pub fn ink(b: &Bitmap) -> Self {
        Self::of(b, false)
    }

    /// The runs of background (zero) of `b`.
    pub fn background(b: &Bitmap) -> Self {
        Self::of(b, true)
    }

    /// The runs of ink (`zero` false) or background (`zero` true) of `b`.
    fn of(b: &Bitmap, zero: bool) -> Self {
        let w = b.width;
        Self::from_words(w, b.height, |y, x| {
            let chunk = &b.data[y * w + x..y * w + (x + 64).min(w)];
            let word = pack64(chunk);
            if zero {
                // Only the chunk's own pixels: the bits past a short last chunk stay clear.
                let valid = if chunk.len() == 64 { !0 } else { (1u64 << chunk.len()) - 1 };
                !word & valid
            } else {
                word
            }
        })
    }

    /// The runs of the pixels of a `width × height` gray image (`px`, row-major) at or below
    /// `t` (ink of a threshold), without an image of them in between.
    pub fn at_or_below(px: &[u8], width: usize, height: usize, t: u8) -> Self {
        Self::from_words(width, height, |y, x| {
            at_or_below64(&px[y * width + x..y * width + (x + 64).min(width)], t)
        })
    }

    /// Number of pixels in the runs.
    pub fn area(&self) -> usize {
        self.all().iter().map(|r| (r[1] - r[0]) as usize).sum()
    }

    /// The runs of the set bits of `word(y, x)`: the up to 64 pixels of row y from column x (a
    /// multiple of 64), pixel x + i as bit i, the bits past the row's end clear.
    fn from_words(w: usize, h: usize, mut word_at: impl FnMut(usize, usize) -> u64) -> Self {
        // About four runs a row is typical for a glyph; a few reallocations otherwise.
        let mut bounds = Vec::with_capacity(8 * h);
        let mut row_start = Vec::with_capacity(h + 1);
        for y in 0..h {
            row_start.push((bounds.len() / 2) as u32);
            // The pixel left of the current word (outside the row: not in a run).
            let mut carry = 0u64;
            for j in 0..w.div_ceil(64) {
                let word = word_at(y, 64 * j);
                // A set bit at every pixel that differs from its left neighbour.
                let mut edges = word ^ ((word << 1) | carry);
                carry = word >> 63;
                let base = (j * 64) as u32;
                while edges != 0 {
                    bounds.push(base + edges.trailing_zeros());
                    edges &= edges - 1;
                }
            }
            // A run reaching the end of the row (a short last chunk closes it itself).
            if bounds.len() % 2 == 1 {
                bounds.push(w as u32);
            }
        }
        row_start.push((bounds.len() / 2) as u32);
        Self { width: w, height: h, bounds, row_start }
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        self.bounds.len() / 2
    }

    /// Whether there is no run at all.
    pub fn is_empty(&self) -> bool {
        self.bounds.is_empty()
    }

    /// Row y's runs as `[x0, x1]`, left to right.
    #[inline]
    pub fn row(&self, y: usize) -> &[[u32; 2]] {
        let (a, b) = (self.row_start[y] as usize, self.row_start[y + 1] as usize);
        self.bounds[2 * a..2 * b].as_chunks::<2>().0
    }

    /// The index of row y's first run (runs are numbered in raster order).
    #[inline]
    fn first_of_row(&self, y: usize) -> usize {
        self.row_start[y] as usize
    }

    /// Every run as `[x0, x1]`, in raster order.
    pub fn all(&self) -> &[[u32; 2]] {
        self.bounds.as_chunks::<2>().0
    }

    /// The other value's runs: the gaps between these runs and the row ends.
    pub fn complement(&self) -> Self {
        self.complement_of(|_| true)
    }

    /// The gaps between the runs k with `keep(k)` true and the row ends.
    fn complement_of(&self, keep: impl Fn(usize) -> bool) -> Self {
        let w = self.width as u32;
        let mut bounds = Vec::with_capacity(self.bounds.len() + 2 * self.height);
        let mut row_start = Vec::with_capacity(self.height + 1);
        for y in 0..self.height {
            row_start.push((bounds.len() / 2) as u32);
            let first = self.first_of_row(y);
            // The start of the current gap.
            let mut x = 0u32;
            for (k, r) in self.row(y).iter().enumerate() {
                if !keep(first + k) {
                    continue;
                }
                if r[0] > x {
                    bounds.extend([x, r[0]]);
                }
                x = r[1];
            }
            if x < w {
                bounds.extend([x, w]);
            }
        }
        row_start.push((bounds.len() / 2) as u32);
        Self { width: self.width, height: self.height, bounds, row_start }
    }

    /// These runs less the runs k with `keep(k)` false.
    pub(super) fn filtered(&self, keep: impl Fn(usize) -> bool) -> Self {
        let mut bounds = Vec::with_capacity(self.bounds.len());
        let mut row_start = Vec::with_capacity(self.height + 1);
        for y in 0..self.height {
            row_start.push((bounds.len() / 2) as u32);
            let first = self.first_of_row(y);
            for (k, r) in self.row(y).iter().enumerate() {
                if keep(first + k) {
                    bounds.extend(r);
                }
            }
        }
        row_start.push((bounds.len() / 2) as u32);
        Self { width: self.width, height: self.height, bounds, row_start }
    }

    /// The image with these runs as ink (1) on background (0).
    pub fn to_bitmap(&self) -> Bitmap {
        let mut b = Bitmap::new(self.width, self.height);
        self.paint(&mut b, 1, |_| true);
        b
    }

    /// Sets the pixels of the runs k with `which(k)` true to `value` in `b` (same size).
    pub(super) fn paint(&self, b: &mut Bitmap, value: u8, which: impl Fn(usize) -> bool) {
        let w = self.width;
        for y in 0..self.height {
            let first = self.first_of_row(y);
            let row = &mut b.data[y * w..(y + 1) * w];
            for (k, r) in self.row(y).iter().enumerate() {
                if which(first + k) {
                    row[r[0] as usize..r[1] as usize].fill(value);
                }
            }
        }
    }

    /// Whether each run belongs to a connected component (runs of consecutive rows touching
    /// edge to edge, and with `conn8` also corner to corner) for which `keep(area px²,
    /// touches_border)` is true; `touches_border`: a pixel of it is on the first or last row or
    /// column.
    pub(super) fn components_kept(&self, conn8: bool, keep: impl Fn(u32, bool) -> bool) -> Vec<bool> {
        let n = self.len();
        let mut parent = self.linked(conn8);
        let mut area = vec![0u32; n];
        let mut border = vec![false; n];
        let (w, last) = (self.width as u32, self.height.saturating_sub(1));
        for y in 0..self.height {
            let first = self.first_of_row(y);
            let edge_row = y == 0 || y == last;
            for (k, r) in self.row(y).iter().enumerate() {
                let k = first + k;
                // Afterwards parent[k] is the root of run k.
                let root = find(&mut parent, k as u32);
                parent[k] = root;
                area[root as usize] += r[1] - r[0];
                border[root as usize] |= edge_row || r[0] == 0 || r[1] == w;
            }
        }
        parent.iter().map(|&r| keep(area[r as usize], border[r as usize])).collect()
    }

    /// A label per pixel (`y · width + x`): 0 off the runs, otherwise 1 + the index of the first
    /// run of the pixel's connected component (runs touching as [`Self::components_kept`]
    /// says), so two pixels have the same non-zero label exactly when they are connected.
    pub(super) fn component_labels(&self, conn8: bool) -> Vec<u32> {
        let mut parent = self.linked(conn8);
        let w = self.width;
        let mut label = vec![0u32; w * self.height];
        for y in 0..self.height {
            let first = self.first_of_row(y);
            for (k, r) in self.row(y).iter().enumerate() {
                let root = find(&mut parent, (first + k) as u32);
                label[y * w + r[0] as usize..y * w + r[1] as usize].fill(root + 1);
            }
        }
        label
    }

    /// The union-find forest (a parent per run) that links the runs of consecutive rows
    /// touching edge to edge, and with `conn8` also corner to corner; a root is the smallest run
    /// index of its component.
    fn linked(&self, conn8: bool) -> Vec<u32> {
        let n = self.len();
        let runs = self.all();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        // Runs of consecutive rows touch when their spans overlap (4-connected) or overlap after
        // growing by one pixel (8-connected: diagonal neighbours).
        let reach = conn8 as u32;
        for y in 1..self.height {
            let (mut i, ie) = (self.first_of_row(y - 1), self.first_of_row(y));
            let (mut j, je) = (ie, self.first_of_row(y + 1));
            while i < ie && j < je {
                let (a, c) = (runs[i], runs[j]);
                if a[0] < c[1] + reach && c[0] < a[1] + reach {
                    let (ra, rc) = (find(&mut parent, i as u32), find(&mut parent, j as u32));
                    if ra != rc {
                        parent[ra.max(rc) as usize] = ra.min(rc);
                    }
                }
                // Advance the run that ends first.
                if a[1] <= c[1] {
                    i += 1;
                } else {
                    j += 1;
                }
            }
        }
        parent
    }

    /// These ink runs less the 8-connected blobs smaller than `min_area` px² (as
    /// [`super::remove_specks`]); the runs themselves when there is none (the usual case).
    pub fn without_specks(self, min_area: u32) -> Self {
        let kept = self.components_kept(true, |area, _| area >= min_area);
        if kept.iter().all(|&k| k) {
            return self;
        }
        self.filtered(|k| kept[k])
    }

    /// These ink runs with the 4-connected background holes smaller than `max_area` px² that do
    /// not touch the border filled (as [`super::fill_pinholes`]); the runs themselves when there
    /// is none (the usual case: the gaps between the runs, all kept, give the runs back).
    pub fn with_pinholes_filled(self, max_area: u32) -> Self {
        let gaps = self.complement();
        let kept = gaps.components_kept(false, |area, border| border || area >= max_area);
        if kept.iter().all(|&k| k) {
            return self;
        }
        // Ink is what the background runs left open leave.
        gaps.complement_of(|k| kept[k])
    }
}

/// The root of `i` in the union-find forest `parent`, halving the path on the way.
fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_bitmap(rng: &mut fastrand::Rng) -> Bitmap {
        let (w, h) = (rng.usize(0..200), rng.usize(0..40));
        let sparse = rng.u8(..8) + 2;
        let mut b = Bitmap::new(w, h);
        for v in b.data.iter_mut() {
            *v = (rng.u8(..sparse) == 0) as u8;
        }
        // Some long runs across word boundaries.
        for _ in 0..rng.usize(0..4) {
            if w > 0 && h > 0 {
                let y = rng.usize(0..h);
                let (a, c) = (rng.usize(0..w), rng.usize(0..w));
                b.data[y * w + a.min(c)..y * w + a.max(c) + 1].fill(rng.u8(..2));
            }
        }
        b
    }

    /// The runs of `value` (0, or non-zero), pixel by pixel.
    fn slow_runs(b: &Bitmap, ink: bool) -> Vec<Vec<[u32; 2]>> {
        (0..b.height)
            .map(|y| {
                let row = &b.data[y * b.width..(y + 1) * b.width];
                let mut out = Vec::new();
                let mut x = 0;
                while x < row.len() {
                    if (row[x] != 0) != ink {
                        x += 1;
                        continue;
                    }
                    let s = x;
                    while x < row.len() && (row[x] != 0) == ink {
                        x += 1;
                    }
                    out.push([s as u32, x as u32]);
                }
                out
            })
            .collect()
    }

    #[test]
    fn runs_and_pixels_round_trip() {
        let mut rng = fastrand::Rng::with_seed(0x7275);
        for case in 0..3000 {
            let b = random_bitmap(&mut rng);
            let (ink, bg) = (Runs::ink(&b), Runs::background(&b));
            let (want_ink, want_bg) = (slow_runs(&b, true), slow_runs(&b, false));
            for y in 0..b.height {
                assert_eq!(ink.row(y), &want_ink[y][..], "ink, case {case} row {y}");
                assert_eq!(bg.row(y), &want_bg[y][..], "background, case {case} row {y}");
            }
            assert_eq!(ink.len(), want_ink.iter().map(Vec::len).sum::<usize>());
            assert_eq!(ink.to_bitmap(), b, "case {case}");
            assert_eq!(ink.complement(), bg, "case {case}");
            assert_eq!(bg.complement(), ink, "case {case}");
            assert_eq!(ink.is_empty(), b.count() == 0);
        }
    }

    #[test]
    fn component_labels_join_what_touches() {
        // Two runs touching corner to corner, and a U whose arms join only at its bottom.
        let mut b = Bitmap::new(12, 6);
        b.set(0, 0, true);
        b.set(1, 1, true);
        for y in 0..5 {
            b.set(5, y, true);
            b.set(9, y, true);
        }
        for x in 5..10 {
            b.set(x, 5, true);
        }
        let l8 = Runs::ink(&b).component_labels(true);
        let l4 = Runs::ink(&b).component_labels(false);
        let at = |l: &[u32], x: usize, y: usize| l[y * 12 + x];
        assert_eq!(at(&l8, 0, 0), at(&l8, 1, 1));
        assert_ne!(at(&l4, 0, 0), at(&l4, 1, 1));
        assert_eq!(at(&l8, 5, 0), at(&l8, 9, 0), "the U's arms join at its bottom");
        assert_eq!(at(&l4, 5, 0), at(&l4, 9, 0));
        assert_ne!(at(&l8, 0, 0), at(&l8, 5, 0));
        assert_eq!(at(&l8, 3, 0), 0, "paper");
        assert!(l8.iter().zip(&b.data).all(|(&l, &v)| (l != 0) == (v != 0)));
    }

    #[test]
    fn non_binary_ink_values_are_ink() {
        let b = Bitmap { width: 5, height: 1, data: vec![0, 7, 255, 0, 1] };
        assert_eq!(Runs::ink(&b).row(0), &[[1, 3], [4, 5]]);
        assert_eq!(Runs::background(&b).row(0), &[[0, 1], [3, 4]]);
    }

    /// `clean::crop_scale` keeps the work image when the clean-up leaves the run count alone:
    /// that count changes whenever the speck removal or the pinhole filling changes anything.
    #[test]
    fn specks_and_pinholes_change_the_run_count_when_they_change_the_runs() {
        let mut rng = fastrand::Rng::with_seed(0x5c07);
        let (mut changed, mut same) = (0, 0);
        for case in 0..600 {
            let b = if case % 2 == 0 {
                crate::glyph::equivalence_tests::random_shape(&mut rng)
            } else {
                random_bitmap(&mut rng)
            };
            let ink = Runs::ink(&b);
            for (specks, pinholes) in [(1, 1), (3, 3), (12, 8), (40, 40), (500, 2), (2, 500)] {
                let clean = ink.clone().without_specks(specks).with_pinholes_filled(pinholes);
                let unchanged = clean == ink;
                assert_eq!(clean.len() == ink.len(), unchanged, "case {case}, {specks} / {pinholes}");
                if unchanged {
                    assert_eq!(clean.to_bitmap(), b, "case {case}");
                    same += 1;
                } else {
                    changed += 1;
                }
            }
        }
        assert!(changed > 100 && same > 100, "both outcomes tested: {changed} changed, {same} same");
    }

    #[test]
    fn specks_and_pinholes_on_runs_match_the_pixel_versions() {
        let mut rng = fastrand::Rng::with_seed(0x5be5);
        for case in 0..300 {
            let b = crate::glyph::equivalence_tests::random_shape(&mut rng);
            let ink = Runs::ink(&b);
            for area in [1, 3, 12, 40, 500] {
                let mut slow = b.clone();
                crate::glyph::reference::components::remove_specks(&mut slow, area);
                assert_eq!(ink.clone().without_specks(area).to_bitmap(), slow, "specks {area}, case {case}");
                let mut slow = b.clone();
                crate::glyph::reference::components::fill_pinholes(&mut slow, area);
                assert_eq!(
                    ink.clone().with_pinholes_filled(area).to_bitmap(),
                    slow,
                    "pinholes {area}, case {case}"
                );
            }
        }
    }
}
