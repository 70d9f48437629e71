//! The crop-and-scale to work size and the rest of the preparation at work size.

use std::time::Instant;

use super::components::{find_ne, rfind_ne};
use super::distance::distance_of_runs;
use super::packed::pack64;
use super::runs::Runs;
use super::skew::{correction_deg, estimate_skew};
use super::smooth::{SmoothField, smooth_field};
use super::{Bitmap, Deskew, Glyph, GlyphError, PrepareTimes, Similarity, lap};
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
        Similarity { scale, tx: x0 as f64 - margin * scale, ty: y0 as f64 - margin * scale, angle_rad: 0.0 };
    (image_from_work, ww, wh)
}

/// From the ink runs of the mask at input resolution (`runs`, `ink` px): drop specks relative to
/// the total ink, find the ink box, crop it with the margin and scale its longer side to
/// `work_size_px`, clean, thin, measure. Adds the time of each step to `times` (`t`: the start
/// of the current step).
pub(super) fn crop_scale(
    runs: Runs,
    ink: usize,
    cfg: &ExtractionConfig,
    times: &mut PrepareTimes,
    t: &mut Instant,
) -> Result<Glyph, GlyphError> {
    let ink = ink as u32;
    // Specks at input resolution: tiny against the glyph (0.1 % of the ink), at least 3 px
    // (as `remove_specks`, keeping the runs for the ink box and the scaling).
    let min_area = (ink / 1000).max(3);
    let kept = runs.components_kept(true, |area, _| area >= min_area);
    let runs = if kept.iter().all(|&k| k) { runs } else { runs.filtered(|k| kept[k]) };
    let (w, h) = (runs.width, runs.height);
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
    for y in 0..h {
        let row = runs.row(y);
        if let (Some(first), Some(last)) = (row.first(), row.last()) {
            x0 = x0.min(first[0] as usize);
            x1 = x1.max(last[1] as usize);
            y0 = y0.min(y);
            y1 = y1.max(y + 1);
        }
    }
    if x0 == usize::MAX {
        return Err(GlyphError::NoInk);
    }
    times.input_specks_s += lap(t);
    let (image_from_work, ww, wh) = work_frame([x0, y0, x1, y1], cfg);
    // A glyph scaled up a lot is sampled with its outline smoothed (`smooth`).
    let smooth = smooth_field(&runs, [x0, y0, x1, y1], &image_from_work);
    let smoothed_scale = smooth.as_ref().map(|_| image_from_work.scale);
    let binary = match &smooth {
        Some(f) => f.sample(&image_from_work, ww, wh),
        None => scale_runs_to_work(&runs, &image_from_work, ww, wh),
    };
    times.scale_s += lap(t);
    // The mask (after the specks) only if the deskew resamples it.
    let f = deskew(
        [x0, y0, x1, y1],
        || runs.to_bitmap(),
        binary,
        image_from_work,
        smooth.as_ref(),
        cfg,
        times,
        t,
    );
    // From here on the ink runs, found once, serve every step: the specks and pinholes, the
    // distance transform and the packing for the thinning.
    let found = Runs::ink(&f.binary);
    let found_runs = found.len();
    let ink = found.without_specks(cfg.speck_area_px).with_pinholes_filled(cfg.pinhole_area_px);
    if ink.is_empty() {
        return Err(GlyphError::NoInk);
    }
    // Removing a speck drops its runs and filling a pinhole joins the two runs beside each of its
    // rows, so the same number of runs means nothing changed (the usual case): the work image
    // (0/1) is then already the runs' bitmap.
    let binary = if ink.len() == found_runs { f.binary } else { ink.to_bitmap() };
    times.clean_s += lap(t);
    let distance = distance_of_runs(&ink);
    times.distance_s += lap(t);
    let (skeleton, on) = super::thin::thin_runs_with_ink(&ink);
    // A thick pen's glyph is eroded to the usual width and thinned again (timed as thinning).
    let (binary, distance, skeleton, skeleton_ink, pen, skeleton_median_radius_px) =
        super::pen::normalise_at(binary, distance, skeleton, on, cfg.work_size_px as f64);
    times.thin_s += lap(t);
    Ok(Glyph {
        image_width: w as u32,
        image_height: h as u32,
        ink_bbox_px: [x0 as u32, y0 as u32, x1 as u32, y1 as u32],
        binary,
        skeleton,
        skeleton_ink,
        distance,
        image_from_work: f.image_from_work,
        upright_from_work: f.upright_from_work,
        image_from_upright: f.image_from_upright,
        deskew: f.deskew,
        pen,
        smoothed_scale,
        skeleton_median_radius_px,
    })
}

