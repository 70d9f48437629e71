use super::*;

fn rect(w: usize, h: usize, x0: usize, y0: usize, x1: usize, y1: usize) -> Bitmap {
    let mut b = Bitmap::new(w, h);
    for y in y0..y1 {
        for x in x0..x1 {
            b.set(x, y, true);
        }
    }
    b
}

fn neighbours(b: &Bitmap, x: i32, y: i32) -> usize {
    thin::NEIGHBOURS.iter().filter(|(dx, dy)| b.get(x + dx, y + dy)).count()
}

#[test]
fn thinning_a_bar_gives_a_one_pixel_line() {
    let b = rect(60, 30, 5, 10, 55, 20);
    let s = thin(&b);
    assert!(s.count() > 30, "skeleton too short: {}", s.count());
    // One pixel thick: every column of the bar's middle has exactly one skeleton pixel.
    for x in 15..45 {
        let n = (0..30).filter(|&y| s.get(x, y)).count();
        assert_eq!(n, 1, "column {x}");
    }
    // Ends have one neighbour, the rest two.
    let mut ends = 0;
    for y in 0..30 {
        for x in 0..60 {
            if s.get(x, y) {
                let n = neighbours(&s, x, y);
                assert!(n == 1 || n == 2, "pixel ({x},{y}) has {n} neighbours");
                ends += (n == 1) as usize;
            }
        }
    }
    assert_eq!(ends, 2);
}

#[test]
fn thinning_a_cross_keeps_four_arms_connected() {
    let mut b = rect(61, 61, 5, 26, 56, 35);
    let v = rect(61, 61, 26, 5, 35, 56);
    for i in 0..b.data.len() {
        b.data[i] |= v.data[i];
    }
    let s = thin(&b);
    let mut ends = 0;
    let mut junction = 0;
    for y in 0..61 {
        for x in 0..61 {
            if s.get(x, y) {
                match neighbours(&s, x, y) {
                    1 => ends += 1,
                    n if n >= 3 => junction += 1,
                    _ => {}
                }
            }
        }
    }
    assert_eq!(ends, 4);
    assert!(junction >= 1);
}

#[test]
fn thinning_a_ring_keeps_the_hole() {
    let mut b = rect(50, 50, 5, 5, 45, 45);
    for y in 15..35 {
        for x in 15..35 {
            b.set(x, y, false);
        }
    }
    let s = thin(&b);
    // A closed curve: no end points, and the centre stays background.
    for y in 0..50 {
        for x in 0..50 {
            if s.get(x, y) {
                assert!(neighbours(&s, x, y) >= 2, "end at ({x},{y})");
            }
        }
    }
    assert!(!s.get(25, 25));
    assert!(s.count() > 60);
}

#[test]
fn distance_transform_is_half_the_width() {
    let b = rect(40, 40, 5, 10, 35, 22); // 12 px thick
    let d = distance_transform(&b);
    let mid = d[16 * 40 + 20];
    assert!((mid - 5.5).abs() < 1.0, "got {mid}");
    assert_eq!(d[0], 0.0);
}

#[test]
fn specks_and_pinholes() {
    let mut b = rect(40, 40, 10, 10, 30, 30);
    b.set(2, 2, true);
    b.set(20, 20, false);
    remove_specks(&mut b, 5);
    fill_pinholes(&mut b, 5);
    assert!(!b.get(2, 2));
    assert!(b.get(20, 20));
}

#[test]
fn otsu_separates_ink_and_paper() {
    let g = GrayImage::from_fn(20, 20, |x, _| image::Luma([if x < 5 { 30 } else { 220 }]));
    let t = otsu_threshold(&g).unwrap();
    assert!((30..220).contains(&t));
    assert!(otsu_threshold(&GrayImage::from_pixel(8, 8, image::Luma([128]))).is_none());
}

#[test]
fn adaptive_threshold_handles_a_light_gradient() {
    // Background from 80 (dark side) to 250; ink 40 gray levels darker than its surroundings.
    let g = GrayImage::from_fn(100, 40, |x, y| {
        let bg = 80 + (x * 170 / 100) as u8;
        image::Luma([if (18..22).contains(&y) { bg - 40 } else { bg }])
    });
    let m = adaptive_mask(&g, 15, 10.0);
    assert!(m.get(10, 20) && m.get(90, 20));
    assert!(!m.get(10, 5) && !m.get(90, 35));
}

