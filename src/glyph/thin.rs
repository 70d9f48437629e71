//! Zhang-Suen thinning (1984) with Lü and Wang's correction (1986: a pixel needs B ≥ 3 ink
//! neighbours, not 2, to be deleted) to a one-pixel, 8-connected skeleton, followed by removal
//! of the redundant corner pixels of 4-connected staircases, so every line pixel has two
//! neighbours. With B ≥ 2 a stroke at 45° is peeled to a two-pixel diagonal that one iteration
//! then deletes whole, and every line end is eroded by about a stroke width; B ≥ 3 keeps both
//! (an exact 45° stroke may stay two pixels thick in places).
//!
//! The image is bit-packed (64 pixels per word) and each sub-iteration evaluates the deletion
//! rule on 64 pixels at once with bitwise logic (the rule is [`LUT`], checked bit for bit by a
//! test). Only words near a deletion of one of the last two sub-iterations are evaluated again: a
//! pixel whose neighbourhood has not changed since it was checked under both sub-iterations
//! cannot be deleted until a neighbour is.
//!
//! Neighbour code: bit 0 = N (above), then clockwise: NE, E, SE, S, SW, W, NW (bit 7) — the
//! paper's P1..P8.

use super::Bitmap;
use super::packed::Packed;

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

/// Thins `b` (values 0 or 1) to a one-pixel-wide 8-connected skeleton (same size).
pub fn thin(b: &Bitmap) -> Bitmap {
    let mut img = Packed::from_bitmap(b);
    let (stride, rows) = (img.stride, img.rows);
    // Words of the padded image: guard word at both ends of every row, guard row above and below.
    let n = img.words.len();
    // Per word, the sub-iteration of the last deletion in or next to it, plus two (`stamp`: 1 =
    // none yet, so every word is evaluated in the first two sub-iterations). A word is
    // evaluated in sub-iteration s only if its stamp is at least s.
    let mut stamp = vec![1u32; n];
    let mut del = vec![0u64; n];
    let mut changed: Vec<usize> = Vec::new();
    let mut step_no: u32 = 0;
    // Consecutive sub-iterations without a deletion; two end the thinning.
    let mut idle = 0;
    while idle < 2 {
        let step = (step_no & 1) as usize;
        changed.clear();
        for y in 1..rows - 1 {
            let row = y * stride;
            let st = &stamp[row..row + stride];
            let wd = &img.words;
            let (up, mid, down) =
                (&wd[row - stride..row], &wd[row..row + stride], &wd[row + stride..row + 2 * stride]);
            for x in 1..stride - 1 {
                if st[x] < step_no || mid[x] == 0 {
                    continue;
                }
                let d = deletable(
                    [up[x - 1], up[x], up[x + 1]],
                    [mid[x - 1], mid[x], mid[x + 1]],
                    [down[x - 1], down[x], down[x + 1]],
                    step,
                );
                if d != 0 {
                    del[row + x] = d;
                    changed.push(row + x);
                }
            }
        }
        idle = if changed.is_empty() { idle + 1 } else { 0 };
        let mark = step_no + 2;
        for &k in &changed {
            let d = del[k];
            img.words[k] &= !d;
            // A word sees its left and right words only through their edge bits.
            let (left, right) = (d & 1 != 0, d >> 63 != 0);
            for r in [k - stride, k, k + stride] {
                stamp[r] = mark;
                if left {
                    stamp[r - 1] = mark;
                }
                if right {
                    stamp[r + 1] = mark;
                }
            }
        }
        step_no += 1;
    }
    remove_staircase_corners(&mut img);
    img.to_bitmap()
}

/// Staircase corners: a pixel whose only two neighbours are perpendicular 4-neighbours
/// (N+E, E+S, S+W, W+N) is redundant for 8-connectivity. One raster scan, each removal seen by
/// the pixels after it.
fn remove_staircase_corners(img: &mut Packed) {
    let stride = img.stride;
    for y in 1..img.rows - 1 {
        for k in y * stride + 1..(y + 1) * stride - 1 {
            let mut bits = img.words[k];
            while bits != 0 {
                let j = bits.trailing_zeros();
                bits &= bits - 1;
                let wd = &img.words;
                let up = [wd[k - stride - 1], wd[k - stride], wd[k - stride + 1]];
                let mid = [wd[k - 1], wd[k], wd[k + 1]];
                let down = [wd[k + stride - 1], wd[k + stride], wd[k + stride + 1]];
                let p = planes(up, mid, down);
                let code = (0..8).fold(0u32, |c, i| c | (((p[i] >> j) & 1) as u32) << i);
                if code == 0b0000_0101 || code == 0b0001_0100 || code == 0b0101_0000 || code == 0b0100_0001 {
                    img.words[k] &= !(1u64 << j);
                }
            }
        }
    }
}
