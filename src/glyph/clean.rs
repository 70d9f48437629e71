//! Connected components (specks, pinholes) and the crop-and-scale to work size.

use std::time::Instant;

use super::{Bitmap, Glyph, GlyphError, PrepareTimes, Similarity, distance_transform, lap, thin};
use crate::profile::ExtractionConfig;

/// Visits the connected components of pixels equal to `value` (8- or 4-connected) and sets every
/// pixel of each component for which `keep(area, touches_border)` is false to `replace`.
/// One padded copy, one flood fill per component; no per-pixel label image.
fn relabel(b: &mut Bitmap, value: u8, conn8: bool, replace: u8, keep: impl Fn(u32, bool) -> bool) {
    let (w, h) = (b.width, b.height);
    let pw = w + 2;
    // Padded copy; the frame holds 2 (neither ink nor background) and marks the border.
    let mut img = vec![2u8; pw * (h + 2)];
    for y in 0..h {
        img[(y + 1) * pw + 1..(y + 1) * pw + 1 + w].copy_from_slice(&b.data[y * w..(y + 1) * w]);
    }
    let o8: [isize; 8] = NEIGH8.map(|(dx, dy)| dy as isize * pw as isize + dx as isize);
    let o4: [isize; 4] = [-(pw as isize), 1, pw as isize, -1];
    let offs: &[isize] = if conn8 { &o8 } else { &o4 };
    let mut members: Vec<usize> = Vec::new();
    const DONE: u8 = 3;
    for y in 0..h {
        let row = (y + 1) * pw + 1;
        for x in 0..w {
            let start = row + x;
            if img[start] != value {
                continue;
            }
            img[start] = DONE;
            members.clear();
            members.push(start);
            let mut border = false;
            // `members` doubles as the work queue (breadth first).
            let mut k = 0;
            while k < members.len() {
                let i = members[k];
                k += 1;
                for &o in offs {
                    let j = (i as isize + o) as usize;
                    let v = img[j];
                    if v == value {
                        img[j] = DONE;
                        members.push(j);
                    } else if v == 2 {
                        border = true;
                    }
                }
            }
            if !keep(members.len() as u32, border) {
                for &i in &members {
                    let (px, py) = (i % pw - 1, i / pw - 1);
                    b.data[py * w + px] = replace;
                }
            }
        }
    }
}

const NEIGH8: [(i64, i64); 8] = [(0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1)];

/// Removes 8-connected ink blobs smaller than `min_area` px².
pub fn remove_specks(b: &mut Bitmap, min_area: u32) {
    relabel(b, 1, true, 0, |area, _| area >= min_area);
}

/// Fills 4-connected background holes smaller than `max_area` px² that do not touch the border.
pub fn fill_pinholes(b: &mut Bitmap, max_area: u32) {
    relabel(b, 0, false, 1, |area, border| border || area >= max_area);
}

/// From the ink mask at input resolution: drop specks relative to the total ink, find the ink box,
/// crop it with the margin and scale its longer side to `work_size_px`, clean, thin, measure.
/// Adds the time of each step to `times` (`t`: the start of the current step).
pub(super) fn crop_scale(
    mask: &Bitmap,
    cfg: &ExtractionConfig,
    times: &mut PrepareTimes,
    t: &mut Instant,
) -> Result<Glyph, GlyphError> {
    let mut mask = mask.clone();
    let ink = mask.count() as u32;
    // Specks at input resolution: tiny against the glyph (0.1 % of the ink), at least 3 px.
    remove_specks(&mut mask, (ink / 1000).max(3));
    let (w, h) = (mask.width, mask.height);
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
    for y in 0..h {
        let row = &mask.data[y * w..(y + 1) * w];
        if let Some(first) = row.iter().position(|&v| v != 0) {
            let last = w - 1 - row.iter().rev().position(|&v| v != 0).unwrap_or(0);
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
    } else {
        // Upsampling: bilinear of the mask, threshold one half. The source column (floor and
        // fraction) of every work column is computed once.
        // Mask padded by one background pixel: row 0 and column 0 of `pad` are background and
        // stand for every sample outside the mask.
        let pw = w + 2;
        let mut pad = vec![0.0f64; pw * (h + 2)];
        for y in 0..h {
            for (d, &v) in
                pad[(y + 1) * pw + 1..(y + 1) * pw + 1 + w].iter_mut().zip(&mask.data[y * w..(y + 1) * w])
            {
                *d = v as f64;
            }
        }
        let inside = |v: i32, n: usize| if v >= 0 && (v as usize) < n { v as usize + 1 } else { 0 };
        let cols: Vec<(usize, usize, f64)> = (0..ww)
            .map(|i| {
                let sx = image_from_work.tx + (i as f64 + 0.5) * scale - 0.5;
                let fx = sx.floor();
                let ix = fx as i32;
                (inside(ix, w), inside(ix + 1, w), sx - fx)
            })
            .collect();
        for j in 0..wh {
            let sy = image_from_work.ty + (j as f64 + 0.5) * scale - 0.5;
            let fy = sy.floor();
            let (iy, ay) = (fy as i32, sy - fy);
            let ra = &pad[inside(iy, h) * pw..][..pw];
            let rb = &pad[inside(iy + 1, h) * pw..][..pw];
            let out = &mut binary.data[j * ww..(j + 1) * ww];
            for (o, &(ca, cb, ax)) in out.iter_mut().zip(&cols) {
                let b = (1.0 - ay) * ((1.0 - ax) * ra[ca] + ax * ra[cb])
                    + ay * ((1.0 - ax) * rb[ca] + ax * rb[cb]);
                *o = (b >= 0.5) as u8;
            }
        }
    }
    times.scale_s += lap(t);
    remove_specks(&mut binary, cfg.speck_area_px);
    fill_pinholes(&mut binary, cfg.pinhole_area_px);
    if binary.count() == 0 {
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

fn clamp_range(a: f64, b: f64, n: usize) -> (usize, usize) {
    let a = a.round().max(0.0) as usize;
    let b = (b.round().max(0.0) as usize).min(n);
    (a.min(n), b)
}
