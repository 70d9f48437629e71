use image::{DynamicImage, GrayImage};

use super::*;
use crate::profile::ExtractionConfig;
use crate::strokes::tests::draw_gray as draw;
use crate::strokes::{Extraction, extract_image};

fn extract(img: &GrayImage) -> Extraction {
    extract_image(&DynamicImage::ImageLuma8(img.clone()), &ExtractionConfig::default()).unwrap()
}

fn inside_ink(img: &GrayImage, p: [f64; 2]) -> bool {
    let (x, y) = (p[0].floor() as i64, p[1].floor() as i64);
    x >= 0
        && y >= 0
        && (x as u32) < img.width()
        && (y as u32) < img.height()
        && img.get_pixel(x as u32, y as u32)[0] < 128
}

fn refine_logged(ex: &Extraction) -> Vec<&str> {
    ex.decisions.iter().filter(|d| d.stage == Stage::Refine).map(|d| d.text.as_str()).collect()
}

#[test]
fn free_ends_reach_toward_the_ink_tip() {
    // A bar with round caps: the tips are at x = 42 and 218; the skeleton stops short of them.
    let img = draw(256, 256, &[(50.0, 128.0, 210.0, 128.0, 8.0)]);
    let ex = extract(&img);
    assert_eq!(ex.strokes.len(), 1);
    let s = &ex.strokes[0];
    let xs: Vec<f64> = s.points_px.iter().map(|p| p[0]).collect();
    let (lo, hi) = (xs.iter().copied().fold(f64::MAX, f64::min), xs.iter().copied().fold(f64::MIN, f64::max));
    // Expected: FREE_END_INSET_HALF_WIDTHS half widths (8 px) inside each tip.
    let inset = FREE_END_INSET_HALF_WIDTHS * 8.0;
    assert!((lo - (42.0 + inset)).abs() < 1.0, "left end at x {lo:.2}");
    assert!((hi - (218.0 - inset)).abs() < 1.0, "right end at x {hi:.2}");
    // The skeleton itself ended further in: the pass moved both ends.
    let raw: Vec<f64> = ex.basic_strokes.iter().flat_map(|b| b.points_px.iter().map(|p| p[0])).collect();
    let raw_lo = raw.iter().copied().fold(f64::MAX, f64::min);
    let raw_hi = raw.iter().copied().fold(f64::MIN, f64::max);
    assert!(
        raw_lo > lo + 1.0 && raw_hi < hi - 1.0,
        "skeleton {raw_lo:.1}..{raw_hi:.1}, stroke {lo:.1}..{hi:.1}"
    );
    // The centre line stays in the ink, about one point per px, one width per point.
    assert!(s.points_px.iter().all(|&p| inside_ink(&img, p)));
    assert!(s.points_px.windows(2).all(|w| dist(w[0], w[1]) <= 1.5));
    assert_eq!(s.width_px.len(), s.points_px.len());
    assert!(s.width_px.iter().all(|&w| w > 0.0 && w <= 17.0 * ex.image_from_work.scale.max(1.0)));
    let log = refine_logged(&ex);
    assert_eq!(log.len(), 1);
    assert!(log[0].contains("start extended") && log[0].contains("end extended"), "{log:?}");
}

#[test]
fn an_end_against_a_crossing_stroke_stops_at_its_edge() {
    // A T: the stem ends at the bar's centre line; the writer's stem ends near the bar's edge.
    let img = draw(256, 256, &[(40.0, 60.0, 216.0, 60.0, 8.0), (128.0, 60.0, 128.0, 220.0, 8.0)]);
    let ex = extract(&img);
    assert_eq!(ex.strokes.len(), 2, "{:?}", ex.decisions.iter().map(|d| &d.text).collect::<Vec<_>>());
    let stem = ex
        .strokes
        .iter()
        .find(|s| s.points_px.iter().all(|p| (p[0] - 128.0).abs() < 6.0))
        .expect("a vertical stroke");
    let top = stem.points_px.iter().map(|p| p[1]).fold(f64::MAX, f64::min);
    let raw_top = stem
        .basic
        .iter()
        .flat_map(|r| ex.basic_strokes[r.basic].points_px.iter().map(|p| p[1]))
        .fold(f64::MAX, f64::min);
    let want = JUNCTION_TRIM_WORK_PX * ex.image_from_work.scale;
    assert!(
        (top - raw_top - want).abs() < 0.2,
        "top {top:.2}, skeleton top {raw_top:.2}, want {want:.2} lower"
    );
    assert!(refine_logged(&ex).iter().any(|t| t.contains("trimmed") && t.contains("junction")));
}

