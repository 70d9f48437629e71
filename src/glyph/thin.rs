//! Zhang-Suen thinning (1984) with Lü and Wang's correction (1986: a pixel needs B ≥ 3 ink
//! neighbours, not 2, to be deleted) to a one-pixel, 8-connected skeleton, followed by removal
//! of the redundant corner pixels of 4-connected staircases, so every line pixel has two
//! neighbours. With B ≥ 2 a stroke at 45° is peeled to a two-pixel diagonal that one iteration
//! then deletes whole, and every line end is eroded by about a stroke width; B ≥ 3 keeps both
//! (an exact 45° stroke may stay two pixels thick in places).
//!
//! The image is bit-packed (64 pixels per word, strip by strip: see [`Packed`]) and each
//! sub-iteration evaluates the deletion rule on 64 pixels at once with bitwise logic (the rule is
//! [`LUT`], checked bit for bit by a test). A sub-iteration sweeps each 64-pixel strip over the
//! rows near the pixels deleted in the previous two sub-iterations (at first: from its first to
//! its last ink word) with contiguous loads, which the compiler turns into vector instructions
//! (AVX2 when the processor has it: four words per instruction); the deletions are applied after
//! the sweep, as the rule requires.
//!
//! Neighbour code: bit 0 = N (above), then clockwise: NE, E, SE, S, SW, W, NW (bit 7) — the
//! paper's P1..P8.

use super::Bitmap;
use super::packed::Packed;
use super::runs::Runs;

/// Offsets of P1..P8 (N, NE, E, SE, S, SW, W, NW) as (dx, dy), y down.
pub const NEIGHBOURS: [(i32, i32); 8] =
    [(0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1)];

const fn zs_lut(step: usize) -> [bool; 256] {
    let mut lut = [false; 256];
    let mut code = 0usize;
    while code < 256 {
        let b = (code as u32).count_ones();
        let mut a = 0;
        let mut i = 0;
        while i < 8 {
            if (code >> i) & 1 == 0 && (code >> ((i + 1) % 8)) & 1 == 1 {
                a += 1;
            }
            i += 1;
        }
        let (n, e, s, w) = (code & 1, (code >> 2) & 1, (code >> 4) & 1, (code >> 6) & 1);
        let cond =
            if step == 0 { n * e * s == 0 && e * s * w == 0 } else { n * e * w == 0 && n * s * w == 0 };
        lut[code] = b >= 3 && b <= 6 && a == 1 && cond;
        code += 1;
    }
    lut
}

/// Zhang-Suen deletion rule of sub-iteration 0 and 1, indexed by the neighbour code: 3 ≤ B ≤ 6
/// ink neighbours, A = 1 background-to-ink transition around the pixel, and the sub-iteration's
/// condition on N, E, S, W.
pub const LUT: [[bool; 256]; 2] = [zs_lut(0), zs_lut(1)];

/// The eight neighbour planes of 64 pixels, in code order (N, NE, E, SE, S, SW, W, NW): bit j
/// of plane k is neighbour k of pixel j of the word.
#[inline(always)]
fn planes(up: [u64; 3], mid: [u64; 3], down: [u64; 3]) -> [u64; 8] {
    // Bit j is the pixel at x = j; its east neighbour is bit j + 1 (from the next word at j = 63).
    let east = |r: [u64; 3]| (r[1] >> 1) | (r[2] << 63);
    let west = |r: [u64; 3]| (r[1] << 1) | (r[0] >> 63);
    [up[1], east(up), east(mid), east(down), down[1], west(down), west(mid), west(up)]
}

