use image::{DynamicImage, GrayImage, Luma};

use super::trace::{neighbour_index, search_order, table_i};
use super::*;
use crate::profile::ExtractionConfig;

/// White page with thick black segments (x0, y0, x1, y1, half width), image px.
fn draw(w: u32, h: u32, segs: &[(f64, f64, f64, f64, f64)]) -> DynamicImage {
    DynamicImage::ImageLuma8(draw_gray(w, h, segs))
}

/// [`draw`] as a grey image (shared with the refine tests).
pub(crate) fn draw_gray(w: u32, h: u32, segs: &[(f64, f64, f64, f64, f64)]) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
        let ink = segs.iter().any(|&(x0, y0, x1, y1, r)| {
            let (dx, dy) = (x1 - x0, y1 - y0);
            let t = (((px - x0) * dx + (py - y0) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            let (cx, cy) = (x0 + t * dx, y0 + t * dy);
            (px - cx).powi(2) + (py - cy).powi(2) <= r * r
        });
        Luma([if ink { 0 } else { 255 }])
    })
}

#[test]
fn table_i_updates_d_per_neighbour() {
    // P1 is above P0, then clockwise; v > 0 is down, h > 0 is right.
    assert_eq!(table_i(1), (-1, 0));
    assert_eq!(table_i(2), (-1, 1));
    assert_eq!(table_i(3), (0, 1));
    assert_eq!(table_i(4), (1, 1));
    assert_eq!(table_i(5), (1, 0));
    assert_eq!(table_i(6), (1, -1));
    assert_eq!(table_i(7), (0, -1));
    assert_eq!(table_i(8), (-1, -1));
    for x in 1..=8 {
        let (dv, dh) = table_i(x);
        assert_eq!(neighbour_index(dh, dv), x);
    }
}

#[test]
fn search_order_is_aligned_first_never_backwards() {
    // Going right: P3 first, then the two diagonals; never up, down or anything to the left.
    let o = search_order((0, 5));
    assert_eq!(o[0], 3);
    assert_eq!(o.len(), 3);
    assert!(o.contains(&2) && o.contains(&4));
    // Going down and a little right: P5 first, then P4.
    let o = search_order((6, 2));
    assert_eq!(&o[..2], &[5, 4]);
    assert!(!o.contains(&1) && !o.contains(&8) && !o.contains(&2));
    assert_eq!(search_order((0, 0)).len(), 8);
}

#[test]
fn x_crossing_is_traced_straight() {
    // A plus sign drawn thick: thinning splits the crossing into two T-junctions; the traces
    // still go straight across.
    let img = draw(200, 200, &[(20.0, 100.0, 180.0, 100.0, 9.0), (100.0, 20.0, 100.0, 180.0, 9.0)]);
    let ex = extract_image(&img, &ExtractionConfig::default()).unwrap();
    assert_eq!(ex.strokes.len(), 2, "{:#?}", ex.decisions.iter().map(|d| &d.text).collect::<Vec<_>>());
    for s in &ex.strokes {
        let (a, b) = (s.points_px[0], s.points_px[s.points_px.len() - 1]);
        assert!(dist(a, b) > 140.0, "stroke {a:?} → {b:?} does not cross");
    }
    // Horizontal before the vertical that crosses it (十), each in writing direction.
    let h = &ex.strokes[0];
    assert!(h.points_px[0][0] < h.points_px[h.points_px.len() - 1][0]);
    let v = &ex.strokes[1];
    assert!(v.points_px[0][1] < v.points_px[v.points_px.len() - 1][1]);
    assert!(ex.decisions.iter().any(|d| d.rule == "cross_straight"));
}

#[test]
fn a_diagonal_x_is_two_strokes() {
    let img = draw(200, 200, &[(30.0, 30.0, 170.0, 170.0, 8.0), (170.0, 30.0, 30.0, 170.0, 8.0)]);
    let ex = extract_image(&img, &ExtractionConfig::default()).unwrap();
    assert_eq!(ex.strokes.len(), 2);
    for s in &ex.strokes {
        let (a, b) = (s.points_px[0], s.points_px[s.points_px.len() - 1]);
        assert!(dist(a, b) > 150.0);
        assert!(a[1] < b[1], "diagonals are written downwards");
    }
}

