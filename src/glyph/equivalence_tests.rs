//! The fast steps against the straightforward references (`reference.rs`): byte-identical on
//! many random shapes (seeded) and on rendered reference glyphs.

use std::path::PathBuf;

use super::*;
use crate::strokes::reference::{load_char, render_char};

/// A random binary shape: thick lines, discs, boxes and rings, some specks and holes.
pub(super) fn random_shape(rng: &mut fastrand::Rng) -> Bitmap {
    let (w, h) = (rng.usize(1..200), rng.usize(1..200));
    let mut b = Bitmap::new(w, h);
    let n = rng.usize(0..12);
    for _ in 0..n {
        let (cx, cy) = (rng.f64() * w as f64, rng.f64() * h as f64);
        let r = rng.f64() * 25.0 + 0.5;
        let ink = rng.u8(..5) != 0;
        match rng.u8(..4) {
            0 => {
                // thick segment
                let (ex, ey) = (rng.f64() * w as f64, rng.f64() * h as f64);
                for y in 0..h {
                    for x in 0..w {
                        let (px, py) = (x as f64 - cx, y as f64 - cy);
                        let (dx, dy) = (ex - cx, ey - cy);
                        let l2 = (dx * dx + dy * dy).max(1e-9);
                        let t = ((px * dx + py * dy) / l2).clamp(0.0, 1.0);
                        let (qx, qy) = (px - t * dx, py - t * dy);
                        if qx * qx + qy * qy <= r * r * 0.3 {
                            b.data[y * w + x] = ink as u8;
                        }
                    }
                }
            }
            1 => {
                for y in 0..h {
                    for x in 0..w {
                        let d2 = (x as f64 - cx).powi(2) + (y as f64 - cy).powi(2);
                        if d2 <= r * r {
                            b.data[y * w + x] = ink as u8;
                        }
                    }
                }
            }
            2 => {
                let (x1, y1) = ((cx + r * 2.0) as usize, (cy + r) as usize);
                for y in (cy as usize)..y1.min(h) {
                    for x in (cx as usize)..x1.min(w) {
                        b.data[y * w + x] = ink as u8;
                    }
                }
            }
            _ => {
                for y in 0..h {
                    for x in 0..w {
                        let d = ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)).sqrt();
                        if (d - r).abs() < r * 0.3 + 0.5 {
                            b.data[y * w + x] = ink as u8;
                        }
                    }
                }
            }
        }
    }
    // Salt and pepper.
    let flips = rng.usize(0..(w * h / 50).max(1));
    for _ in 0..flips {
        let i = rng.usize(0..w * h);
        b.data[i] ^= 1;
    }
    b
}

/// Binary glyphs at work size from the fixture characters rendered at several sizes.
pub(super) fn rendered_glyphs() -> Vec<Bitmap> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hanzi");
    let mut chars: Vec<char> = std::fs::read_dir(dir.join("chars"))
        .expect("fixture folder")
        .filter_map(|e| {
            let name = e.ok()?.file_name().into_string().ok()?;
            char::from_u32(u32::from_str_radix(name.strip_suffix(".json")?, 16).ok()?)
        })
        .collect();
    chars.sort();
    assert!(chars.len() >= 10, "fixture characters: {}", chars.len());
    let cfg = ExtractionConfig::default();
    let mut out = Vec::new();
    for ch in chars {
        let rc = load_char(&dir, ch).expect("fixture character");
        for size in [64, 128, 256, 400] {
            let img = DynamicImage::ImageLuma8(render_char(&rc, size));
            if let Ok(g) = prepare(&img, &cfg) {
                out.push(g.binary);
            }
        }
    }
    out
}

/// Asserts equal bitmaps, naming the first differing pixels.
pub(super) fn assert_same(a: &Bitmap, b: &Bitmap, what: &str) {
    assert_eq!((a.width, a.height), (b.width, b.height), "{what}: size");
    let diff: Vec<(usize, usize)> = (0..a.data.len())
        .filter(|&i| a.data[i] != b.data[i])
        .map(|i| (i % a.width, i / a.width))
        .take(10)
        .collect();
    assert!(diff.is_empty(), "{what} ({}x{}): differs at {diff:?}", a.width, a.height);
}

#[test]
fn bitwise_rule_is_the_lookup_table() {
    // Pixel at bit 1 of the middle word of a 3-word neighbourhood; its neighbours from `code`.
    for step in 0..2 {
        for code in 0..256usize {
            let bit = |k: usize| ((code >> k) & 1) as u64;
            let (n, ne, e, se, s, sw, w, nw) =
                (bit(0), bit(1), bit(2), bit(3), bit(4), bit(5), bit(6), bit(7));
            let up = [0, nw | n << 1 | ne << 2, 0];
            let mid = [0, w | 1 << 1 | e << 2, 0];
            let down = [0, sw | s << 1 | se << 2, 0];
            let d = thin::deletable_for_test(up, mid, down, step);
            assert_eq!((d >> 1) & 1 == 1, thin::LUT[step][code], "step {step} code {code:08b}");
        }
    }
}

#[test]
fn thinning_matches_the_reference_on_random_shapes() {
    let mut rng = fastrand::Rng::with_seed(0x7417);
    for case in 0..400 {
        let b = random_shape(&mut rng);
        let fast = thin(&b);
        assert_same(&fast, &reference::thin::thin(&b), &format!("thin, case {case}"));
        // The portable sweep (no AVX2) gives the same skeleton.
        assert_same(&fast, &thin::thin_portable_for_test(&b), &format!("thin (portable), case {case}"));
        if case % 4 == 0 {
            assert_same(&fast, &reference::thin_full_scan(&b), &format!("thin (full scan), case {case}"));
        }
    }
}

