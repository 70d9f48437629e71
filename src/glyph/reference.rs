//! The straightforward implementations the fast ones replaced, kept as test-only references:
//! every fast step must give byte-identical results (see `equivalence_tests.rs`).

/// Zhang-Suen thinning driven by a frontier of candidate pixels and a 256-entry lookup table.
pub mod thin {
    use crate::glyph::Bitmap;
    use crate::glyph::thin::{LUT, NEIGHBOURS};

    /// Thins `b` to a one-pixel-wide 8-connected skeleton (same size).
    pub fn thin(b: &Bitmap) -> Bitmap {
        let (w, h) = (b.width, b.height);
        let pw = w + 2;
        let mut img = vec![0u8; pw * (h + 2)];
        for y in 0..h {
            img[(y + 1) * pw + 1..(y + 1) * pw + 1 + w].copy_from_slice(&b.data[y * w..(y + 1) * w]);
        }
        let offs: [isize; 8] = NEIGHBOURS.map(|(dx, dy)| dy as isize * pw as isize + dx as isize);
        // The 3×3 neighbourhood as three row slices (three bounds checks instead of eight).
        let code = |img: &[u8], i: usize| -> usize {
            let a = &img[i - pw - 1..i - pw + 2];
            let m = &img[i - 1..i + 2];
            let c = &img[i + pw - 1..i + pw + 2];
            (a[1] as usize)
                | (a[2] as usize) << 1
                | (m[2] as usize) << 2
                | (c[2] as usize) << 3
                | (c[1] as usize) << 4
                | (c[0] as usize) << 5
                | (m[0] as usize) << 6
                | (a[0] as usize) << 7
        };
        // `queued[i]` is set while `i` is in `next` (cleared once `next` is complete).
        let mut queued = vec![false; img.len()];
        // How many consecutive sub-iterations checked a pixel since its neighbourhood last changed.
        let mut checked = vec![0u8; img.len()];
        let mut cand: Vec<usize> = Vec::new();
        for y in 1..=h {
            for x in 1..=w {
                let i = y * pw + x;
                if img[i] != 0 && code(&img, i) != 255 {
                    cand.push(i);
                }
            }
        }
        let mut del = Vec::new();
        let mut next = Vec::new();
        let mut idle = 0;
        let mut step = 0;
        while idle < 2 && !cand.is_empty() {
            del.clear();
            for &i in &cand {
                if LUT[step][code(&img, i)] {
                    del.push(i);
                }
            }
            for &i in &del {
                img[i] = 0;
            }
            idle = if del.is_empty() { idle + 1 } else { 0 };
            // A survivor that has now been checked under both sub-iterations without a change of
            // its neighbourhood can never be deleted until a neighbour is: it leaves the frontier.
            for &i in &cand {
                if img[i] != 0 {
                    checked[i] = checked[i].saturating_add(1);
                }
            }
            for &i in &del {
                for o in offs {
                    checked[(i as isize + o) as usize] = 0;
                }
            }
            next.clear();
            // The unsettled survivors and the ink neighbours of the deleted pixels (`del` is a subset
            // of `cand`, so one pass over `cand` sees both).
            for &i in &cand {
                if img[i] != 0 {
                    if checked[i] < 2 && !queued[i] {
                        queued[i] = true;
                        next.push(i);
                    }
                } else {
                    for o in offs {
                        let j = (i as isize + o) as usize;
                        if img[j] != 0 && !queued[j] {
                            queued[j] = true;
                            next.push(j);
                        }
                    }
                }
            }
            for &i in &next {
                queued[i] = false;
            }
            std::mem::swap(&mut cand, &mut next);
            step ^= 1;
        }
        // Staircase corners: a pixel whose only two neighbours are perpendicular 4-neighbours
        // (N+E, E+S, S+W, W+N) is redundant for 8-connectivity.
        for y in 1..=h {
            for x in 1..=w {
                let i = y * pw + x;
                if img[i] == 0 {
                    continue;
                }
                let c = code(&img, i);
                if c == 0b0000_0101 || c == 0b0001_0100 || c == 0b0101_0000 || c == 0b0100_0001 {
                    img[i] = 0;
                }
            }
        }
        let mut out = Bitmap::new(w, h);
        for y in 0..h {
            out.data[y * w..(y + 1) * w].copy_from_slice(&img[(y + 1) * pw + 1..(y + 1) * pw + 1 + w]);
        }
        out
    }
}

