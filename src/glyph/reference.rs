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