#[test]
fn prepare_rejects_bad_images() {
    let cfg = ExtractionConfig::default();
    let blank = DynamicImage::ImageLuma8(GrayImage::from_pixel(32, 32, image::Luma([255])));
    assert!(matches!(prepare(&blank, &cfg), Err(GlyphError::NoInk)));
    let black = DynamicImage::ImageLuma8(GrayImage::from_pixel(32, 32, image::Luma([0])));
    assert!(matches!(prepare(&black, &cfg), Err(GlyphError::AllInk { .. })));
    let mut adaptive = cfg.clone();
    adaptive.threshold = crate::profile::ThresholdMode::Adaptive;
    assert!(matches!(prepare(&black, &adaptive), Err(GlyphError::AllInk { .. })));
    assert!(matches!(prepare(&blank, &adaptive), Err(GlyphError::NoInk)));
    let mostly = DynamicImage::ImageLuma8(GrayImage::from_fn(32, 32, |x, y| {
        image::Luma([if x == 0 && y == 0 { 255 } else { 0 }])
    }));
    assert!(matches!(prepare(&mostly, &cfg), Err(GlyphError::AllInk { .. })));
    let zero = DynamicImage::ImageLuma8(GrayImage::new(0, 5));
    assert!(matches!(prepare(&zero, &cfg), Err(GlyphError::ZeroSize { .. })));
    let small = ExtractionConfig { max_pixels: 100, ..ExtractionConfig::default() };
    assert!(matches!(prepare(&blank, &small), Err(GlyphError::TooLarge { .. })));
}

#[test]
fn crop_maps_work_back_to_the_image() {
    let cfg = ExtractionConfig::default();
    // A bar at x 100..300, y 200..230 in a 400 x 400 image.
    let img = GrayImage::from_fn(400, 400, |x, y| {
        image::Luma([if (100..300).contains(&x) && (200..230).contains(&y) { 0 } else { 255 }])
    });
    let g = prepare(&DynamicImage::ImageLuma8(img), &cfg).unwrap();
    assert_eq!(g.ink_bbox_px, [100, 200, 300, 230]);
    let m = cfg.crop_margin_px as f64;
    let p = g.image_from_work.apply([m, m]);
    assert!((p[0] - 100.0).abs() < 1.0 && (p[1] - 200.0).abs() < 1.0, "{p:?}");
}

#[test]
fn ink_indices_are_the_ink_pixels_in_raster_order() {
    let mut rng = fastrand::Rng::with_seed(5);
    for _ in 0..50 {
        let (w, h) = (rng.usize(1..90), rng.usize(1..30));
        let mut b = Bitmap::new(w, h);
        for v in b.data.iter_mut() {
            *v = (rng.u8(..7) == 0) as u8;
        }
        let slow: Vec<usize> = (0..w * h).filter(|&i| b.data[i] != 0).collect();
        assert_eq!(b.ink_indices(), slow);
    }
}

#[test]
fn ink_count_counts_every_non_zero_byte() {
    let mut rng = fastrand::Rng::with_seed(3);
    for n in 0..200 {
        let data: Vec<u8> = (0..n).map(|_| if rng.bool() { 0 } else { rng.u8(..) }).collect();
        let b = Bitmap { width: n, height: 1, data };
        assert_eq!(b.count(), b.data.iter().filter(|&&v| v != 0).count());
    }
}

#[test]
fn gray_in_place_is_the_copy() {
    let mut rng = fastrand::Rng::with_seed(4);
    let mut b = Bitmap::new(37, 11);
    for v in b.data.iter_mut() {
        *v = rng.u8(..3);
    }
    assert_eq!(b.to_gray(), b.clone().into_gray());
}

#[test]
fn thinning_keeps_a_thick_stroke_at_45_degrees() {
    // A 45° band 16 px wide: plain Zhang-Suen (B ≥ 2) peels it to a two-pixel diagonal and then
    // deletes that whole; with B ≥ 3 a one-pixel line of about its length stays.
    let (w, h) = (120usize, 120usize);
    let mut b = Bitmap::new(w, h);
    for y in 0..h {
        for x in 0..w {
            // Distance from the segment (20, 20)–(100, 100).
            let t = (((x as f64 - 20.0) + (y as f64 - 20.0)) / 160.0).clamp(0.0, 1.0);
            let (cx, cy) = (20.0 + 80.0 * t, 20.0 + 80.0 * t);
            if (x as f64 - cx).hypot(y as f64 - cy) <= 8.0 {
                b.set(x, y, true);
            }
        }
    }
    let s = thin(&b);
    // 80·√2 ≈ 113 px of centre line, 8-connected along the diagonal: about 80 pixels.
    assert!(s.count() >= 70, "the diagonal's skeleton is {} px", s.count());
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            if s.get(x, y) {
                let n = neighbours(&s, x, y);
                assert!(n == 1 || n == 2, "pixel ({x},{y}) has {n} neighbours");
            }
        }
    }
}

