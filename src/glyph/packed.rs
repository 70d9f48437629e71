//! A bit-packed binary image with a frame of background, for the bitwise thinning.

use super::Bitmap;
use super::runs::Runs;

/// A binary image, 64 pixels per word, stored column of words by column of words: pixel (x, y)
/// is bit `x % 64` of word `(1 + x / 64) · rows + y + 1`, so the words of one 64-pixel-wide strip
/// lie one row after the other (the thinning sweeps each strip top to bottom with contiguous
/// loads). Row 0, row `rows - 1`, the first and last strip (`cols` strips), and the bits past the
/// width are background (the frame).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packed {
    /// Width, px.
    pub width: usize,
    /// Height, px.
    pub height: usize,
    /// Strips of 64 columns, frame included.
    pub cols: usize,
    /// Rows, frame included (`height + 2`).
    pub rows: usize,
    /// `cols × rows` words, strip-major.
    pub words: Vec<u64>,
}

impl Packed {
    /// Packs `b` (any non-zero value is ink).
    pub fn from_bitmap(b: &Bitmap) -> Self {
        let mut p = Self::empty(b.width, b.height);
        let (w, rows) = (b.width, p.rows);
        for y in 0..b.height {
            let src = &b.data[y * w..(y + 1) * w];
            for (j, chunk) in src.chunks(64).enumerate() {
                p.words[(j + 1) * rows + y + 1] = pack64(chunk);
            }
        }
        p
    }

    /// A `width × height` image without ink, with its one-word frame of background.
    fn empty(width: usize, height: usize) -> Self {
        let (cols, rows) = (width.div_ceil(64) + 2, height + 2);
        Self { width, height, cols, rows, words: vec![0u64; cols * rows] }
    }

    /// Packs the image whose ink runs are `ink` (bit ranges set word by word).
    pub fn from_runs(ink: &Runs) -> Self {
        let mut p = Self::empty(ink.width, ink.height);
        let rows = p.rows;
        for y in 0..ink.height {
            for r in ink.row(y) {
                let (x0, x1) = (r[0] as usize, r[1] as usize);
                // Words x0 / 64 ..= (x1 - 1) / 64, each its part of the run.
                for j in x0 / 64..=(x1 - 1) / 64 {
                    let lo = x0.max(j * 64) - j * 64;
                    let hi = x1.min(j * 64 + 64) - j * 64;
                    // Bits lo..hi (hi - lo ≥ 1).
                    let bits = (!0u64 >> (64 - (hi - lo))) << lo;
                    p.words[(j + 1) * rows + y + 1] |= bits;
                }
            }
        }
        p
    }

    /// Indices (`y · width + x`) of the ink pixels in raster order (as [`Bitmap::ink_indices`]
    /// of [`Self::to_bitmap`], from the words: 64 pixels per test).
    pub fn ink_indices(&self) -> Vec<usize> {
        let mut out = Vec::new();
        for y in 0..self.height {
            for c in 1..self.cols - 1 {
                let mut bits = self.words[c * self.rows + y + 1];
                let base = y * self.width + (c - 1) * 64;
                while bits != 0 {
                    out.push(base + bits.trailing_zeros() as usize);
                    bits &= bits - 1;
                }
            }
        }
        out
    }

    /// Unpacks to a 0/1 bitmap (the tests' view; the thinning sets its skeleton's pixels one
    /// by one instead).
    #[cfg(test)]
    pub fn to_bitmap(&self) -> Bitmap {
        let (w, h) = (self.width, self.height);
        let mut out = Bitmap::new(w, h);
        for y in 0..h {
            let dst = &mut out.data[y * w..(y + 1) * w];
            for (j, chunk) in dst.chunks_mut(64).enumerate() {
                unpack64(self.words[(j + 1) * self.rows + y + 1], chunk);
            }
        }
        out
    }
}

/// Spreads the 8 low bits of `b` over 8 bytes, bit i → byte i (0 or 1).
#[cfg(test)]
const fn spread8(b: u8) -> u64 {
    let mut v = 0u64;
    let mut i = 0;
    while i < 8 {
        v |= (((b >> i) & 1) as u64) << (8 * i);
        i += 1;
    }
    v
}

#[cfg(test)]
const SPREAD: [u64; 256] = {
    let mut t = [0u64; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = spread8(i as u8);
        i += 1;
    }
    t
};

/// Eight pixels (bytes, little-endian in `v`) → the top bit of each byte set where the byte is
/// non-zero, the other bits clear.
pub(super) fn nonzero_byte_high_bits(v: u64) -> u64 {
    ((v & 0x7f7f_7f7f_7f7f_7f7f).wrapping_add(0x7f7f_7f7f_7f7f_7f7f) | v) & 0x8080_8080_8080_8080
}

/// Up to 64 pixels (bytes, non-zero = ink) to one word, pixel i → bit i (a whole 64 with four
/// SSE2 byte compares and masks on x86_64).
#[inline]
pub(super) fn pack64(px: &[u8]) -> u64 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    if let Ok(c) = <&[u8; 64]>::try_from(px) {
        // SAFETY: SSE2 is part of the x86_64 baseline: every x86_64 processor has it.
        return !unsafe { sse2::mask64(c, sse2::Compare::Zero) };
    }
    pack64_portable(px)
}