/// The work image and its frames after the deskew.
pub(super) struct Framed {
    /// Binary glyph at work size.
    pub binary: Bitmap,
    /// Work px to input px.
    pub image_from_work: Similarity,
    /// Work px to the upright frame.
    pub upright_from_work: Similarity,
    /// The upright frame to input px.
    pub image_from_upright: Similarity,
    /// The estimate and the correction.
    pub deskew: Deskew,
}

/// Estimates the skew of the upright crop `binary` (work frame `image_from_work`) and, when
/// [`correction_deg`] says so (and `extraction.deskew` is on), resamples the ink mask in a work
/// frame turned by the correction, so that the work image shows the glyph upright (from the
/// smoothed field `smooth` when the crop was sampled from it). Adds the time of each step to
/// `times`.
#[allow(clippy::too_many_arguments)]
pub(super) fn deskew(
    ink_box: [usize; 4],
    mask: impl FnOnce() -> Bitmap,
    binary: Bitmap,
    image_from_work: Similarity,
    smooth: Option<&SmoothField>,
    cfg: &ExtractionConfig,
    times: &mut PrepareTimes,
    t: &mut Instant,
) -> Framed {
    let mut deskew = Deskew { skew: estimate_skew(&binary), corrected_deg: 0.0 };
    times.skew_s += lap(t);
    let turn = if cfg.deskew { correction_deg(deskew.skew.rotation_deg) } else { 0.0 };
    if turn == 0.0 {
        return Framed {
            binary,
            image_from_work,
            upright_from_work: image_from_work,
            image_from_upright: Similarity::IDENTITY,
            deskew,
        };
    }
    let mask = mask();
    let ((upright_from_work, image_from_upright), rw, rh) = rotated_work_frame(&mask, ink_box, turn, cfg);
    let image_from_work = image_from_upright.after(&upright_from_work);
    let binary = match smooth {
        Some(f) => f.sample(&image_from_work, rw, rh),
        None => sample_rotated(&mask, ink_box, &image_from_work, rw, rh),
    };
    deskew.corrected_deg = turn;
    times.scale_s += lap(t);
    Framed { binary, image_from_work, upright_from_work, image_from_upright, deskew }
}

/// The work frame of a glyph turned by `rotation_deg` in the input image: the box of its ink in
/// the upright frame (the input turned back about the ink-box centre), scaled and margined as
/// [`work_frame`] does. Returns `(upright_from_work, image_from_upright)` and the work size, px.
pub(super) fn rotated_work_frame(
    mask: &Bitmap,
    ink_box: [usize; 4],
    rotation_deg: f64,
    cfg: &ExtractionConfig,
) -> ((Similarity, Similarity), usize, usize) {
    let [x0, y0, x1, y1] = ink_box;
    let c = [(x0 + x1) as f64 / 2.0, (y0 + y1) as f64 / 2.0];
    let image_from_upright = Similarity::rotation_about(c, rotation_deg.to_radians());
    let upright_from_image = image_from_upright.inverse();
    // The ink's extremes in the upright frame are at the corners of each row's ink span.
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    let w = mask.width;
    for y in y0..y1 {
        let row = &mask.data[y * w..(y + 1) * w];
        let first = find_ne(row, 0, 0);
        if first >= w {
            continue;
        }
        let last = rfind_ne(row, 0) + 1;
        for p in [[first, y], [last, y], [first, y + 1], [last, y + 1]] {
            let u = upright_from_image.apply([p[0] as f64, p[1] as f64]);
            b = [b[0].min(u[0]), b[1].min(u[1]), b[2].max(u[0]), b[3].max(u[1])];
        }
    }
    let (bw, bh) = ((b[2] - b[0]).max(1.0), (b[3] - b[1]).max(1.0));
    let work = cfg.work_size_px.max(8) as f64;
    let margin = cfg.crop_margin_px as f64;
    let scale = bw.max(bh) / work;
    let ww = (bw / scale).round() as usize + 2 * cfg.crop_margin_px as usize;
    let wh = (bh / scale).round() as usize + 2 * cfg.crop_margin_px as usize;
    let upright_from_work =
        Similarity { scale, tx: b[0] - margin * scale, ty: b[1] - margin * scale, angle_rad: 0.0 };
    ((upright_from_work, image_from_upright), ww, wh)
}