#[test]
fn similarity_round_trips_and_composes() {
    let mut rng = fastrand::Rng::with_seed(0x51);
    for _ in 0..200 {
        let t = Similarity {
            scale: 0.2 + 3.0 * rng.f64(),
            tx: 200.0 * rng.f64() - 100.0,
            ty: 200.0 * rng.f64() - 100.0,
            angle_rad: if rng.bool() { 0.0 } else { rng.f64() - 0.5 },
        };
        let u = Similarity { scale: 1.0, tx: 0.0, ty: 0.0, angle_rad: 0.0 };
        let r = Similarity::rotation_about([rng.f64() * 300.0, rng.f64() * 300.0], rng.f64() - 0.5);
        let p = [rng.f64() * 300.0, rng.f64() * 300.0];
        let back = t.inverse().apply(t.apply(p));
        assert!((back[0] - p[0]).abs() < 1e-9 && (back[1] - p[1]).abs() < 1e-9, "{t:?}");
        let (a, b) = (r.after(&t).apply(p), r.apply(t.apply(p)));
        assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
        assert_eq!(u.apply(p), p);
        // Lengths scale by `scale`, whatever the rotation.
        let q = [p[0] + 3.0, p[1] - 4.0];
        let (tp, tq) = (t.apply(p), t.apply(q));
        let len = ((tp[0] - tq[0]).powi(2) + (tp[1] - tq[1]).powi(2)).sqrt();
        assert!((len - 5.0 * t.scale).abs() < 1e-9);
    }
    // The rotation about c keeps c and turns clockwise on screen (x towards +y).
    let r = Similarity::rotation_about([10.0, 20.0], std::f64::consts::FRAC_PI_2);
    let (c, e) = (r.apply([10.0, 20.0]), r.apply([11.0, 20.0]));
    assert!((c[0] - 10.0).abs() < 1e-12 && (c[1] - 20.0).abs() < 1e-12);
    assert!((e[0] - 10.0).abs() < 1e-12 && (e[1] - 21.0).abs() < 1e-12);
}

#[test]
fn a_glyph_turned_counter_clockwise_is_set_upright_and_maps_back_onto_its_ink() {
    use crate::strokes::reference::{demo_char, render_char_rotated};
    let cfg = ExtractionConfig::default();
    let upright =
        prepare(&DynamicImage::ImageLuma8(render_char_rotated(&demo_char(), 256, 0.0)), &cfg).unwrap();
    assert_eq!(upright.deskew.corrected_deg, 0.0, "{:?}", upright.deskew);
    assert_eq!(upright.image_from_upright, Similarity::IDENTITY);
    assert_eq!(upright.upright_from_work, upright.image_from_work);
    let img = render_char_rotated(&demo_char(), 256, -8.0);
    let g = prepare(&DynamicImage::ImageLuma8(img.clone()), &cfg).unwrap();
    let d = g.deskew;
    assert!((d.skew.rotation_deg + 8.0).abs() < 2.5, "{d:?}");
    assert_eq!(d.corrected_deg, super::skew::correction_deg(d.skew.rotation_deg));
    assert!((g.image_from_work.angle_rad.to_degrees() - d.corrected_deg).abs() < 1e-9);
    // The upright work image is the turned one set upright: its own skew is about the target.
    let again = super::skew::estimate_skew(&g.binary);
    assert!((again.rotation_deg - super::skew::DESKEW_TARGET_DEG).abs() < 2.0, "{again:?}");
    // Every work ink pixel maps back onto (or next to) ink of the input image.
    let ink = |x: f64, y: f64| {
        (-1..=1).any(|dy| {
            (-1..=1).any(|dx| {
                let (u, v) = (x.floor() as i64 + dx, y.floor() as i64 + dy);
                u >= 0 && v >= 0 && u < 256 && v < 256 && img.get_pixel(u as u32, v as u32)[0] < 128
            })
        })
    };
    let (mut on, mut all) = (0, 0);
    for i in g.binary.ink_indices() {
        let (x, y) = ((i % g.binary.width) as f64 + 0.5, (i / g.binary.width) as f64 + 0.5);
        let p = g.image_from_work.apply([x, y]);
        let q = g.image_from_upright.apply(g.upright_from_work.apply([x, y]));
        assert!((p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9);
        all += 1;
        on += ink(p[0], p[1]) as usize;
    }
    assert!(on as f64 >= 0.995 * all as f64, "{on}/{all}");
    // Off in the profile: the upright crop.
    let off = ExtractionConfig { deskew: false, ..cfg };
    let g = prepare(&DynamicImage::ImageLuma8(img), &off).unwrap();
    assert_eq!((g.deskew.corrected_deg, g.image_from_upright), (0.0, Similarity::IDENTITY));
}
