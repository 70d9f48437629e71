//! The crop-and-scale to work size and the rest of the preparation at work size.

use std::time::Instant;

use super::components::{find_ne, rfind_ne};
use super::{
    Bitmap, Glyph, GlyphError, PrepareTimes, Similarity, distance_transform, fill_pinholes, lap,
    remove_specks, thin,
};
use crate::profile::ExtractionConfig;

/// The work frame of the ink box `[x0, y0, x1, y1]` (input px, exclusive ends): its longer side
/// scaled to `work_size_px` with `crop_margin_px` around; returns `image_from_work` and the work
/// image's width and height, px.
pub(super) fn work_frame(ink_box: [usize; 4], cfg: &ExtractionConfig) -> (Similarity, usize, usize) {
    let [x0, y0, x1, y1] = ink_box;
    let side = (x1 - x0).max(y1 - y0) as f64;
    let work = cfg.work_size_px.max(8) as f64;
    let margin = cfg.crop_margin_px as f64;
    // image px per work px
    let scale = side / work;
    let ww = ((x1 - x0) as f64 / scale).round() as usize + 2 * cfg.crop_margin_px as usize;
    let wh = ((y1 - y0) as f64 / scale).round() as usize + 2 * cfg.crop_margin_px as usize;
    // work pixel centre (i + 0.5) ↦ image coordinate (x0 + (i + 0.5 - margin)·scale)
    let image_from_work =
        Similarity { scale, tx: x0 as f64 - margin * scale, ty: y0 as f64 - margin * scale };
    (image_from_work, ww, wh)
}

/// From the ink mask at input resolution: drop specks relative to the total ink, find the ink box,
/// crop it with the margin and scale its longer side to `work_size_px`, clean, thin, measure.
/// Adds the time of each step to `times` (`t`: the start of the current step).
pub(super) fn crop_scale(
    mut mask: Bitmap,
    ink: usize,
    cfg: &ExtractionConfig,
    times: &mut PrepareTimes,
    t: &mut Instant,
) -> Result<Glyph, GlyphError> {
    let ink = ink as u32;
    // Specks at input resolution: tiny against the glyph (0.1 % of the ink), at least 3 px.
    remove_specks(&mut mask, (ink / 1000).max(3));
    let (w, h) = (mask.width, mask.height);
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
    for y in 0..h {
        let row = &mask.data[y * w..(y + 1) * w];
        let first = find_ne(row, 0, 0);
        if first < w {
            let last = rfind_ne(row, 0);
            x0 = x0.min(first);
            x1 = x1.max(last + 1);
            y0 = y0.min(y);
            y1 = y1.max(y + 1);
        }
    }
    if x0 == usize::MAX {
        return Err(GlyphError::NoInk);
    }
    times.input_specks_s += lap(t);
    let (image_from_work, ww, wh) = work_frame([x0, y0, x1, y1], cfg);
    let mut binary = scale_to_work(&mask, &image_from_work, ww, wh);
    times.scale_s += lap(t);
    remove_specks(&mut binary, cfg.speck_area_px);
    fill_pinholes(&mut binary, cfg.pinhole_area_px);
    // Any ink left (the first ink pixel, not a count).
    if find_ne(&binary.data, 0, 0) == binary.data.len() {
        return Err(GlyphError::NoInk);
    }
    times.clean_s += lap(t);
    let distance = distance_transform(&binary);
    times.distance_s += lap(t);
    let skeleton = thin(&binary);
    times.thin_s += lap(t);
    Ok(Glyph {
        image_width: w as u32,
        image_height: h as u32,
        ink_bbox_px: [x0 as u32, y0 as u32, x1 as u32, y1 as u32],
        binary,
        skeleton,
        distance,
        image_from_work,
    })
}