/// Samples the ink mask (input px) at every work pixel through a rotated `image_from_work`:
/// when upsampling (scale ≤ 1), the bilinear interpolation of the mask at the pixel centre,
/// thresholded at one half (as [`scale_runs_to_work`], here in 16.16 fixed point); when downsampling,
/// the majority of an n × n grid of nearest-pixel samples over the work pixel, n = ⌈scale⌉.
/// Only the work pixels whose source lies in the ink box (`ink_box`, input px) are computed.
pub(super) fn sample_rotated(
    mask: &Bitmap,
    ink_box: [usize; 4],
    image_from_work: &Similarity,
    ww: usize,
    wh: usize,
) -> Bitmap {
    let mut out = Bitmap::new(ww, wh);
    let (w, h) = (mask.width as i64, mask.height as i64);
    let at = |x: i64, y: i64| -> u64 {
        if x >= 0 && y >= 0 && x < w && y < h { mask.data[(y * w + x) as usize] as u64 } else { 0 }
    };
    let scale = image_from_work.scale;
    let (s, c) = image_from_work.angle_rad.sin_cos();
    // Image displacement of one work px along x.
    let ex = [scale * c, scale * s];
    // The work columns of row j whose source point (p0 + i·ex) lies within `lo..hi` on both axes.
    let span = |p0: [f64; 2], lo: [f64; 2], hi: [f64; 2]| -> (usize, usize) {
        let (mut a, mut b) = (0.0f64, ww as f64);
        for k in 0..2 {
            if ex[k].abs() < 1e-12 {
                if p0[k] < lo[k] || p0[k] > hi[k] {
                    return (0, 0);
                }
                continue;
            }
            let (t0, t1) = ((lo[k] - p0[k]) / ex[k], (hi[k] - p0[k]) / ex[k]);
            a = a.max(t0.min(t1));
            b = b.min(t0.max(t1));
        }
        let a = a.floor().max(0.0) as usize;
        let b = (b.ceil().max(0.0) as usize + 1).min(ww);
        (a.min(b), b)
    };
    // Sources within a pixel of the ink box can see ink.
    let lo = [ink_box[0] as f64 - 1.5, ink_box[1] as f64 - 1.5];
    let hi = [ink_box[2] as f64 + 1.5, ink_box[3] as f64 + 1.5];
    if scale <= 1.0 {
        // The ink box with two background pixels around: every source read below is inside.
        let (ox, oy) = (ink_box[0] as i64 - 2, ink_box[1] as i64 - 2);
        let (pw, ph) = (ink_box[2] - ink_box[0] + 4, ink_box[3] - ink_box[1] + 4);
        let mut pad = vec![0u8; pw * ph];
        for y in ink_box[1]..ink_box[3] {
            let src = &mask.data[y * mask.width + ink_box[0]..y * mask.width + ink_box[2]];
            let d = (y + 2 - ink_box[1]) * pw + 2;
            pad[d..d + src.len()].copy_from_slice(src);
        }
        const ONE: i64 = 1 << 16;
        let fix = |v: f64| (v * ONE as f64).round() as i64;
        let (dx, dy) = (fix(ex[0]), fix(ex[1]));
        for j in 0..wh {
            let p0 = image_from_work.apply([0.5, j as f64 + 0.5]);
            let (ia, ib) = span(p0, lo, hi);
            // Pixel-centre coordinates of the source in the padded box, fixed point.
            let mut sx = fix(p0[0] - 0.5 - ox as f64) + ia as i64 * dx;
            let mut sy = fix(p0[1] - 0.5 - oy as f64) + ia as i64 * dy;
            let row = &mut out.data[j * ww..(j + 1) * ww];
            for o in &mut row[ia..ib] {
                let (ix, iy) = ((sx >> 16) as usize, (sy >> 16) as usize);
                let (ax, ay) = ((sx & (ONE - 1)) as u64, (sy & (ONE - 1)) as u64);
                sx += dx;
                sy += dy;
                // Negative coordinates wrap to huge values and fail this test too.
                if ix >= pw - 1 || iy >= ph - 1 {
                    continue;
                }
                let k = iy * pw + ix;
                let (a, b) = (pad[k] as u64, pad[k + 1] as u64);
                let (c, d) = (pad[k + pw] as u64, pad[k + pw + 1] as u64);
                match a + b + c + d {
                    0 => continue,
                    4 => *o = 1,
                    _ => {
                        let one = ONE as u64;
                        let top = (one - ax) * a + ax * b;
                        let bottom = (one - ax) * c + ax * d;
                        *o = ((one - ay) * top + ay * bottom >= one * one / 2) as u8;
                    }
                }
            }
        }
        return out;
    }
    let n = scale.ceil() as usize;
    let step = 1.0 / n as f64;
    for j in 0..wh {
        let p0 = image_from_work.apply([0.5, j as f64 + 0.5]);
        let (ia, ib) = span(p0, [lo[0] - scale, lo[1] - scale], [hi[0] + scale, hi[1] + scale]);
        for i in ia..ib {
            let mut hits = 0usize;
            for v in 0..n {
                for u in 0..n {
                    let q = [i as f64 + (u as f64 + 0.5) * step, j as f64 + (v as f64 + 0.5) * step];
                    let p = image_from_work.apply(q);
                    hits += at(p[0].floor() as i64, p[1].floor() as i64) as usize;
                }
            }
            out.data[j * ww + i] = (2 * hits >= n * n) as u8;
        }
    }
    out
}

