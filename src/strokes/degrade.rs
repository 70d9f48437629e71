//! Image degradations for the robustness rows of `scribe bench strokes`: thicker or thinner
//! strokes and scan-like paper (grey ink on uneven grey paper with noise). Rotation is done by
//! the renderer ([`super::reference::render_char_rotated`]) so that the medians rotate exactly.
//! All in image px of a black-on-white rendering (x right, y down).

use image::GrayImage;

/// Makes every stroke `weight_px` px thicker on each side (> 0: dilation) or thinner (< 0:
/// erosion), with a disc of that radius (px). 0 returns the image unchanged. Ink is dark (< 128).
pub fn change_weight(img: &GrayImage, weight_px: i32) -> GrayImage {
    if weight_px == 0 {
        return img.clone();
    }
    let r = weight_px.unsigned_abs() as i32;
    // Dilation grows the ink; erosion is the dilation of the paper.
    let grow_ink = weight_px > 0;
    let (w, h) = (img.width() as i32, img.height() as i32);
    let is_grown = |v: u8| if grow_ink { v < 128 } else { v >= 128 };
    let offsets: Vec<(i32, i32)> = (-r..=r)
        .flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)))
        .filter(|(dx, dy)| dx * dx + dy * dy <= r * r)
        .collect();
    let (grown, other) = if grow_ink { (0u8, 255u8) } else { (255u8, 0u8) };
    let mut out = GrayImage::from_pixel(img.width(), img.height(), image::Luma([other]));
    for y in 0..h {
        for x in 0..w {
            if !is_grown(img.get_pixel(x as u32, y as u32)[0]) {
                continue;
            }
            for &(dx, dy) in &offsets {
                let (u, v) = (x + dx, y + dy);
                if u >= 0 && v >= 0 && u < w && v < h {
                    out.put_pixel(u as u32, v as u32, image::Luma([grown]));
                }
            }
        }
    }
    out
}

/// A scan-like version of a black-on-white image: ink at grey level 45, paper lit unevenly from
/// 230 (top left) to 200 (bottom right), plus Gaussian noise of `sigma` grey levels (seeded).
pub fn scan_like(img: &GrayImage, sigma: f64, seed: u64) -> GrayImage {
    let mut rng = fastrand::Rng::with_seed(seed);
    let (w, h) = (img.width().max(1) as f64, img.height().max(1) as f64);
    let mut out = img.clone();
    for (x, y, p) in out.enumerate_pixels_mut() {
        let paper = 230.0 - 30.0 * 0.5 * (x as f64 / w + y as f64 / h);
        let base = if p[0] < 128 { 45.0 } else { paper };
        // Box-Muller normal deviate.
        let (u1, u2) = (rng.f64().max(1e-12), rng.f64());
        let n = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        p[0] = (base + sigma * n).round().clamp(0.0, 255.0) as u8;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bar() -> GrayImage {
        GrayImage::from_fn(40, 40, |x, _| image::Luma([if (18..22).contains(&x) { 0 } else { 255 }]))
    }

    fn ink(img: &GrayImage) -> usize {
        img.pixels().filter(|p| p[0] < 128).count()
    }

    #[test]
    fn weight_grows_and_shrinks_the_ink() {
        let b = bar();
        assert_eq!(ink(&b), 4 * 40);
        assert_eq!(ink(&change_weight(&b, 0)), ink(&b));
        assert_eq!(ink(&change_weight(&b, 2)), 8 * 40);
        assert_eq!(ink(&change_weight(&b, -1)), 2 * 40);
        assert_eq!(ink(&change_weight(&b, -3)), 0);
    }

    #[test]
    fn scan_like_keeps_ink_dark_and_is_seeded() {
        let b = bar();
        let s = scan_like(&b, 10.0, 7);
        assert_eq!(s, scan_like(&b, 10.0, 7));
        assert_ne!(s, scan_like(&b, 10.0, 8));
        let mean = |inked: bool| {
            let v: Vec<f64> = b
                .enumerate_pixels()
                .filter(|(_, _, p)| (p[0] < 128) == inked)
                .map(|(x, y, _)| s.get_pixel(x, y)[0] as f64)
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        assert!((mean(true) - 45.0).abs() < 3.0 && (mean(false) - 215.0).abs() < 5.0);
    }

    #[test]
    fn rotated_medians_stay_on_the_rotated_ink() {
        use crate::strokes::reference::{demo_char, render_char_rotated, rotate_px};
        let c = demo_char();
        for deg in [0.0, 7.0, -10.0] {
            let img = render_char_rotated(&c, 256, deg);
            let (mut on, mut all) = (0, 0);
            for m in c.medians_px(256) {
                for p in rotate_px(&m, 256, deg) {
                    all += 1;
                    let (x, y) = (p[0].round() as u32, p[1].round() as u32);
                    on += (img.get_pixel(x.min(255), y.min(255))[0] < 128) as usize;
                }
            }
            assert!(on as f64 > 0.95 * all as f64, "{deg}°: {on}/{all} median points on ink");
        }
    }
}
