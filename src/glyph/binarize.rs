//! Binarization: Otsu's global threshold and a local-mean (adaptive) threshold for uneven light.

use image::GrayImage;

use super::{Bitmap, GlyphError};

/// Otsu's threshold: ink is gray ≤ the returned level. `None` when the image has (almost) no
/// contrast (range below 24 gray levels), i.e. there is nothing to separate.
pub fn otsu_threshold(gray: &GrayImage) -> Option<u8> {
    otsu_with_histogram(gray).map(|(t, _)| t)
}

/// The error for an image [`otsu_threshold`] finds no contrast in: when most of its pixels are
/// darker than mid-gray (128) it is all ink (the share reported is of those pixels), otherwise
/// it has none.
pub(super) fn no_contrast_error(gray: &GrayImage) -> GlyphError {
    let px = gray.as_raw();
    let dark = px.iter().filter(|&&v| v < 128).count();
    if !px.is_empty() && 2 * dark > px.len() {
        GlyphError::AllInk { percent: 100.0 * dark as f64 / px.len() as f64 }
    } else {
        GlyphError::NoInk
    }
}

/// [`otsu_threshold`] and the gray-level histogram it was computed from.
pub(super) fn otsu_with_histogram(gray: &GrayImage) -> Option<(u8, [u64; 256])> {
    let hist = histogram(gray.as_raw());
    let lo = hist.iter().position(|&c| c > 0)?;
    let hi = 255 - hist.iter().rev().position(|&c| c > 0)?;
    if hi - lo < 24 {
        return None;
    }
    let total: u64 = hist.iter().sum();
    let sum_all: f64 = hist.iter().enumerate().map(|(i, &c)| i as f64 * c as f64).sum();
    let (mut w0, mut sum0) = (0.0f64, 0.0f64);
    let (mut best, mut best_t) = (-1.0f64, lo);
    for (t, &c) in hist.iter().enumerate().take(hi) {
        w0 += c as f64;
        sum0 += t as f64 * c as f64;
        let w1 = total as f64 - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let m0 = sum0 / w0;
        let m1 = (sum_all - sum0) / w1;
        let between = w0 * w1 * (m0 - m1) * (m0 - m1);
        if between > best {
            best = between;
            best_t = t;
        }
    }
    Some((best_t as u8, hist))
}

/// Gray-level histogram. Eight interleaved tables, so that runs of equal pixels (the paper) do
/// not wait on one counter; 32 or eight pixels at a time that are all white (255) or all black
/// (0), most of a clean scan, are counted at once. The tables count u32 in blocks of 2³¹ pixels (at
/// most 2²⁸ per counter, 2³¹ for the white and black counts) and are summed into u64.
fn histogram(px: &[u8]) -> [u64; 256] {
    let mut hist = [0u64; 256];
    // 2³¹ pixels per block: at most 2²⁸ per table and counter.
    for block in px.chunks(1 << 31) {
        let mut t = [[0u32; 256]; 8];
        let (mut white, mut black) = (0u32, 0u32);
        // Eight pixels (`c`, 8 bytes) counted into the tables or, all white or all black, at once.
        let mut eight = |c: &[u8], white: &mut u32, black: &mut u32| {
            let mut a = [0u8; 8];
            a.copy_from_slice(c);
            match u64::from_le_bytes(a) {
                u64::MAX => *white += 8,
                0 => *black += 8,
                _ => {
                    for (k, &g) in c.iter().enumerate() {
                        t[k][g as usize] += 1;
                    }
                }
            }
        };
        // 32 pixels at a time first: a block all white or all black (most of the background
        // and of a stroke's inside) is one test.
        let mut blocks = block.chunks_exact(32);
        for c in &mut blocks {
            let (a, b) = (word8(&c[..8]), word8(&c[8..16]));
            let (d, e) = (word8(&c[16..24]), word8(&c[24..]));
            if a & b & d & e == u64::MAX {
                white += 32;
            } else if a | b | d | e == 0 {
                black += 32;
            } else {
                for q in c.chunks_exact(8) {
                    eight(q, &mut white, &mut black);
                }
            }
        }
        let mut chunks = blocks.remainder().chunks_exact(8);
        for c in &mut chunks {
            eight(c, &mut white, &mut black);
        }
        for &g in chunks.remainder() {
            t[0][g as usize] += 1;
        }
        for (i, h) in hist.iter_mut().enumerate() {
            *h += t.iter().map(|tk| tk[i] as u64).sum::<u64>();
        }
        hist[255] += white as u64;
        hist[0] += black as u64;
    }
    hist
}

/// Eight bytes as one little-endian word.
#[inline(always)]
fn word8(c: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(c);
    u64::from_le_bytes(a)
}

/// Local-mean threshold: a pixel is ink when it is darker than the mean of the
/// `window × window` square around it by more than `offset` gray levels (summed-area table).
pub fn adaptive_mask(gray: &GrayImage, window: u32, offset: f64) -> Bitmap {
    let (w, h) = (gray.width() as usize, gray.height() as usize);
    let raw = gray.as_raw();
    let mut sat = vec![0u64; (w + 1) * (h + 1)];
    for y in 0..h {
        let mut row = 0u64;
        for x in 0..w {
            row += raw[y * w + x] as u64;
            sat[(y + 1) * (w + 1) + x + 1] = sat[y * (w + 1) + x + 1] + row;
        }
    }
    let r = (window / 2) as usize;
    let mut out = Bitmap::new(w, h);
    for y in 0..h {
        let (y0, y1) = (y.saturating_sub(r), (y + r + 1).min(h));
        for x in 0..w {
            let (x0, x1) = (x.saturating_sub(r), (x + r + 1).min(w));
            let s = sat[y1 * (w + 1) + x1] + sat[y0 * (w + 1) + x0]
                - sat[y0 * (w + 1) + x1]
                - sat[y1 * (w + 1) + x0];
            let n = ((y1 - y0) * (x1 - x0)) as f64;
            let mean = s as f64 / n;
            out.data[y * w + x] = ((raw[y * w + x] as f64) < mean - offset) as u8;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn histogram_counts_every_pixel() {
        let mut rng = fastrand::Rng::with_seed(3);
        for n in [0, 1, 3, 4, 5, 31, 33, 40, 1000, 5000] {
            // Runs of white and of black (counted eight at a time) between gray pixels.
            let px: Vec<u8> = (0..n)
                .map(|i| match (i / 37) % 3 {
                    0 => 255,
                    1 if rng.u8(..8) != 0 => 0,
                    _ => rng.u8(..),
                })
                .collect();
            let mut slow = [0u64; 256];
            for &g in &px {
                slow[g as usize] += 1;
            }
            assert_eq!(super::histogram(&px), slow);
        }
    }
}