/// Bit j set where pixel j of the word is deleted by the Zhang-Suen rule of `step`
/// (`LUT[step][code]`), bitwise over the 64 pixels of `mid[1]`.
#[inline(always)]
fn deletable(up: [u64; 3], mid: [u64; 3], down: [u64; 3], step: usize) -> u64 {
    let p = planes(up, mid, down);
    // Exactly one 0 → 1 transition in the cycle P1..P8, P1 (A = 1): then the ink neighbours
    // form one arc, so B ≥ 3 iff three neighbouring ones are ink, and B ≤ 6 iff two neighbouring
    // ones are background.
    let (mut t1, mut t2) = (0u64, 0u64);
    let (mut three_ink, mut no_two_bg) = (0u64, !0u64);
    for k in 0..8 {
        let (v, next) = (p[k], p[(k + 1) % 8]);
        three_ink |= v & next & p[(k + 2) % 8];
        no_two_bg &= v | next;
        let t = next & !v;
        t2 |= t1 & t;
        t1 |= t;
    }
    let (n, e, s, w) = (p[0], p[2], p[4], p[6]);
    let cond = if step == 0 { !(n & e & s) & !(e & s & w) } else { !(n & e & w) & !(n & s & w) };
    mid[1] & three_ink & !no_two_bg & t1 & !t2 & cond
}

/// [`deletable`] for the equivalence test.
#[cfg(test)]
pub(super) fn deletable_for_test(up: [u64; 3], mid: [u64; 3], down: [u64; 3], step: usize) -> u64 {
    deletable(up, mid, down, step)
}

/// [`deletable`] of every word of one strip in the rows `lo..hi` (`m`: the strip, `l` and `r`:
/// its left and right neighbours, whole columns of `rows` words; `1 ≤ lo`, `hi < rows`) into
/// `out[..hi - lo]`; returns the OR of all of them (zero: nothing to delete).
#[inline(always)]
fn sweep<const STEP: usize>(l: &[u64], m: &[u64], r: &[u64], lo: usize, hi: usize, out: &mut [u64]) -> u64 {
    let n = hi - lo;
    let (lu, mu, ru) = (&l[lo - 1..hi - 1], &m[lo - 1..hi - 1], &r[lo - 1..hi - 1]);
    let (lm, mm, rm) = (&l[lo..hi], &m[lo..hi], &r[lo..hi]);
    let (ld, md, rd) = (&l[lo + 1..hi + 1], &m[lo + 1..hi + 1], &r[lo + 1..hi + 1]);
    let out = &mut out[..n];
    let mut any = 0u64;
    for i in 0..n {
        let d = deletable([lu[i], mu[i], ru[i]], [lm[i], mm[i], rm[i]], [ld[i], md[i], rd[i]], STEP);
        out[i] = d;
        any |= d;
    }
    any
}

/// [`sweep`] compiled for AVX2 (only called when the processor has it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sweep_avx2<const STEP: usize>(
    l: &[u64],
    m: &[u64],
    r: &[u64],
    lo: usize,
    hi: usize,
    out: &mut [u64],
) -> u64 {
    sweep::<STEP>(l, m, r, lo, hi, out)
}

/// One strip's sweep for sub-iteration `step`, with AVX2 when `avx2` (the processor has it).
#[inline]
fn sweep_strip(
    avx2: bool,
    step: usize,
    (l, m, r): (&[u64], &[u64], &[u64]),
    (lo, hi): (usize, usize),
    out: &mut [u64],
) -> u64 {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is true only when the running processor supports AVX2
        // (`is_x86_feature_detected!` in `thin`).
        return unsafe {
            if step == 0 {
                sweep_avx2::<0>(l, m, r, lo, hi, out)
            } else {
                sweep_avx2::<1>(l, m, r, lo, hi, out)
            }
        };
    }
    let _ = avx2;
    if step == 0 { sweep::<0>(l, m, r, lo, hi, out) } else { sweep::<1>(l, m, r, lo, hi, out) }
}

/// Whether the running processor has AVX2.
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The rows `lo..hi` of a strip from its first to its last non-zero word (`lo == hi`: none).
fn ink_rows(strip: &[u64]) -> (usize, usize) {
    let Some(lo) = strip.iter().position(|&v| v != 0) else { return (0, 0) };
    let hi = strip.iter().rposition(|&v| v != 0).map_or(lo, |i| i + 1);
    (lo, hi)
}