/// [`scale_runs_to_work`] finding the mask's ink runs itself (for the equivalence test).
#[cfg(test)]
pub(super) fn scale_to_work(mask: &Bitmap, image_from_work: &Similarity, ww: usize, wh: usize) -> Bitmap {
    scale_runs_to_work(&Runs::ink(mask), image_from_work, ww, wh)
}

/// Samples the ink mask (input px), given as its ink runs `runs`, at every work pixel:
/// `image_from_work` maps work px to input px; `ww × wh` work px. Downsampling (scale > 1): the
/// majority of the source box (on the mask, made from the runs). Upsampling: the bilinear interpolation of the mask, thresholded at one half —
/// computed in f64 only where the four source pixels differ (where they agree it is their
/// value), the source rows read as runs.
fn scale_runs_to_work(runs: &Runs, image_from_work: &Similarity, ww: usize, wh: usize) -> Bitmap {
    let (w, h) = (runs.width, runs.height);
    let scale = image_from_work.scale;
    let mut binary = Bitmap::new(ww, wh);
    if scale > 1.0 {
        let mask = runs.to_bitmap();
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
    // Upsampling. Source row index 0 stands for every row outside the mask (background);
    // source row r + 1 is mask row r.
    let inside = |v: i32, n: usize| if v >= 0 && (v as usize) < n { v as usize + 1 } else { 0 };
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
        let ax = sx - f;
        let bit = |c: u8, k: u8| ((c >> k) & 1) as f64;
        across.push([0u8, 1, 2, 3].map(|c| (1.0 - ax) * bit(c, 0) + ax * bit(c, 1)));
    }
    // `first_ge[c + 1]`: the first work column whose floor source column is at least c
    // (`ww` if none), for c in -1 ..= w + 1: the work columns whose floor column is in a..b
    // are `first_ge[a + 1]..first_ge[b + 1]`.
    let mut first_ge = Vec::with_capacity(w + 3);
    let mut i = 0;
    for c in -1..=(w as i32 + 1) {
        while i < ww && ixs[i] < c {
            i += 1;
        }
        first_ge.push(i);
    }
    let cols = |a: i32, b: i32| first_ge[(a + 1) as usize]..first_ge[(b + 1) as usize];
    // `pair_row(r, out)`: for padded source row r, at every work column, the two source pixels
    // (floor column and next) as bits 0 and 1, from the row's ink runs: bit 0 where the floor
    // column is in a run x0..x1, bit 1 where it is in x0 - 1..x1 - 1. The column before a run
    // is background (runs are apart), so along a run the floor column x0 - 1 gives 2 (only the
    // next pixel ink), x0..x1 - 1 give 3 and x1 - 1 gives 1: three fills per run.
    let pair_row = |r: usize, out: &mut [u8]| {
        out.fill(0);
        if r == 0 {
            return; // outside: background
        }
        for run in runs.row(r - 1) {
            let (x0, x1) = (run[0] as i32, run[1] as i32);
            out[cols(x0 - 1, x0)].fill(2);
            out[cols(x0, x1 - 1)].fill(3);
            out[cols(x1 - 1, x1)].fill(1);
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
    // The work columns `cols(x0 - 1, x1)` whose pair of source pixels can hold ink of padded
    // source row r (the column left of its first run to its last run's end); None: no ink.
    let ink_cols = |r: usize| -> Option<(i32, i32)> {
        let rs = if r == 0 { &[][..] } else { runs.row(r - 1) };
        Some((rs.first()?[0] as i32 - 1, rs.last()?[1] as i32))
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
        // Only the work columns whose pair of source pixels can hold ink in either row (from
        // the column left of the first run to the last run's end): elsewhere all four are
        // background and the pixel stays 0.
        let c = match (ink_cols(ra), ink_cols(rb)) {
            (Some(a), Some(b)) => (a.0.min(b.0), a.1.max(b.1)),
            (Some(c), None) | (None, Some(c)) => c,
            (None, None) => continue,
        };
        let out = &mut binary.data[j * ww..(j + 1) * ww];
        upsample_row(cols(c.0, c.1), out, pa, pb, ay, &across, &mut mixed);
    }
    binary
}

/// One work row of the upsampling, over the work columns `cols` only: `pa`, `pb` the two-pixel
/// codes of the source rows above and below (bits f0, f1), `ay` the vertical weight of the
/// lower row, `across` the horizontal interpolation of each code; `mixed`: scratch.
fn upsample_row(
    cols: std::ops::Range<usize>,
    out: &mut [u8],
    pa: &[u8],
    pb: &[u8],
    ay: f64,
    across: &[[f64; 4]],
    mixed: &mut [u8],
) {
    let (lo, out, mixed) = (cols.start, &mut out[cols.clone()], &mut mixed[cols.clone()]);
    let (pa, pb) = (&pa[cols.clone()], &pb[cols]);
    for (((o, m), &a), &b) in out.iter_mut().zip(mixed.iter_mut()).zip(pa).zip(pb) {
        let q = a | b << 2;
        // 0 (all background) and 15 (all ink) are the value itself; (q + 1) & 14 is zero
        // exactly for those two.
        *o = (q == 15) as u8;
        *m = (q + 1) & 14;
    }
    // The mixed pixels, 64 at a time as the set bits of a word (no branch per pixel).
    for (c, chunk) in mixed.chunks(64).enumerate() {
        let mut bits = pack64(chunk);
        while bits != 0 {
            let i = c * 64 + bits.trailing_zeros() as usize;
            bits &= bits - 1;
            // The bilinear value, term for term as on f64 samples.
            let t = &across[lo + i];
            let b = (1.0 - ay) * t[pa[i] as usize] + ay * t[pb[i] as usize];
            out[i] = (b >= 0.5) as u8;
        }
    }
}

fn clamp_range(a: f64, b: f64, n: usize) -> (usize, usize) {
    let a = a.round().max(0.0) as usize;
    let b = (b.round().max(0.0) as usize).min(n);
    (a.min(n), b)
}