/// Zhang-Suen by the book: every sub-iteration scans the whole image; then the staircase pass.
pub fn thin_full_scan(b: &crate::glyph::Bitmap) -> crate::glyph::Bitmap {
    use crate::glyph::thin::{LUT, NEIGHBOURS};
    let mut img = b.clone();
    let (w, h) = (b.width as i32, b.height as i32);
    let code = |img: &crate::glyph::Bitmap, x: i32, y: i32| {
        NEIGHBOURS
            .iter()
            .enumerate()
            .fold(0usize, |c, (k, &(dx, dy))| c | (img.get(x + dx, y + dy) as usize) << k)
    };
    let (mut idle, mut step) = (0, 0);
    while idle < 2 {
        let mut del = Vec::new();
        for y in 0..h {
            for x in 0..w {
                if img.get(x, y) && LUT[step][code(&img, x, y)] {
                    del.push((x as usize, y as usize));
                }
            }
        }
        for &(x, y) in &del {
            img.set(x, y, false);
        }
        idle = if del.is_empty() { idle + 1 } else { 0 };
        step ^= 1;
    }
    for y in 0..h {
        for x in 0..w {
            if img.get(x, y) {
                let c = code(&img, x, y);
                if c == 0b0000_0101 || c == 0b0001_0100 || c == 0b0101_0000 || c == 0b0100_0001 {
                    img.set(x as usize, y as usize, false);
                }
            }
        }
    }
    img
}

/// Specks and pinholes by one flood fill per component.
pub mod components {
    use crate::glyph::Bitmap;

    /// Visits the connected components of pixels equal to `value` (8- or 4-connected) and sets every
    /// pixel of each component for which `keep(area, touches_border)` is false to `replace`.
    /// One padded copy, one flood fill per component; no per-pixel label image.
    pub fn relabel(b: &mut Bitmap, value: u8, conn8: bool, replace: u8, keep: impl Fn(u32, bool) -> bool) {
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
}

/// Crop and scale to work size.
pub mod scale {
    use crate::glyph::{Bitmap, Similarity};

    /// The crop and scale to work size: bilinear (upsampling) on f64 samples of the whole padded
    /// mask; downsampling (area average) is the production code's.
    pub fn scale_to_work(mask: &Bitmap, image_from_work: &Similarity, ww: usize, wh: usize) -> Bitmap {
        let (w, h) = (mask.width, mask.height);
        let scale = image_from_work.scale;
        let mut binary = Bitmap::new(ww, wh);
        if scale > 1.0 {
            // Downsampling was not changed by the fast version: the same code serves both.
            return crate::glyph::clean::scale_to_work(mask, image_from_work, ww, wh);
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
        binary
    }
}

/// Chamfer distance by two plain raster passes.
pub mod distance {
    use crate::glyph::Bitmap;