#[test]
fn hook_is_reversed_onto_its_stroke() {
    // 亅: a long vertical with a short hook going up-left at the bottom.
    let img = draw(200, 240, &[(110.0, 20.0, 110.0, 200.0, 8.0), (110.0, 200.0, 80.0, 170.0, 7.0)]);
    let ex = extract_image(&img, &ExtractionConfig::default()).unwrap();
    assert_eq!(ex.strokes.len(), 1, "{:#?}", ex.decisions.iter().map(|d| &d.text).collect::<Vec<_>>());
    let s = &ex.strokes[0];
    let (a, b) = (s.points_px[0], s.points_px[s.points_px.len() - 1]);
    assert!(a[1] < 40.0, "starts at the top: {a:?}");
    assert!(b[0] < 100.0 && b[1] > 150.0 && b[1] < 195.0, "ends at the hook tip: {b:?}");
    assert!(ex.decisions.iter().any(|d| d.rule == "join_hook" || d.rule == "hook_last"));
}

#[test]
fn dot_stays_alone() {
    // A horizontal and a dot above it, apart.
    let img = draw(200, 200, &[(30.0, 120.0, 170.0, 120.0, 8.0), (95.0, 40.0, 105.0, 55.0, 8.0)]);
    let ex = extract_image(&img, &ExtractionConfig::default()).unwrap();
    assert_eq!(ex.strokes.len(), 2);
    // Dot first (top-to-bottom), written downwards, alone.
    assert_eq!(ex.strokes[0].basic.len(), 1);
    assert!(ex.strokes[0].points_px[0][1] < 60.0);
    assert!(ex.strokes[1].points_px[0][0] < ex.strokes[1].points_px[ex.strokes[1].points_px.len() - 1][0]);
}

#[test]
fn turning_stroke_is_one_stroke() {
    // 横折: right then down, one stroke starting at the left.
    let img = draw(200, 200, &[(30.0, 40.0, 160.0, 40.0, 8.0), (160.0, 40.0, 160.0, 170.0, 8.0)]);
    let ex = extract_image(&img, &ExtractionConfig::default()).unwrap();
    assert_eq!(ex.strokes.len(), 1, "{:#?}", ex.decisions.iter().map(|d| &d.text).collect::<Vec<_>>());
    let s = &ex.strokes[0];
    assert!(s.points_px[0][0] < 45.0);
    assert!(s.points_px[s.points_px.len() - 1][1] > 150.0);
}

#[test]
fn junction_pairs_the_straight_branches_only() {
    // 有's corner: a 撇 passes a junction where a vertical and a horizontal start. The 撇's
    // halves are paired (straight through); the vertical (41° off the upper half) and the
    // horizontal have no partner, so each is a stroke of its own and the 撇 is one stroke.
    let img = draw(
        220,
        220,
        &[
            (170.0, 20.0, 105.0, 95.0, 7.0),
            (105.0, 95.0, 40.0, 170.0, 7.0),
            (105.0, 95.0, 105.0, 200.0, 7.0),
            (105.0, 95.0, 200.0, 95.0, 7.0),
        ],
    );
    let cfg = ExtractionConfig::default();
    let g = crate::glyph::prepare(&img, &cfg).unwrap();
    let graph = graph::SkeletonGraph::build(&g.skeleton, &g.distance, &cfg, &mut Vec::new());
    let pairs = trace::junction_pairs(&graph, &g.distance);
    // Thinning may split the crossing into two junctions joined by a short edge: either way
    // exactly the vertical and the horizontal are left without a partner.
    let unpaired = pairs.iter().flatten().filter(|p| p.1.is_none()).count();
    assert!(pairs.iter().any(|p| p.len() >= 3), "a junction: {pairs:?}");
    assert_eq!(unpaired, 2, "the vertical and the horizontal are unpaired: {pairs:?}");
    let ex = extract_image(&img, &cfg).unwrap();
    assert_eq!(ex.strokes.len(), 3, "{:#?}", ex.decisions.iter().map(|d| &d.text).collect::<Vec<_>>());
    let pie = ex.strokes.iter().any(|s| {
        let (a, b) = (s.points_px[0], s.points_px[s.points_px.len() - 1]);
        a[1] < 40.0 && b[0] < 60.0 && b[1] > 150.0
    });
    assert!(pie, "the 撇 runs from the top through the junction to the bottom left");
    assert!(ex.decisions.iter().any(|d| d.rule == "junction_pairs"));
}

