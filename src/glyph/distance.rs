//! Distance transform: for every ink pixel, the Euclidean-ish (chamfer 3-4) distance to the
//! nearest background pixel, work px. Twice the value at a skeleton pixel is the stroke width.

use super::Bitmap;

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
            d[y * pw + 1..y * pw + 1 + w].iter().map(|&v| if v == 0 { 0.0 } else { v as f32 / 3.0 - 0.5 }),
        );
    }
    out
}