fn line(n: usize) -> Stroke {
    Stroke {
        points_px: (0..n).map(|i| [i as f64, 0.0]).collect(),
        width_px: vec![4.0; n],
        basic: Vec::new(),
        kind: "line".into(),
    }
}

#[test]
fn trimming_interpolates_and_spares_short_strokes() {
    let mut s = line(11);
    assert!(trim(&mut s, true, 2.5));
    assert_eq!(s.points_px.last(), Some(&[7.5, 0.0]));
    assert_eq!(s.points_px.len(), s.width_px.len());
    assert!(trim(&mut s, false, 1.25));
    assert_eq!(s.points_px[0], [1.25, 0.0]);
    // 4 px long: trimming 1.5 px would leave less than the trimmed length plus 2 px.
    let mut short = line(5);
    assert!(!trim(&mut short, true, 1.5));
    assert_eq!(short, line(5));
}

#[test]
fn end_tangent_points_outward() {
    let p: Vec<[f64; 2]> = (0..20).map(|i| [i as f64, 0.5 * i as f64]).collect();
    let t = end_tangent(&p, true, 5.0).unwrap();
    assert!(t[0] > 0.8 && t[1] > 0.4);
    let t = end_tangent(&p, false, 5.0).unwrap();
    assert!(t[0] < -0.8 && t[1] < -0.4);
    assert!(end_tangent(&[[1.0, 1.0], [1.0, 1.0]], true, 5.0).is_none());
}

#[test]
fn a_pie_is_told_by_its_start_direction_outside_the_junction() {
    // Written down-left from (10, 0), or left from (10, 5): a 撇's start; down or right: not.
    let pie: Vec<[f64; 2]> = (0..12).map(|i| [10.0 - i as f64, i as f64]).collect();
    assert!(starts_down_left(&pie, 0.0, 5.0));
    let left: Vec<[f64; 2]> = (0..12).map(|i| [10.0 - i as f64, 5.0]).collect();
    assert!(starts_down_left(&left, 0.0, 5.0));
    let down: Vec<[f64; 2]> = (0..12).map(|i| [10.0, i as f64]).collect();
    assert!(!starts_down_left(&down, 0.0, 5.0));
    let right: Vec<[f64; 2]> = (0..12).map(|i| [i as f64, 0.2 * i as f64]).collect();
    assert!(!starts_down_left(&right, 0.0, 5.0));
    // Straight down for 4 px out of the junction (the skeleton's kink), then down-left: told
    // from the part past the junction's half width.
    let mut kinked: Vec<[f64; 2]> = (0..4).map(|i| [20.0, i as f64]).collect();
    kinked.extend((0..12).map(|i| [20.0 - i as f64, 4.0 + i as f64]));
    assert!(!starts_down_left(&kinked, 0.0, 3.0));
    assert!(starts_down_left(&kinked, 4.0, 5.0));
}

#[test]
fn the_early_length_test_agrees_with_the_whole_length() {
    let mut rng = fastrand::Rng::with_seed(13);
    for k in 0..3000 {
        let mut p = vec![[rng.f64() * 50.0, rng.f64() * 50.0]];
        for _ in 0..k % 40 {
            let l = p[p.len() - 1];
            // Some repeated points (zero steps) too.
            let step = if rng.u8(..5) == 0 { 0.0 } else { 2.0 * rng.f64() };
            p.push([l[0] + step * (rng.f64() - 0.5), l[1] + step * (rng.f64() - 0.5)]);
        }
        let whole = crate::strokes::polyline_length(&p);
        for limit in [whole, whole * 0.999, whole * 1.001, 2.0 + 7.0 * rng.f64(), 0.0, -1.0] {
            assert_eq!(shorter_than(&p, limit), whole < limit, "{p:?} {limit}");
        }
    }
}