#[test]
fn long_hook_turning_back_is_joined() {
    // 子's 竖钩: the hook is 0.4 of its vertical, longer than 0.3 of the median piece, but it
    // turns back sharply from the vertical and ends in a free tip: one stroke, hook last.
    let img = draw(200, 220, &[(110.0, 20.0, 110.0, 140.0, 7.0), (110.0, 140.0, 75.0, 112.0, 6.0)]);
    let ex = extract_image(&img, &ExtractionConfig::default()).unwrap();
    assert_eq!(ex.strokes.len(), 1, "{:#?}", ex.decisions.iter().map(|d| &d.text).collect::<Vec<_>>());
    let s = &ex.strokes[0];
    let (a, b) = (s.points_px[0], s.points_px[s.points_px.len() - 1]);
    assert!(a[1] < 40.0, "starts at the top: {a:?}");
    assert!(b[0] < 90.0 && b[1] < 130.0, "ends at the hook tip: {b:?}");
    assert!(ex.decisions.iter().any(|d| d.rule == "join_hook"));
}

#[test]
fn a_flat_diagonal_starts_at_a_clearly_thicker_end_only() {
    use crate::strokes::connect::forward_piece;
    // Rising to the right by about 19° (a 横 on paper turned anticlockwise, or a 提).
    let (left, right) = ([20.0, 100.0], [60.0, 86.0]);
    // A 横's end knob, 1.3× its start: still written left to right.
    assert!(forward_piece(left, right, 4.0, 5.2));
    assert!(!forward_piece(right, left, 5.2, 4.0));
    // A flat 撇: pressed at the top right (2.5×), tapering to the bottom left.
    assert!(!forward_piece(left, right, 2.0, 5.0));
    assert!(forward_piece(right, left, 5.0, 2.0));
    // A 提: pressed at the bottom left, rising: left to right.
    assert!(forward_piece(left, right, 5.0, 2.0));
}

#[test]
fn a_long_steep_diagonal_much_wider_at_its_foot_is_a_ti_written_upwards() {
    use crate::strokes::connect::{PieceRule, piece_direction};
    // 氵's third stroke: from (48, 210) up to (88, 120), about 66°, 98 px.
    let (foot, top) = ([48.0, 210.0], [88.0, 120.0]);
    // 2.9× wider at the foot: a 提, from the foot up, whichever way it was traced.
    assert!(piece_direction(foot, top, 16.0, 5.5).0);
    assert!(!piece_direction(top, foot, 5.5, 16.0).0);
    assert!(matches!(piece_direction(foot, top, 16.0, 5.5).1, PieceRule::SteepTi { .. }));
    // The same line tapering to its foot, or only 1.5× wider there: a 撇, from the top down.
    assert_eq!(piece_direction(top, foot, 12.0, 5.0), (true, PieceRule::TopDownLeftRight));
    assert_eq!(piece_direction(foot, top, 7.5, 5.0), (false, PieceRule::TopDownLeftRight));
    // Short (杀's lower 撇, 39 px, blunt at its foot) or nearly vertical: still a 撇 / 竖.
    let (s_foot, s_top) = ([60.0, 198.0], [80.0, 165.0]);
    assert!(!piece_direction(s_foot, s_top, 16.0, 7.5).0);
    let (v_foot, v_top) = ([100.0, 210.0], [110.0, 110.0]);
    assert!(!piece_direction(v_foot, v_top, 16.0, 5.0).0);
}

#[test]
fn a_nearly_flat_diagonal_much_wider_at_its_right_end_is_a_flat_pie() {
    use crate::strokes::connect::{PieceRule, piece_direction, stroke_piece_direction};
    // 夭's flat 撇: from (80, 44) right up to (165, 27), about 11°.
    let (left, right) = ([80.0, 44.0], [165.0, 27.0]);
    // 2.5× and 7.2 px wider at the right end: written from the right, however it was traced.
    assert!(!stroke_piece_direction(left, right, 4.7, 11.9).0);
    assert!(stroke_piece_direction(right, left, 11.9, 4.7).0);
    assert!(matches!(stroke_piece_direction(right, left, 11.9, 4.7).1, PieceRule::FlatPie { .. }));
    // 6.7 px wider is not enough; and the joins read it as the paper does: left to right.
    assert!(stroke_piece_direction(left, right, 4.7, 11.4).0);
    assert!(piece_direction(left, right, 4.7, 11.9).0);
    // A 横's end knob (2.1×, 5.5 px) and thin ends (5×, but 4 px apart) stay left to right.
    assert!(stroke_piece_direction(left, right, 5.1, 10.6).0);
    assert!(stroke_piece_direction(left, right, 1.0, 5.0).0);
    // Flatter than 8.5°: a 横, whatever its widths.
    let flat_right = [165.0, 35.0];
    assert!(stroke_piece_direction(left, flat_right, 4.0, 13.0).0);
}