#[test]
fn staircase_pass_matches_the_pixel_by_pixel_scan() {
    // Dense random pixels: many corners next to each other, where a removal changes the codes
    // of the pixels after it (also across words and strips).
    let mut rng = fastrand::Rng::with_seed(0x5ca1);
    for case in 0..300 {
        let (w, h) = (rng.usize(1..200), rng.usize(1..40));
        let density = rng.u8(1..6);
        let mut b = Bitmap::new(w, h);
        for v in b.data.iter_mut() {
            *v = (rng.u8(..10) < density) as u8;
        }
        let mut slow = b.clone();
        let (wi, hi) = (w as i32, h as i32);
        for y in 0..hi {
            for x in 0..wi {
                if !slow.get(x, y) {
                    continue;
                }
                let c = thin::NEIGHBOURS
                    .iter()
                    .enumerate()
                    .fold(0u32, |c, (k, &(dx, dy))| c | (slow.get(x + dx, y + dy) as u32) << k);
                if c == 0b0000_0101 || c == 0b0001_0100 || c == 0b0101_0000 || c == 0b0100_0001 {
                    slow.set(x as usize, y as usize, false);
                }
            }
        }
        assert_same(&thin::remove_staircase_corners_for_test(&b), &slow, &format!("staircase, case {case}"));
    }
}

#[test]
fn thinning_matches_the_reference_on_rendered_glyphs() {
    for (i, b) in rendered_glyphs().iter().enumerate() {
        assert_same(&thin(b), &reference::thin::thin(b), &format!("thin, glyph {i}"));
    }
}

#[test]
fn specks_and_pinholes_match_the_reference() {
    let mut rng = fastrand::Rng::with_seed(0x5bec);
    let mut shapes: Vec<Bitmap> = (0..300).map(|_| random_shape(&mut rng)).collect();
    shapes.extend(rendered_glyphs());
    for (case, b) in shapes.iter().enumerate() {
        for area in [1, 3, 12, 40, 500] {
            let (mut fast, mut slow) = (b.clone(), b.clone());
            remove_specks(&mut fast, area);
            reference::components::remove_specks(&mut slow, area);
            assert_same(&fast, &slow, &format!("specks {area}, case {case}"));
            let (mut fast, mut slow) = (b.clone(), b.clone());
            fill_pinholes(&mut fast, area);
            reference::components::fill_pinholes(&mut slow, area);
            assert_same(&fast, &slow, &format!("pinholes {area}, case {case}"));
        }
    }
}

#[test]
fn distance_transform_matches_the_reference() {
    let mut rng = fastrand::Rng::with_seed(0xd157);
    let mut shapes: Vec<Bitmap> = (0..300).map(|_| random_shape(&mut rng)).collect();
    shapes.extend(rendered_glyphs());
    for (case, b) in shapes.iter().enumerate() {
        let slow = reference::distance::distance_transform(b);
        // Both value widths (i16 for every image here, i32 above 10 000 px a side).
        for (fast, what) in [(distance_transform(b), "i16"), (distance::distance_transform_i32(b), "i32")] {
            // Bit for bit, not just equal as floats.
            let same =
                fast.len() == slow.len() && fast.iter().zip(&slow).all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "distance ({what}), case {case} ({}x{})", b.width, b.height);
        }
    }
}

#[test]
fn scaling_to_work_size_matches_the_reference() {
    let mut rng = fastrand::Rng::with_seed(0x5ca1);
    for case in 0..300 {
        let mask = random_shape(&mut rng);
        let scale = if rng.bool() { 0.2 + rng.f64() * 0.8 } else { 0.5 + rng.f64() * 3.0 };
        let t =
            Similarity { scale, tx: rng.f64() * 40.0 - 20.0, ty: rng.f64() * 40.0 - 20.0, angle_rad: 0.0 };
        let (ww, wh) = (rng.usize(1..300), rng.usize(1..300));
        assert_same(
            &clean::scale_to_work(&mask, &t, ww, wh),
            &reference::scale::scale_to_work(&mask, &t, ww, wh),
            &format!("scale {scale:.3}, case {case}"),
        );
    }
}

#[test]
fn prepare_matches_the_reference_on_rendered_glyphs() {
    // The whole preparation against the references, step by step, from the rendered glyphs.
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hanzi");
    let cfg = ExtractionConfig::default();
    for ch in ['中', '永'] {
        let Ok(rc) = load_char(&dir, ch) else { continue };
        for size in [100, 256, 512] {
            let img = DynamicImage::ImageLuma8(render_char(&rc, size));
            let g = prepare(&img, &cfg).expect("glyph");
            let r = reference::prepare(&img, &cfg).expect("reference glyph");
            assert_same(&g.binary, &r.binary, &format!("binary {ch} {size}"));
            assert_same(&g.skeleton, &r.skeleton, &format!("skeleton {ch} {size}"));
            assert!(g.distance.iter().zip(&r.distance).all(|(a, b)| a.to_bits() == b.to_bits()));
            assert_eq!((g.ink_bbox_px, g.image_from_work), (r.ink_bbox_px, r.image_from_work));
            assert_eq!(g.skeleton_ink, g.skeleton.ink_indices(), "skeleton indices {ch} {size}");
        }
        // A thick pen's glyph is eroded and thinned again: the indices are of the new skeleton.
        let img = DynamicImage::ImageLuma8(crate::strokes::degrade::change_weight(&render_char(&rc, 256), 3));
        let g = prepare(&img, &cfg).expect("thick glyph");
        assert!(g.pen.eroded_px > 0.0, "{ch}: {:?}", g.pen);
        assert_eq!(g.skeleton_ink, g.skeleton.ink_indices(), "skeleton indices {ch} +3 px");
    }
}