/// Thins `b` (values 0 or 1) to a one-pixel-wide 8-connected skeleton (same size).
pub fn thin(b: &Bitmap) -> Bitmap {
    thin_with_ink(b).0
}

/// [`thin`] with the skeleton's [`Bitmap::ink_indices`] (taken from the packed image).
pub(super) fn thin_with_ink(b: &Bitmap) -> (Bitmap, Vec<usize>) {
    thin_packed_with_ink(Packed::from_bitmap(b))
}

/// [`thin`] of the image whose ink runs are `ink`, with the skeleton's [`Bitmap::ink_indices`]
/// (taken from the packed image).
pub(super) fn thin_runs_with_ink(ink: &Runs) -> (Bitmap, Vec<usize>) {
    thin_packed_with_ink(Packed::from_runs(ink))
}

/// Thins the packed image; the skeleton and its ink indices.
fn thin_packed_with_ink(mut img: Packed) -> (Bitmap, Vec<usize>) {
    thin_packed(&mut img, has_avx2());
    remove_staircase_corners(&mut img);
    // The skeleton is a thin set: its pixels set one by one on a cleared image cost less than
    // unpacking every word.
    let on = img.ink_indices();
    let mut skeleton = Bitmap::new(img.width, img.height);
    for &i in &on {
        skeleton.data[i] = 1;
    }
    (skeleton, on)
}

/// [`thin`] without AVX2 whatever the processor, for the equivalence test.
#[cfg(test)]
pub(super) fn thin_portable_for_test(b: &Bitmap) -> Bitmap {
    let mut img = Packed::from_bitmap(b);
    thin_packed(&mut img, false);
    remove_staircase_corners(&mut img);
    img.to_bitmap()
}

/// The staircase pass alone on `b`, for the equivalence test.
#[cfg(test)]
pub(super) fn remove_staircase_corners_for_test(b: &Bitmap) -> Bitmap {
    let mut img = Packed::from_bitmap(b);
    remove_staircase_corners(&mut img);
    img.to_bitmap()
}

/// A range of word rows `lo..hi` of one strip (`lo >= hi`: empty).
type Rows = (usize, usize);

/// The smallest range holding both `a` and `b`.
fn union(a: Rows, b: Rows) -> Rows {
    match (a.0 < a.1, b.0 < b.1) {
        (false, _) => b,
        (_, false) => a,
        _ => (a.0.min(b.0), a.1.max(b.1)),
    }
}