#[test]
fn enclosure_roof_is_no_column_cut() {
    // 广: a 撇 hangs from the left end of the roof 横 and a vertical stands inside, apart from
    // the 撇. The 撇 is not a column of its own: the roof is written first, then the 撇, then
    // what it encloses.
    let img = draw(
        220,
        220,
        &[
            (60.0, 50.0, 190.0, 50.0, 7.0),
            (60.0, 50.0, 58.0, 120.0, 7.0),
            (58.0, 120.0, 25.0, 200.0, 7.0),
            (125.0, 85.0, 125.0, 190.0, 7.0),
        ],
    );
    let ex = extract_image(&img, &ExtractionConfig::default()).unwrap();
    let texts = ex.decisions.iter().map(|d| &d.text).collect::<Vec<_>>();
    assert_eq!(ex.strokes.len(), 3, "{texts:#?}");
    let first = &ex.strokes[0].points_px;
    assert!(
        first[first.len() - 1][0] > 170.0 && first[first.len() - 1][1] < 70.0,
        "the roof first: {texts:#?}"
    );
    let side = &ex.strokes[1].points_px;
    assert!(side[side.len() - 1][0] < 40.0 && side[side.len() - 1][1] > 180.0, "then the 撇: {texts:#?}");
    assert!(ex.strokes[2].points_px[0][0] > 110.0, "then what it encloses: {texts:#?}");
}

#[test]
fn a_thick_45_degree_stroke_meeting_a_horizontal_is_kept() {
    let img = draw(220, 220, &[(30.0, 90.0, 190.0, 90.0, 8.0), (110.0, 90.0, 30.0, 170.0, 8.0)]);
    let cfg = ExtractionConfig::default();
    // The skeleton keeps the diagonal to its far end (plain Zhang-Suen left a stub).
    let g = crate::glyph::prepare(&img, &cfg).unwrap();
    let lowest = (0..g.skeleton.height as i32)
        .rev()
        .find(|&y| (0..g.skeleton.width as i32).any(|x| g.skeleton.get(x, y)))
        .unwrap();
    let far = g.image_from_work.apply([0.0, f64::from(lowest)])[1];
    assert!(far > 160.0, "the skeleton ends at image y = {far}");
    let ex = extract_image(&img, &cfg).unwrap();
    assert_eq!(ex.strokes.len(), 2, "{:#?}", ex.decisions.iter().map(|d| &d.text).collect::<Vec<_>>());
}

#[test]
fn a_short_sharp_turn_at_a_line_end_stays_part_of_the_stroke() {
    // A vertical with the brush's entry tick at its top (20 px, turning 60°): one stroke.
    let img = draw(200, 220, &[(100.0, 50.0, 100.0, 190.0, 8.0), (100.0, 50.0, 83.0, 40.0, 7.0)]);
    let ex = extract_image(&img, &ExtractionConfig::default()).unwrap();
    assert_eq!(ex.strokes.len(), 1, "{:#?}", ex.decisions.iter().map(|d| &d.text).collect::<Vec<_>>());
    assert!(ex.decisions.iter().all(|d| d.rule != "corner_split"));
}

#[test]
fn only_a_straight_down_piece_after_a_pie_is_rejected() {
    use super::connect::pie_then_down;
    // 撇 then straight down: rejected; 撇 then right (撇折, 么) or down-right (撇点, 女): allowed.
    assert!(pie_then_down([-40.0, 40.0], [0.0, 50.0]));
    assert!(pie_then_down([-60.0, 30.0], [-10.0, 50.0]));
    assert!(!pie_then_down([-40.0, 40.0], [50.0, 0.0]));
    assert!(!pie_then_down([-40.0, 40.0], [30.0, 30.0]));
    // A steep 撇 (under about 27° off vertical) going on down is a 竖撇 traced on, not a 撇.
    assert!(!pie_then_down([-10.0, 50.0], [0.0, 50.0]));
    // A vertical then a 撇 (竖撇) is the other way round.
    assert!(!pie_then_down([0.0, 50.0], [-40.0, 40.0]));
}