    /// Chamfer (3, 4) distance to the background, in px (≈ Euclidean within 8 %); 0 on background.
    /// Outside the image counts as background.
    pub fn distance_transform(b: &Bitmap) -> Vec<f32> {
        let (w, h) = (b.width, b.height);
        const INF: u32 = u32::MAX / 4;
        // Padded by one pixel of background on every side, so the passes need no bounds checks.
        let pw = w + 2;
        let mut d = vec![0u32; pw * (h + 2)];
        for y in 0..h {
            let (src, dst) = (&b.data[y * w..(y + 1) * w], &mut d[(y + 1) * pw + 1..(y + 1) * pw + 1 + w]);
            for (di, &bi) in dst.iter_mut().zip(src) {
                *di = if bi != 0 { INF } else { 0 };
            }
        }
        for y in 1..=h {
            for i in y * pw + 1..y * pw + 1 + w {
                if d[i] == 0 {
                    continue;
                }
                let m = (d[i - 1] + 3).min(d[i - pw] + 3).min(d[i - pw - 1] + 4).min(d[i - pw + 1] + 4);
                d[i] = d[i].min(m);
            }
        }
        for y in (1..=h).rev() {
            for i in (y * pw + 1..y * pw + 1 + w).rev() {
                if d[i] == 0 {
                    continue;
                }
                let m = (d[i + 1] + 3).min(d[i + pw] + 3).min(d[i + pw + 1] + 4).min(d[i + pw - 1] + 4);
                d[i] = d[i].min(m);
            }
        }
        // A pixel next to the background is at distance ~0.5 px from the edge; chamfer gives 3 (=1 px).
        let mut out = Vec::with_capacity(w * h);
        for y in 1..=h {
            out.extend(
                d[y * pw + 1..y * pw + 1 + w]
                    .iter()
                    .map(|&v| if v == 0 { 0.0 } else { v as f32 / 3.0 - 0.5 }),
            );
        }
        out
    }
}

/// The whole preparation as it was, from the reference steps (Otsu or fixed threshold only).
pub fn prepare(
    img: &image::DynamicImage,
    cfg: &crate::profile::ExtractionConfig,
) -> Result<crate::glyph::Glyph, crate::glyph::GlyphError> {
    use crate::glyph::{Bitmap, Glyph, GlyphError, otsu_threshold, to_gray};
    use crate::profile::ThresholdMode;
    let gray = to_gray(img);
    let t = match cfg.threshold {
        ThresholdMode::Fixed => cfg.fixed_threshold,
        _ => otsu_threshold(&gray).ok_or(GlyphError::NoInk)?,
    };
    let (w, h) = (gray.width() as usize, gray.height() as usize);
    let mut mask =
        Bitmap { width: w, height: h, data: gray.as_raw().iter().map(|&g| (g <= t) as u8).collect() };
    let ink = mask.count() as u32;
    if ink == 0 {
        return Err(GlyphError::NoInk);
    }
    components::remove_specks(&mut mask, (ink / 1000).max(3));
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            if mask.data[y * w + x] != 0 {
                x0 = x0.min(x);
                x1 = x1.max(x + 1);
                y0 = y0.min(y);
                y1 = y1.max(y + 1);
            }
        }
    }
    if x0 == usize::MAX {
        return Err(GlyphError::NoInk);
    }
    let (image_from_work, ww, wh) = crate::glyph::clean::work_frame([x0, y0, x1, y1], cfg);
    // The smoothing of a glyph scaled up a lot is one shared step (its tests are in `smooth.rs`).
    let ink_box = [x0, y0, x1, y1];
    // (So the equivalence tests check the smoothing's sampler against itself, not against an
    // independent one.)
    let smooth =
        crate::glyph::smooth::smooth_field(&crate::glyph::runs::Runs::ink(&mask), ink_box, &image_from_work);
    let smoothed_scale = smooth.as_ref().map(|_| image_from_work.scale);
    let binary = match &smooth {
        Some(f) => f.sample(&image_from_work, ww, wh),
        None => scale::scale_to_work(&mask, &image_from_work, ww, wh),
    };
    // The deskew is one shared step (its own tests are in `tests.rs`).
    let (mut times, mut t) = (crate::glyph::PrepareTimes::default(), std::time::Instant::now());
    let f = crate::glyph::clean::deskew(
        [x0, y0, x1, y1],
        || mask.clone(),
        binary,
        image_from_work,
        smooth.as_ref(),
        cfg,
        &mut times,
        &mut t,
    );
    let mut binary = f.binary;
    components::remove_specks(&mut binary, cfg.speck_area_px);
    components::fill_pinholes(&mut binary, cfg.pinhole_area_px);
    if binary.count() == 0 {
        return Err(GlyphError::NoInk);
    }
    let distance = distance::distance_transform(&binary);
    let skeleton = thin::thin(&binary);
    let (binary, distance, skeleton, pen) =
        super::pen::normalise(binary, distance, skeleton, cfg.work_size_px as f64);
    let skeleton_ink = skeleton.ink_indices();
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
        skeleton_median_radius_px: None,
    })
}