/// Samples the ink mask (input px) at every work pixel: `image_from_work` maps work px to input
/// px; `ww × wh` work px. Downsampling (scale > 1): the majority of the source box. Upsampling:
/// the bilinear interpolation of the mask, thresholded at one half — computed in f64 only where
/// the four source pixels differ (where they agree it is their value).
pub(super) fn scale_to_work(mask: &Bitmap, image_from_work: &Similarity, ww: usize, wh: usize) -> Bitmap {
    let (w, h) = (mask.width, mask.height);
    let scale = image_from_work.scale;
    let mut binary = Bitmap::new(ww, wh);
    if scale > 1.0 {
        // Downsampling: area average over the source box.
        for j in 0..wh {
            let sy0 = image_from_work.ty + j as f64 * scale;
            let (ya, yb) = clamp_range(sy0, sy0 + scale, h);
            for i in 0..ww {
                let sx0 = image_from_work.tx + i as f64 * scale;
                let (xa, xb) = clamp_range(sx0, sx0 + scale, w);
                if ya >= yb || xa >= xb {
                    continue;
                }
                let mut s = 0u32;
                for y in ya..yb {
                    s += mask.data[y * w + xa..y * w + xb].iter().map(|&v| v as u32).sum::<u32>();
                }
                let n = ((yb - ya) * (xb - xa)) as u32;
                binary.data[j * ww + i] = (2 * s >= n) as u8;
            }
        }
        return binary;
    }
    // Upsampling. Source index 0 stands for every sample outside the mask (background); source
    // row r + 1 and column c + 1 are mask row r, column c.
    let pw = w + 2;
    let inside = |v: i32, n: usize| if v >= 0 && (v as usize) < n { v as usize + 1 } else { 0 };
    // The source columns (floor and next) and fraction of every work column, computed once.
    let mut ca = Vec::with_capacity(ww);
    let mut cb = Vec::with_capacity(ww);
    // `across[i][c]`: the horizontal interpolation `(1 - ax)·f0 + ax·f1` of the two-pixel code
    // c (bits f0, f1) at work column i, the same expression as on the f64 samples.
    let mut across = Vec::with_capacity(ww);
    // The floor source column of every work column (non-decreasing).
    let mut ixs = Vec::with_capacity(ww);
    for i in 0..ww {
        let sx = image_from_work.tx + (i as f64 + 0.5) * scale - 0.5;
        let f = sx.floor();
        let ix = f as i32;
        ixs.push(ix);
        ca.push(inside(ix, w));
        cb.push(inside(ix + 1, w));
        let ax = sx - f;
        let bit = |c: u8, k: u8| ((c >> k) & 1) as f64;
        across.push([0u8, 1, 2, 3].map(|c| (1.0 - ax) * bit(c, 0) + ax * bit(c, 1)));
    }
    // `pair_row(r, out)`: for padded source row r, at every work column, the two source pixels
    // as bits 0 and 1.
    // One source row padded with background at both ends.
    let mut src = vec![0u8; pw];
    let mut pair_row = |r: usize, out: &mut [u8]| {
        out.fill(0);
        if r == 0 {
            return; // outside: background
        }
        let row = &mask.data[(r - 1) * w..r * w];
        let first = find_ne(row, 0, 0);
        if first >= w {
            return; // no ink: background
        }
        let last = rfind_ne(row, 0);
        // Only work columns whose floor column is in first - 1 ..= last see ink; they read
        // the source columns first - 1 ..= last + 1 (clamped), copied here.
        let (xa, xb) = (first.saturating_sub(1), (last + 2).min(w));
        for (d, &v) in src[xa + 1..=xb].iter_mut().zip(&row[xa..xb]) {
            *d = (v != 0) as u8;
        }
        let lo = ixs.partition_point(|&ix| ix < first as i32 - 1);
        let hi = ixs.partition_point(|&ix| ix <= last as i32);
        for ((p, &a), &b) in out[lo..hi].iter_mut().zip(&ca[lo..hi]).zip(&cb[lo..hi]) {
            *p = src[a] | src[b] << 1;
        }
    };
    // The last two pair rows computed (consecutive work rows mostly read the same two), and
    // which source row each holds.
    let mut slots = [vec![0u8; ww], vec![0u8; ww]];
    let mut held = [usize::MAX; 2];
    // The slot holding row r, computing it (into the slot not holding `keep`) if needed.
    let mut slot_for = |r: usize, keep: usize, slots: &mut [Vec<u8>; 2]| {
        if let Some(s) = held.iter().position(|&h| h == r) {
            return s;
        }
        let s = if held[0] == keep { 1 } else { 0 };
        pair_row(r, &mut slots[s]);
        held[s] = r;
        s
    };
    // Per work row: the four source pixels as a 4-bit code, and where they are mixed.
    let mut mixed = vec![0u8; ww];
    for j in 0..wh {
        let sy = image_from_work.ty + (j as f64 + 0.5) * scale - 0.5;
        let fy = sy.floor();
        let (iy, ay) = (fy as i32, sy - fy);
        let (ra, rb) = (inside(iy, h), inside(iy + 1, h));
        let sa = slot_for(ra, rb, &mut slots);
        let sb = slot_for(rb, ra, &mut slots);
        let (pa, pb) = (&slots[sa][..], &slots[sb][..]);
        let out = &mut binary.data[j * ww..(j + 1) * ww];
        for (((o, m), &a), &b) in out.iter_mut().zip(mixed.iter_mut()).zip(pa).zip(pb) {
            let q = a | b << 2;
            // 0 (all background) and 15 (all ink) are the value itself; (q + 1) & 14 is zero
            // exactly for those two.
            *o = (q == 15) as u8;
            *m = (q + 1) & 14;
        }
        let mut i = 0;
        loop {
            i = find_ne(&mixed, i, 0);
            if i >= ww {
                break;
            }
            // The bilinear value, term for term as on f64 samples.
            let t = &across[i];
            let b = (1.0 - ay) * t[pa[i] as usize] + ay * t[pb[i] as usize];
            out[i] = (b >= 0.5) as u8;
            i += 1;
        }
    }
    binary
}

fn clamp_range(a: f64, b: f64, n: usize) -> (usize, usize) {
    let a = a.round().max(0.0) as usize;
    let b = (b.round().max(0.0) as usize).min(n);
    (a.min(n), b)
}