#[test]
fn shu_ti_turns_down_then_up_to_the_right() {
    use super::connect::down_then_rise;
    assert!(down_then_rise([0.0, 50.0], [40.0, -50.0]));
    assert!(down_then_rise([10.0, 50.0], [50.0, -15.0]));
    // Down then flat right (竖折), down then up to the left, right then up: not a 竖提.
    assert!(!down_then_rise([0.0, 50.0], [50.0, 0.0]));
    assert!(!down_then_rise([0.0, 50.0], [-40.0, -50.0]));
    assert!(!down_then_rise([50.0, 0.0], [40.0, -50.0]));
}

#[test]
fn offset_verticals_at_a_horizontal_are_two_strokes() {
    // 蚩: 山's middle 竖 ends on the long 横 and 虫's 竖 starts under it, a stroke width to the
    // side. Parallel, but their lines pass too far apart to be one stroke running through.
    let segs = |dx: f64| {
        [
            (20.0, 100.0, 180.0, 100.0, 7.0),
            (90.0, 20.0, 90.0, 100.0, 7.0),
            (90.0 + dx, 100.0, 90.0 + dx, 180.0, 7.0),
        ]
    };
    let ex = extract_image(&draw(200, 200, &segs(16.0)), &ExtractionConfig::default()).unwrap();
    let texts: Vec<_> = ex.decisions.iter().map(|d| &d.text).collect();
    assert_eq!(ex.strokes.len(), 3, "{texts:#?}");
    // In line, they are one 竖 crossing the 横 (十).
    let ex = extract_image(&draw(200, 200, &segs(0.0)), &ExtractionConfig::default()).unwrap();
    assert_eq!(ex.strokes.len(), 2);
}

#[test]
fn branch_offset_is_the_mean_distance_between_the_lines() {
    use super::trace::branch_offset;
    // Two branches leaving up and down, 6 px apart sideways.
    assert!((branch_offset([0.0, 0.0], [0.0, -1.0], [6.0, 2.0], [0.0, 1.0]) - 6.0).abs() < 1e-9);
    assert!(branch_offset([0.0, 0.0], [0.0, -1.0], [0.0, 4.0], [0.0, 1.0]).abs() < 1e-9);
}

/// Mean distance of the points `p` to the polyline `q`, px.
fn mean_distance(p: &[[f64; 2]], q: &[[f64; 2]]) -> f64 {
    let seg = |a: [f64; 2], b: [f64; 2], x: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = (dx * dx + dy * dy).max(1e-12);
        let t = (((x[0] - a[0]) * dx + (x[1] - a[1]) * dy) / l2).clamp(0.0, 1.0);
        dist(x, [a[0] + t * dx, a[1] + t * dy])
    };
    let d: f64 =
        p.iter().map(|&x| q.windows(2).map(|w| seg(w[0], w[1], x)).fold(f64::INFINITY, f64::min)).sum();
    d / p.len().max(1) as f64
}

#[test]
fn a_rotated_glyph_gives_the_upright_strokes_in_its_own_frame() {
    use super::reference::{demo_char, render_char_rotated, rotate_px};
    let cfg = ExtractionConfig::default();
    let up =
        extract_image(&DynamicImage::ImageLuma8(render_char_rotated(&demo_char(), 256, 0.0)), &cfg).unwrap();
    let img = render_char_rotated(&demo_char(), 256, -8.0);
    let ex = extract_image(&DynamicImage::ImageLuma8(img.clone()), &cfg).unwrap();
    let d = &ex.decisions[0];
    assert_eq!((d.stage, d.rule.as_str()), (Stage::Prepare, "deskew"), "{}", d.text);
    assert_eq!(up.decisions[0].rule, "skew");
    assert_eq!(ex.strokes.len(), up.strokes.len());
    for (s, u) in ex.strokes.iter().zip(&up.strokes) {
        // The upright stroke turned as the image was: the same line, the same direction.
        let turned = rotate_px(&u.points_px, 256, -8.0);
        let m = mean_distance(&s.points_px, &turned);
        assert!(m < 2.0, "mean distance {m:.2} px");
        assert!(dist(s.points_px[0], turned[0]) < 6.0, "{:?} vs {:?}", s.points_px[0], turned[0]);
        assert_eq!(s.kind, u.kind);
    }
    // The --json points are input image px: on the input's ink.
    let doc = ex.to_json();
    let (mut on, mut all) = (0, 0);
    for s in doc["strokes"].as_array().unwrap() {
        for p in s["points"].as_array().unwrap() {
            let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
            all += 1;
            on += (img.get_pixel(x.floor() as u32, y.floor() as u32)[0] < 128) as usize;
        }
    }
    assert!(on as f64 > 0.98 * all as f64, "{on}/{all} points on ink");
}

