//! Distance transform: for every ink pixel, the Euclidean-ish (chamfer 3-4) distance to the
//! nearest background pixel, work px. Twice the value at a skeleton pixel is the stroke width.

use super::Bitmap;

/// Chamfer (3, 4) distance to the background, in px (≈ Euclidean within 8 %); 0 on background.
/// Outside the image counts as background.
pub fn distance_transform(b: &Bitmap) -> Vec<f32> {
    let (w, h) = (b.width, b.height);
    const INF: u32 = u32::MAX / 4;
    let mut d = vec![0u32; w * h];
    for (di, &bi) in d.iter_mut().zip(&b.data) {
        *di = if bi != 0 { INF } else { 0 };
    }
    let at = |d: &Vec<u32>, x: i64, y: i64| -> u32 {
        if x < 0 || y < 0 || x as usize >= w || y as usize >= h { 0 } else { d[y as usize * w + x as usize] }
    };
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let i = y as usize * w + x as usize;
            if d[i] == 0 {
                continue;
            }
            let m = (at(&d, x - 1, y) + 3)
                .min(at(&d, x, y - 1) + 3)
                .min(at(&d, x - 1, y - 1) + 4)
                .min(at(&d, x + 1, y - 1) + 4);
            d[i] = d[i].min(m);
        }
    }
    for y in (0..h as i64).rev() {
        for x in (0..w as i64).rev() {
            let i = y as usize * w + x as usize;
            if d[i] == 0 {
                continue;
            }
            let m = (at(&d, x + 1, y) + 3)
                .min(at(&d, x, y + 1) + 3)
                .min(at(&d, x + 1, y + 1) + 4)
                .min(at(&d, x - 1, y + 1) + 4);
            d[i] = d[i].min(m);
        }
    }
    // A pixel next to the background is at distance ~0.5 px from the edge; chamfer gives 3 (=1 px).
    d.iter().map(|&v| if v == 0 { 0.0 } else { v as f32 / 3.0 - 0.5 }).collect()
}