/// The pixels of up to 64 gray values at or below `t`, pixel i → bit i (a whole 64 with SSE2
/// on x86_64).
#[inline]
pub(super) fn at_or_below64(px: &[u8], t: u8) -> u64 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    if let Ok(c) = <&[u8; 64]>::try_from(px) {
        // SAFETY: SSE2 is part of the x86_64 baseline: every x86_64 processor has it.
        return unsafe { sse2::mask64(c, sse2::Compare::AtOrBelow(t)) };
    }
    px.iter().enumerate().fold(0u64, |w, (i, &g)| w | ((g <= t) as u64) << i)
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod sse2 {
    use std::arch::x86_64::{
        __m128i, _mm_cmpeq_epi8, _mm_min_epu8, _mm_movemask_epi8, _mm_set_epi64x, _mm_set1_epi8,
        _mm_setzero_si128,
    };

    /// Which bytes [`mask64`] sets the bit of.
    #[derive(Clone, Copy)]
    pub(super) enum Compare {
        /// Bytes equal to 0.
        Zero,
        /// Bytes at or below the value.
        AtOrBelow(u8),
    }

    /// Bit i set where byte i of `c` passes `cmp`, 16 bytes per compare and mask.
    #[target_feature(enable = "sse2")]
    pub(super) fn mask64(c: &[u8; 64], cmp: Compare) -> u64 {
        let mut w = 0u64;
        for (k, q) in c.as_chunks::<16>().0.iter().enumerate() {
            let (a, b) = q.split_at(8);
            let word = |h: &[u8]| i64::from_le_bytes(h.try_into().unwrap_or_default());
            let v: __m128i = _mm_set_epi64x(word(b), word(a));
            let hit = match cmp {
                Compare::Zero => _mm_cmpeq_epi8(v, _mm_setzero_si128()),
                Compare::AtOrBelow(t) => _mm_cmpeq_epi8(_mm_min_epu8(v, _mm_set1_epi8(t as i8)), v),
            };
            w |= (_mm_movemask_epi8(hit) as u16 as u64) << (16 * k);
        }
        w
    }
}

/// [`pack64`] without SIMD: eight pixels at a time as one word.
fn pack64_portable(px: &[u8]) -> u64 {
    let mut word = 0u64;
    let mut chunks = px.chunks_exact(8);
    let mut shift = 0;
    for c in &mut chunks {
        let mut a = [0u8; 8];
        a.copy_from_slice(c);
        let v = u64::from_le_bytes(a);
        // High bit of every non-zero byte, then gathered: byte i's bit → bit 56 + i.
        let hi = nonzero_byte_high_bits(v);
        let bits = ((hi >> 7).wrapping_mul(0x0102_0408_1020_4080)) >> 56;
        word |= bits << shift;
        shift += 8;
    }
    for (i, &p) in chunks.remainder().iter().enumerate() {
        word |= ((p != 0) as u64) << (shift + i);
    }
    word
}

/// One word to up to 64 pixels (0/1 bytes), bit i → pixel i.
#[cfg(test)]
fn unpack64(word: u64, px: &mut [u8]) {
    let mut chunks = px.chunks_exact_mut(8);
    let mut shift = 0;
    for c in &mut chunks {
        c.copy_from_slice(&SPREAD[((word >> shift) & 0xff) as usize].to_le_bytes());
        shift += 8;
    }
    for (i, p) in chunks.into_remainder().iter_mut().enumerate() {
        *p = ((word >> (shift + i)) & 1) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packing_matches_the_pixels() {
        let mut rng = fastrand::Rng::with_seed(0x64);
        for n in [0, 1, 7, 8, 9, 63, 64] {
            for _ in 0..200 {
                let px: Vec<u8> = (0..n).map(|_| if rng.bool() { 0 } else { rng.u8(..) }).collect();
                let t = rng.u8(..);
                let want = px.iter().enumerate().fold(0u64, |w, (i, &p)| w | ((p != 0) as u64) << i);
                assert_eq!(pack64(&px), want, "{px:?}");
                assert_eq!(pack64(&px), pack64_portable(&px), "{px:?}");
                let want = px.iter().enumerate().fold(0u64, |w, (i, &p)| w | ((p <= t) as u64) << i);
                assert_eq!(at_or_below64(&px, t), want, "{px:?} at or below {t}");
            }
        }
    }

    #[test]
    fn pack_unpack_round_trip() {
        let mut rng = fastrand::Rng::with_seed(7);
        for &(w, h) in &[(1, 1), (7, 3), (63, 2), (64, 5), (65, 4), (128, 3), (130, 9), (200, 1)] {
            let mut b = Bitmap::new(w, h);
            for v in b.data.iter_mut() {
                *v = rng.bool() as u8;
            }
            let p = Packed::from_bitmap(&b);
            assert_eq!(p.to_bitmap(), b, "{w}x{h}");
            assert_eq!(Packed::from_runs(&Runs::ink(&b)), p, "{w}x{h}");
            assert_eq!(p.ink_indices(), b.ink_indices(), "{w}x{h}");
            for y in 0..h {
                for x in 0..w {
                    let bit = (p.words[(1 + x / 64) * p.rows + y + 1] >> (x % 64)) & 1;
                    assert_eq!(bit as u8, b.data[y * w + x]);
                }
            }
            // Non-0/1 ink values pack as ink.
            let mut b2 = b.clone();
            for v in b2.data.iter_mut() {
                *v *= 1 + rng.u8(..254);
            }
            assert_eq!(Packed::from_bitmap(&b2).to_bitmap(), b);
        }
    }
}