#[test]
fn a_small_glyph_is_smoothed_and_says_so() {
    // A 十 whose ink box is 104 px is scaled up 2.5× to the work size: smoothed, one
    // decision; drawn four times larger, it is not.
    let cfg = ExtractionConfig::default();
    let small = draw(128, 128, &[(14.0, 64.0, 114.0, 64.0, 2.5), (64.0, 14.0, 64.0, 114.0, 2.5)]);
    let g = crate::glyph::prepare(&small, &cfg).expect("small 十");
    assert!(
        g.smoothed_scale.is_some_and(|s| s < crate::glyph::smooth::SMOOTH_MAX_SCALE),
        "{:?}",
        g.smoothed_scale
    );
    let ex = extract_image(&small, &cfg).expect("small 十");
    let d: Vec<_> = ex.decisions.iter().filter(|d| d.rule == "smooth_small").collect();
    assert_eq!(d.len(), 1, "{:?}", ex.decisions.iter().map(|d| &d.rule).collect::<Vec<_>>());
    assert_eq!(d[0].stage, Stage::Prepare);
    assert!(d[0].text.to_string().contains("ink box 104 px"), "{}", d[0].text);
    assert_eq!(ex.strokes.len(), 2);
    let large = draw(512, 512, &[(56.0, 256.0, 456.0, 256.0, 10.0), (256.0, 56.0, 256.0, 456.0, 10.0)]);
    assert_eq!(crate::glyph::prepare(&large, &cfg).expect("large 十").smoothed_scale, None);
    let ex = extract_image(&large, &cfg).expect("large 十");
    assert!(ex.decisions.iter().all(|d| d.rule != "smooth_small"));
}

#[test]
fn resample_step_measures_the_length_as_polyline_length_does() {
    // Its cumulative sum is the same additions in the same order: the point count it picks is
    // the one `polyline_length` gives, bit for bit, on random polylines (steps chosen near a
    // rounding boundary as well as anywhere).
    let mut rng = fastrand::Rng::with_seed(14);
    for _ in 0..500 {
        let n = rng.usize(2..40);
        let p: Vec<[f64; 2]> = (0..n).map(|_| [rng.f64() * 200.0, rng.f64() * 200.0]).collect();
        let vals: Vec<f64> = (0..n).map(|_| rng.f64() * 9.0).collect();
        let len = polyline_length(&p);
        for step in [0.5 + rng.f64() * 5.0, len / (rng.usize(1..30) as f64 + 0.5)] {
            let (q, w) = resample_step(&p, &vals, step);
            let want = ((len / step).round() as usize).max(1) + 1;
            assert_eq!((q.len(), w.len()), (want, want), "len {len} step {step}");
            // The ends are interpolated at arc 0 and at the length: kept to within rounding.
            assert!(dist(q[0], p[0]) < 1e-9 && dist(q[want - 1], p[n - 1]) < 1e-9);
        }
    }
}

#[test]
fn dot_across_a_ti_tip_is_kept_as_its_own_stroke() {
    // 虫's last two strokes drawn thick: a 提 rising to the right, thinner towards its tip, and
    // a 点 laid across that tip from the upper left to the lower right. Each half of the 点 is
    // shorter than the spur limit at the junction; pruning either would let the 提 run on into
    // the other half (graph::SkeletonGraph::dot_across_tip): two strokes.
    // A 横 and a 竖 above keep the glyph upright and full size.
    let img = draw(
        256,
        256,
        &[
            (40.0, 40.0, 210.0, 40.0, 3.0),
            (60.0, 70.0, 60.0, 150.0, 3.0),
            (80.0, 215.0, 150.0, 190.0, 3.0),
            (150.0, 190.0, 184.0, 177.0, 2.0),
            (182.0, 172.0, 190.0, 186.0, 2.5),
        ],
    );
    let ex = extract_image(&img, &ExtractionConfig::default()).unwrap();
    let kept = ex.decisions.iter().filter(|d| d.rule == "spur_kept_dot_across_tip").count();
    assert_eq!(kept, 1, "{:#?}", ex.decisions.iter().map(|d| d.text.as_str()).collect::<Vec<_>>());
    assert_eq!(
        ex.strokes.len(),
        4,
        "{:#?}",
        ex.decisions.iter().map(|d| d.text.as_str()).collect::<Vec<_>>()
    );
}