/// The Zhang–Suen sub-iterations on `img` until two in a row delete nothing; `avx2`: use the
/// AVX2 sweep (the processor must have it).
///
/// Only the words whose 3 × 3 word neighbourhood lost pixels in the previous two sub-iterations
/// are evaluated (the rule is a function of the neighbourhood and the sub-iteration's parity:
/// a word evaluated two sub-iterations ago whose neighbourhood has not changed since keeps no
/// deletable pixel); per strip, as one range of rows, the union of the deletions of its own
/// and its two neighbouring strips, one row wider on each side.
fn thin_packed(img: &mut Packed, avx2: bool) {
    let (cols, rows) = (img.cols, img.rows);
    let mut del = vec![0u64; cols * rows];
    // Per strip, the rows from its first to its last ink word (the frame strips stay empty).
    let mut spans: Vec<Rows> = (0..cols)
        .map(
            |c| if c == 0 || c + 1 == cols { (0, 0) } else { ink_rows(&img.words[c * rows..(c + 1) * rows]) },
        )
        .collect();
    // Per parity of the sub-iteration, the rows of each strip that lost pixels the last time
    // (at first: everything, so that the first sub-iteration of each parity evaluates all).
    let mut deleted: [Vec<Rows>; 2] = [spans.clone(), spans.clone()];
    // The rows to evaluate in each strip in this sub-iteration.
    let mut todo: Vec<Rows> = vec![(0, 0); cols];
    let mut step = 0usize;
    // Consecutive sub-iterations without a deletion; two end the thinning.
    let mut idle = 0;
    while idle < 2 {
        for c in 1..cols - 1 {
            let mut r = (0, 0);
            for d in &deleted {
                r = union(r, union(d[c - 1], union(d[c], d[c + 1])));
            }
            let (lo, hi) = spans[c];
            // One row wider on each side, within the strip's ink.
            todo[c] = if r.0 < r.1 { (r.0.saturating_sub(1).max(lo), (r.1 + 1).min(hi)) } else { (0, 0) };
        }
        let mut any = false;
        // The frame strips are never evaluated: `c - 1` and `c + 1` below are strips.
        for c in 1..cols - 1 {
            let (lo, hi) = todo[c];
            deleted[step][c] = (0, 0);
            if lo >= hi {
                continue;
            }
            let wd = &img.words;
            let strips = (
                &wd[(c - 1) * rows..c * rows],
                &wd[c * rows..(c + 1) * rows],
                &wd[(c + 1) * rows..(c + 2) * rows],
            );
            let d = &mut del[c * rows + lo..c * rows + hi];
            if sweep_strip(avx2, step, strips, (lo, hi), d) != 0 {
                let (a, b) = ink_rows(d);
                deleted[step][c] = (lo + a, lo + b);
                any = true;
            }
        }
        if !any {
            idle += 1;
        } else {
            idle = 0;
            for c in 1..cols - 1 {
                let (lo, hi) = deleted[step][c];
                if lo >= hi {
                    continue;
                }
                let base = c * rows;
                for (v, &d) in img.words[base + lo..base + hi].iter_mut().zip(&del[base + lo..base + hi]) {
                    *v &= !d;
                }
                let (slo, shi) = spans[c];
                let (a, b) = ink_rows(&img.words[base + slo..base + shi]);
                spans[c] = if a < b { (slo + a, slo + b) } else { (0, 0) };
            }
        }
        step ^= 1;
    }
}

/// Staircase corners: a pixel whose only two neighbours are perpendicular 4-neighbours
/// (N+E, E+S, S+W, W+N) is redundant for 8-connectivity. One raster scan, each removal seen by
/// the pixels after it.
///
/// The corners of a word are found bitwise ([`staircase_corners`]); the first is removed and the
/// word's corners found again (the removal can change its east neighbour's code), so the result
/// is that of testing the pixels one by one in raster order.
fn remove_staircase_corners(img: &mut Packed) {
    let rows = img.rows;
    for y in 1..rows - 1 {
        for k in (1..img.cols - 1).map(|c| c * rows + y) {
            if img.words[k] == 0 {
                continue;
            }
            // Bits of this word still to be tested (the pixels after the last one removed).
            let mut todo = !0u64;
            loop {
                let wd = &img.words;
                let up = [wd[k - rows - 1], wd[k - 1], wd[k + rows - 1]];
                let mid = [wd[k - rows], wd[k], wd[k + rows]];
                let down = [wd[k - rows + 1], wd[k + 1], wd[k + rows + 1]];
                let corners = staircase_corners(up, mid, down) & todo;
                if corners == 0 {
                    break;
                }
                let j = corners.trailing_zeros();
                img.words[k] &= !(1u64 << j);
                todo = (!0u64).checked_shl(j + 1).unwrap_or(0);
            }
        }
    }
}

/// Bit j set where pixel j of `mid[1]` is ink and its neighbour code is exactly N+E, E+S, S+W
/// or W+N (two perpendicular 4-neighbours, no diagonal one), bitwise over the word.
#[inline(always)]
fn staircase_corners(up: [u64; 3], mid: [u64; 3], down: [u64; 3]) -> u64 {
    let p = planes(up, mid, down);
    let (n, e, s, w) = (p[0], p[2], p[4], p[6]);
    let diagonal = p[1] | p[3] | p[5] | p[7];
    let pairs = (n & e & !s & !w) | (e & s & !n & !w) | (s & w & !n & !e) | (w & n & !s & !e);
    mid[1] & !diagonal & pairs
}
