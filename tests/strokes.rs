//! Stroke extraction: golden characters, bad inputs, edits (reference glyphs from
//! tests/fixtures/hanzi, Arphic Public License, ARPHICPL.TXT beside them).

use std::path::{Path, PathBuf};

use image::{DynamicImage, GrayImage, Luma};
use scribe::profile::ExtractionConfig;
use scribe::strokes::degrade::change_weight;
use scribe::strokes::edit::{Edit, EditList};
use scribe::strokes::reference::{
    RefChar, demo_glyph, jitter_rotation_deg, load_char, render_char, render_char_rotated,
};
use scribe::strokes::score::score_char;
use scribe::strokes::{BasicRef, ExtractError, Extraction, extract_file, extract_image};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hanzi")
}

/// A fixture character and its extraction, rendered at 256 px with every stroke `weight_px` px
/// thicker on each side (0: as drawn).
fn extracted(ch: char, weight_px: i32) -> (RefChar, Extraction) {
    let rc = load_char(&fixtures(), ch).unwrap();
    let img = render_char(&rc, 256);
    let img = if weight_px == 0 { img } else { change_weight(&img, weight_px) };
    let ex = extract_image(&DynamicImage::ImageLuma8(img), &ExtractionConfig::default()).unwrap();
    (rc, ex)
}

/// Extracts a fixture character rendered at 256 px and scores it against its medians.
fn golden(ch: char) -> (usize, scribe::strokes::score::CharScore) {
    let (rc, ex) = extracted(ch, 0);
    (rc.medians.len(), scored(&rc, &ex))
}

/// Scores an extraction of `rc` rendered at 256 px against its medians.
fn scored(rc: &RefChar, ex: &Extraction) -> scribe::strokes::score::CharScore {
    let pred: Vec<Vec<[f64; 2]>> = ex.strokes.iter().map(|s| s.points_px.clone()).collect();
    score_char(&pred, &rc.medians_px(256), 12.8)
}

/// `ch` as drawn logs `rule` and has all its `n` strokes found and matched (one extraction,
/// returned for further checks).
fn assert_fired_and_matched(ch: char, rule: &str, n: usize) -> Extraction {
    let (rc, ex) = extracted(ch, 0);
    assert!(ex.decisions.iter().any(|d| d.rule == rule), "{ch}: no {rule}");
    let s = scored(&rc, &ex);
    assert_eq!((rc.medians.len(), s.n_pred, s.matched), (n, n, n), "{ch}: {s:?}");
    ex
}

/// All `n` strokes of `ch` found, matched and directed right (the order is not asserted).
fn assert_strokes_found(ch: char, n: usize) {
    let (gt, s) = golden(ch);
    assert_eq!(gt, n, "fixture {ch} has {gt} strokes");
    assert_eq!((s.n_pred, s.matched, s.direction_ok), (n, n, n), "{ch}: {s:?}");
}

fn assert_golden(ch: char, n: usize) {
    let (gt, s) = golden(ch);
    assert_eq!(gt, n, "fixture {ch} has {gt} strokes");
    assert_eq!(s.n_pred, n, "{ch}: {} strokes extracted, want {n}", s.n_pred);
    assert_eq!(s.matched, n, "{ch}: {} of {n} strokes within τ", s.matched);
    assert_eq!(s.direction_ok, n, "{ch}: directions");
    assert!(s.order_exact, "{ch}: order {}/{}", s.order_ok, s.order_pairs);
}

#[test]
fn golden_shi_two_strokes() {
    assert_golden('十', 2);
}

#[test]
fn golden_zhong_four_strokes() {
    assert_golden('中', 4);
}

#[test]
fn golden_yong_five_strokes() {
    assert_golden('永', 5);
}

#[test]
fn golden_gua_stacked_tu_verticals_are_two_strokes() {
    // 圭 in 挂: the upper 土's 竖 ends on the middle 横 and the lower 土's 竖 starts under it,
    // nearly in line; the lower one's entry knob keeps them apart (trace::entry_knob).
    assert_golden('挂', 9);
}

#[test]
fn ji_mu_vertical_through_a_wide_crossing_is_one_stroke() {
    // 机's 木: the crossing and the 撇's fork merge into one wide junction, where the lower half
    // of the 竖 leaves leaning towards the 撇, out of line with the upper half by more than the
    // offset limit; their far lines run in line (trace::far_in_line), so the 竖 is one stroke and
    // its upper half is not joined to the 撇 as a 折.
    assert_strokes_found('机', 6);
    let (_, ex) = extracted('机', 0);
    assert!(ex.decisions.iter().any(|d| d.rule == "far_in_line"), "机: no far_in_line");
}

#[test]
fn shan_mu_vertical_far_in_line_is_not_an_entry_knob() {
    // 杉's 木 as drawn: the wide junction's near rays pass apart but the 竖's far lines run in
    // line (trace::far_in_line); its lower half leaves the blob wider and bent, which is the
    // junction's ink, not an entry knob, so the 竖 stays one stroke.
    assert_golden('杉', 7);
    let (_, ex) = extracted('杉', 0);
    assert!(ex.decisions.iter().any(|d| d.rule == "far_in_line"), "杉: no far_in_line");
}

#[test]
fn gua_thick_ti_through_a_split_crossing_is_one_stroke() {
    // 挂 with every stroke 1 px thicker: thinning splits the crossing of 扌's 提 and 竖 into two
    // junctions along the 竖, too far apart to merge; the 提's halves, unpaired at one each and
    // in line, are traced as one stroke through both (trace::split_crossings).
    let (rc, ex) = extracted('挂', 1);
    assert!(ex.decisions.iter().any(|d| d.rule == "split_crossing"), "no split crossing in 挂 at +1 px");
    let pred: Vec<Vec<[f64; 2]>> = ex.strokes.iter().map(|s| s.points_px.clone()).collect();
    let s = score_char(&pred, &rc.medians_px(256), 12.8);
    assert_eq!((s.n_pred, s.matched), (9, 9), "挂 at +1 px: {s:?}");
}

#[test]
fn zhu_a_stroke_end_touching_is_kept_apart_on_thick_ink_and_as_a_pie_tail_as_drawn() {
    // 逐 with every stroke 1 px thicker: the glyph measures as thick ink (strokes::build_graph
    // sets the gate), a branch narrowing into a junction the thicker pen made is paired
    // with no other (trace::TAPER_MAX_RATIO), and the count is right (ten strokes; two of them
    // are still not matched within τ). As drawn, the gate is off and only 豕's short upper
    // 撇, narrowing into its junction with the 弯钩, is kept apart from the long 撇 starting in
    // line on the other side (trace::pie_tail): one taper_touch, and ten strokes (nine, the two
    // 撇 traced as one, without it).
    let (rc, ex) = extracted('逐', 0);
    let tapers = ex.decisions.iter().filter(|d| d.rule == "taper_touch").count();
    assert_eq!(tapers, 1, "逐 as drawn");
    assert_eq!((rc.medians.len(), ex.strokes.len()), (10, 10), "逐 as drawn");
    let (rc, ex) = extracted('逐', 1);
    assert!(ex.decisions.iter().any(|d| d.rule == "taper_touch"), "逐 at +1 px: no taper_touch");
    assert_eq!((rc.medians.len(), ex.strokes.len()), (10, 10), "逐 at +1 px");
}

#[test]
fn yong_thick_heng_crossing_a_shu_runs_through_its_narrow_arm() {
    // 傭 with every stroke 2 px thicker: 肀's 横折 crosses 庸's long 竖, and the 横's short left
    // arm reads 54 % as wide where it leaves the crossing as at its own pressed start, under the
    // taper rule's 55 % (trace::TAPER_MAX_RATIO). A flat pair straight through a steep one at a
    // four-branch junction is a 横 crossing a 竖 (trace::heng_through_shu), so the 横折 is not
    // cut there: thirteen strokes, all matched.
    let (rc, ex) = extracted('傭', 2);
    assert!(
        ex.decisions.iter().any(|d| d.rule == "taper_heng_crossing"),
        "傭 at +2 px: no taper_heng_crossing"
    );
    let s = scored(&rc, &ex);
    assert_eq!((rc.medians.len(), s.n_pred, s.matched), (13, 13, 13), "傭 at +2 px: {s:?}");
}

#[test]
fn ge_thick_stacked_verticals_keep_their_entry_knob_at_a_smaller_bend() {
    // 哥: the upper 可's 竖 ends on the lower 可's 横 and the lower 竖钩 starts under it with a
    // wider entry knob, at a four-branch junction. As drawn they
    // bend 13–19° and the knob keeps them apart; 1 px thicker, the eroded pen rounds the knob
    // and they bend only 7–8°, under the usual 12° (trace::ENTRY_MIN_DEV_DEG) but over the 6°
    // counted on thick ink at a four-branch junction (trace::ENTRY_MIN_DEV_THICK_DEG): ten
    // strokes at 0, +1 and +2 px.
    for w in [0, 1, 2] {
        let (rc, ex) = extracted('哥', w);
        assert!(ex.decisions.iter().any(|d| d.rule == "entry_knob"), "哥 at {w:+} px: no entry_knob");
        assert_eq!((rc.medians.len(), ex.strokes.len()), (10, 10), "哥 at {w:+} px");
    }
}

#[test]
fn hou_turned_a_pie_onto_a_frame_is_no_frame_side() {
    // 後 turned by the benchmark's ±1° angles (seeds 0-3): a 撇 coming down onto a closed
    // part of the skeleton from above is a bridge into it, not the frame's own left side, so it
    // is not cut at its foot as one (connect::frame_foot_pie): nine strokes on every turn.
    let rc = load_char(&fixtures(), '後').unwrap();
    for seed in 0..4 {
        let deg = jitter_rotation_deg('後', 1.0, seed);
        let img = render_char_rotated(&rc, 256, deg);
        let ex = extract_image(&DynamicImage::ImageLuma8(img), &ExtractionConfig::default()).unwrap();
        assert!(!ex.decisions.iter().any(|d| d.rule == "no_join_frame_foot"), "後 turned {deg:.2}°");
        assert_eq!((rc.medians.len(), ex.strokes.len()), (9, 9), "後 turned {deg:.2}°");
    }
}

#[test]
fn zhi_a_dot_off_a_ti_tip_is_no_hook() {
    // 虫 in 蜘 turned by the benchmark's ±1° angle of seed 1: its last 点 hangs from the 提's
    // tip, short enough to be read as a hook of the 提, but no stroke hooks off a 提
    // (connect::ti_then_dot holds for hooks too): 14 strokes. (瞩 as drawn showed this first;
    // its 点 now crosses the tip, graph::SkeletonGraph::collapse_dead_end, and is kept there.)
    let rc = load_char(&fixtures(), '蜘').unwrap();
    let deg = jitter_rotation_deg('蜘', 1.0, 1);
    let img = render_char_rotated(&rc, 256, deg);
    let ex = extract_image(&DynamicImage::ImageLuma8(img), &ExtractionConfig::default()).unwrap();
    assert!(ex.decisions.iter().any(|d| d.rule == "no_join_ti_then_dot"), "蜘: no no_join_ti_then_dot");
    assert_eq!((rc.medians.len(), ex.strokes.len()), (14, 14), "蜘 turned {deg:.2}°");
    // 瞩 as drawn: 17 strokes either way.
    let (rc, ex) = extracted('瞩', 0);
    assert_eq!((rc.medians.len(), ex.strokes.len()), (17, 17), "瞩");
}

#[test]
fn xian_a_dot_ending_in_a_small_ring_is_kept_across_the_ti_tip() {
    // 糸 in 線: its third stroke, a 点, crosses the 提's tip; its lower half ends in a small
    // ring of the raw skeleton instead of a free end. That half is read to the ring's far pixel
    // and ends free there (graph::SkeletonGraph::collapse_dead_end) before the junction merge
    // can take the ring into the 提's junction, and the 点 is kept: 15 strokes, not 14.
    let (rc, ex) = extracted('線', 0);
    assert!(ex.decisions.iter().any(|d| d.rule == "dot_half_blob_ended"), "線: no dot_half_blob_ended");
    assert!(ex.decisions.iter().any(|d| d.rule == "spur_kept_dot_across_tip"), "線: 点 not kept");
    assert_eq!((rc.medians.len(), ex.strokes.len()), (15, 15), "線");
}

#[test]
fn jiang_thick_a_pie_dian_touching_the_stroke_above_is_no_box_side() {
    // 姜 1 px thicker: the top of 女's 撇点 touches 羊's bottom 横, so its 撇 hangs from another
    // stroke and runs down into the corner, and the 点 leaves it to the right past the long 撇
    // to a free tip: what `no_join_box_side` reads as a box's side and bottom (隹). The 撇
    // leans out to the left as it runs down (connect::FRAME_SHU_ZHE_MIN_LEAN), so it is no
    // box's side and the 撇点 is joined: nine strokes (ten, the 撇点 in two, without the lean).
    let (rc, ex) = extracted('姜', 1);
    assert!(ex.decisions.iter().any(|d| d.rule == "box_side_leans_out"), "姜 +1 px: no box_side_leans_out");
    assert!(!ex.decisions.iter().any(|d| d.rule == "no_join_box_side"), "姜 +1 px: kept as a box");
    assert_eq!((rc.medians.len(), ex.strokes.len()), (9, 9), "姜 +1 px");
}

#[test]
fn jiang_thin_a_light_pie_dian_corner_is_one_stroke() {
    // 姜 1 px thinner: the corner of 女's 撇点 shows less ink behind it than
    // connect::SQUARE_CORNER_MAX_BEHIND_RADII, what `no_join_square_corner` reads as two strokes
    // meeting square; but its first piece leans out to the left (a 撇) and the second runs down
    // to the right (connect::PIE_DIAN_MIN_DESCENT), a 撇点, so it is joined: nine strokes (ten,
    // the 撇点 in two, without the rule).
    let (rc, ex) = extracted('姜', -1);
    assert!(ex.decisions.iter().any(|d| d.rule == "pie_dian_corner"), "姜 -1 px: no pie_dian_corner");
    assert!(!ex.decisions.iter().any(|d| d.rule == "no_join_square_corner"), "姜 -1 px: kept square");
    assert_eq!((rc.medians.len(), ex.strokes.len()), (9, 9), "姜 -1 px");
}

#[test]
fn le_ji_thick_a_corner_knob_does_not_turn_the_heng_of_a_heng_zhe() {
    // 叻 and 机 2 px thicker: the pressed ink bulges the corner of 口's 横折 and of 几's 横折弯钩,
    // and the rising 横 running into it reads as a flat diagonal written from its thicker end
    // there, against the piece that leaves the corner downwards: kept apart, one stroke too
    // many. On thick ink such a flat piece is read by its shape at a corner
    // (`corner_knob_direction`): five and six strokes.
    for (ch, n) in [('叻', 5), ('机', 6)] {
        let (rc, ex) = extracted(ch, 2);
        assert!(
            ex.decisions.iter().any(|d| d.rule == "corner_knob_direction"),
            "{ch} +2 px: no corner_knob_direction"
        );
        assert_eq!((rc.medians.len(), ex.strokes.len()), (n, n), "{ch} +2 px");
    }
}

#[test]
fn ci_thin_a_corner_knob_does_not_turn_the_heng_of_a_heng_zhe() {
    // 呲 1 px thinner: both ends of 口's rising top 横 lose the same px, so the ratio of its
    // end widths grows and it reads as a flat diagonal written from its thicker end at the
    // pressed 横折 corner (connect::THICK_END_RATIO), against the 竖 that leaves the corner
    // downwards: kept apart, ten strokes. Such a flat piece is read by its shape at a corner on
    // any ink (`corner_knob_direction`, once thick ink only): nine.
    let (rc, ex) = extracted('呲', -1);
    assert!(
        ex.decisions.iter().any(|d| d.rule == "corner_knob_direction"),
        "呲 -1 px: no corner_knob_direction"
    );
    assert_eq!((rc.medians.len(), ex.strokes.len()), (9, 9), "呲 -1 px");
}

#[test]
fn jun_thin_the_heel_of_a_shu_ti_corner_is_no_stroke() {
    // 钧 1 px thinner: the skeleton of 钅's 竖提 reaches farther into the corner's sharp heel,
    // 29.5 px from the junction, past the 26 px spur limit, and the 竖 ends there while the heel
    // runs on into the 提: ten strokes. A branch on the outward bisector of a sharp corner on
    // thin ink is judged on 1.5 times the limit (`spur_corner_heel`, graph::CORNER_HEEL_*):
    // pruned, the corner joined as one 竖提, nine.
    let (rc, ex) = extracted('钧', -1);
    assert!(ex.decisions.iter().any(|d| d.rule == "spur_corner_heel"), "钧 -1 px: no spur_corner_heel");
    assert_eq!((rc.medians.len(), ex.strokes.len()), (9, 9), "钧 -1 px");
}

#[test]
fn zhu_a_long_heng_wider_at_its_corner_keeps_its_direction() {
    // 燭 as drawn: a long flat piece (119 px) is wider at the corner it ends in, as drawn,
    // not from a corner's knob; it is not re-read by its shape off thick ink
    // (connect::CORNER_KNOB_MAX_LEN_PX): seventeen strokes (sixteen, two of them joined as one,
    // without the limit).
    let (rc, ex) = extracted('燭', 0);
    assert!(!ex.decisions.iter().any(|d| d.rule == "corner_knob_direction"), "燭: corner_knob_direction");
    assert_eq!((rc.medians.len(), ex.strokes.len()), (17, 17), "燭");
}

#[test]
fn hao_zi_thick_zi_s_shu_gou_under_its_heng_pie_runs_through_the_heng() {
    // 好 2 px and 籽 1 px thicker (fixtures from the npm data, outside the 801): 子's 竖钩 starts
    // under its 横撇's end and crosses the 横, and the thicker pen presses it 1.3–1.4 px wider
    // below the 横 than above, an entry knob by its widths and bend. Its upper branch starts
    // where the 撇 arrives from the upper right (trace::head_under_pie): no knob there, the
    // 竖钩 is one stroke, 6 and 9 strokes all matched (7 and 10 with the 竖钩 cut).
    for (ch, w, n) in [('好', 2, 6), ('籽', 1, 9)] {
        let (rc, ex) = extracted(ch, w);
        assert!(
            ex.decisions.iter().any(|d| d.rule == "knob_head_under_pie"),
            "{ch} +{w} px: no knob_head_under_pie"
        );
        let s = scored(&rc, &ex);
        assert_eq!((rc.medians.len(), s.n_pred, s.matched), (n, n, n), "{ch} +{w} px: {s:?}");
    }
}

#[test]
fn kan_mo_thick_a_pie_crossing_a_frame_corner_runs_on_through_it() {
    // 砍 2 px and 磨 1 px thicker (fixtures from the npm data, outside the 801): 石's 撇 crosses
    // 口's top-left corner and the thicker pen merges its two crossings into one junction of
    // four branches, where the 撇's upper part runs closer in line with 口's 竖 than with its own
    // lower part, and the lower part with 口's 横. The corner is read as crossed
    // (trace::corner_crossing): the 撇 runs on through, 口's 竖 and 横折 start there, 9 and 16
    // strokes all matched (8 and 15 without).
    for (ch, w, n) in [('砍', 2, 9), ('磨', 1, 16)] {
        let (rc, ex) = extracted(ch, w);
        assert!(ex.decisions.iter().any(|d| d.rule == "corner_crossing"), "{ch} +{w} px: no corner_crossing");
        let s = scored(&rc, &ex);
        assert_eq!((rc.medians.len(), s.n_pred, s.matched), (n, n, n), "{ch} +{w} px: {s:?}");
    }
}

#[test]
fn fu_qi_thick_a_rounded_entry_knob_keeps_the_stacked_shu_apart() {
    // 赴 and 畦 1 px thicker (fixtures from the npm data, outside the 801): 土's 竖 ends on its
    // bottom 横 and the next 竖 starts under it (龰 in 赴, the lower 土 in 畦). The thicker pen
    // rounds the lower one's pressed start: it swings 11° aside and starts 0.7–1.1 px wider,
    // under both the entry bend's and the entry knob's limits, so the two were traced as one
    // 竖. Both signs together keep them apart (trace::knob_bend, `knob_bend`): 9 and 11 strokes
    // all matched (8 and 10 without).
    for (ch, n) in [('赴', 9), ('畦', 11)] {
        let (rc, ex) = extracted(ch, 1);
        assert!(ex.decisions.iter().any(|d| d.rule == "knob_bend"), "{ch} +1 px: no knob_bend");
        let s = scored(&rc, &ex);
        assert_eq!((rc.medians.len(), s.n_pred, s.matched), (n, n, n), "{ch} +1 px: {s:?}");
    }
}

#[test]
fn zhi_thick_the_heng_pie_corner_knob_is_left_out() {
    // 之 1 px thicker (fixture from the npm data, outside the 801): at the 横撇's pressed corner
    // the skeleton runs on past the turn into a knob 2.63 junction radii long, beyond the 竖提
    // foot's 2.6, so the 横 paired straight through into the knob and the 撇 was a stroke of its
    // own. The knob is left out as the corner's foot (trace::corner_knob_foot,
    // `corner_knob_foot`) and the 横撇 is one stroke: 3 strokes all matched (4, 2 matched,
    // without).
    let (rc, ex) = extracted('之', 1);
    assert!(ex.decisions.iter().any(|d| d.rule == "corner_knob_foot"), "之 +1 px: no corner_knob_foot");
    let s = scored(&rc, &ex);
    assert_eq!((rc.medians.len(), s.n_pred, s.matched), (3, 3, 3), "之 +1 px: {s:?}");
}

#[test]
fn dan_yao_at_128_px_no_rounded_entry_knob_off_a_heng_or_under_a_free_head() {
    // At 128 px the upsampled widths and bends pass knob_bend's limits at two real crossings:
    // 担's 提 crossing its 竖钩 (not a 横: trace::heng_crossing) and a 竖 in 耀 whose upper
    // branch runs up to a free end (its own head over the 横: trace::upper_from_junction).
    // Neither is kept apart: 8 and 20 strokes (9 and 21 without the two guards).
    for (ch, n) in [('担', 8), ('耀', 20)] {
        let rc = load_char(&fixtures(), ch).unwrap();
        let img = render_char(&rc, 128);
        let ex = extract_image(&DynamicImage::ImageLuma8(img), &ExtractionConfig::default()).unwrap();
        assert!(!ex.decisions.iter().any(|d| d.rule == "knob_bend"), "{ch} at 128 px: knob_bend");
        assert_eq!((rc.medians.len(), ex.strokes.len()), (n, n), "{ch} at 128 px");
    }
}

#[test]
fn sui_feng_thick_a_pie_along_the_kou_side_crosses_its_corner_split() {
    // 碎 and 砜 1 px thicker (fixtures from the npm data, outside the 801): 石's 撇 runs down
    // along 口's left side past its top-left corner, leaving two junctions joined round the
    // corner node, farther apart than the square-crossing limit (26 px against 19.5 work px in
    // 碎). The limit round a corner grows with the shallow crossing angle as along a straight
    // edge (trace::split_crossings, `split_crossing_corner`): one 撇, 13 and 9 strokes all
    // matched (14 and 10 without).
    for (ch, n) in [('碎', 13), ('砜', 9)] {
        let (rc, ex) = extracted(ch, 1);
        assert!(
            ex.decisions.iter().any(|d| d.rule == "split_crossing_corner"),
            "{ch} +1 px: no split_crossing_corner"
        );
        let s = scored(&rc, &ex);
        assert_eq!((rc.medians.len(), s.n_pred, s.matched), (n, n, n), "{ch} +1 px: {s:?}");
    }
}

#[test]
fn chun_thick_a_dot_across_the_ti_tip_bends_to_a_smaller_angle() {
    // 蓴 1 px thicker: the wider ink rounds the crossing of 專's 点 over its 提's tip and bends
    // the 点's two halves to 136° (151° as drawn), under the 140° asked of clean ink; on thick
    // ink 135° is enough (graph::DASH_MIN_ANGLE_THICK_DEG) and the 点 is kept: 15 strokes, 14
    // without.
    let (rc, ex) = extracted('蓴', 1);
    assert_eq!((rc.medians.len(), ex.strokes.len()), (15, 15), "蓴 +1 px");
    let kept = ex.decisions.iter().filter(|d| d.rule == "spur_kept_dot_across_tip");
    let under = |d: &&scribe::strokes::decision::Decision| {
        d.angle_deg.is_some_and(|a| a < scribe::strokes::graph::DASH_MIN_ANGLE_DEG)
    };
    assert!(kept.clone().any(|d| under(&d)), "蓴 +1 px: no 点 kept under the clean ink's angle");
}

#[test]
fn ji_zu_thick_eroded_a_dot_across_the_ti_tip_bends_further() {
    // 紀 and 組 2 px thicker (fixtures from the npm data, outside the 801): the thick-pen rule
    // erodes the ink by 2 px before thinning, which leaves it no longer thick, yet the erosion
    // rounds the crossing of 糸's third stroke over its second 提's tip and bends the 点's
    // two halves to about 126°, under even the thick ink's 135°; on ink eroded by at least
    // graph::DASH_ERODED_MIN_PX, graph::DASH_MIN_ANGLE_ERODED_DEG is enough and the 点 is
    // kept: 9 and 11 strokes (one fewer with the 提 running on into the 点).
    for (ch, n) in [('紀', 9), ('組', 11)] {
        let (rc, ex) = extracted(ch, 2);
        assert_eq!((rc.medians.len(), ex.strokes.len()), (n, n), "{ch} +2 px");
        let eroded = |d: &&scribe::strokes::decision::Decision| {
            d.rule == "spur_kept_dot_across_tip"
                && d.angle_deg.is_some_and(|a| a < scribe::strokes::graph::DASH_MIN_ANGLE_THICK_DEG)
                && d.text.as_str().contains("eroded")
        };
        assert!(ex.decisions.iter().any(|d| eroded(&d)), "{ch} +2 px: no 点 kept on eroded ink");
    }
}

#[test]
fn kui_de_thick_kou_corner_rounded_into_its_bottom_heng_splits() {
    // 喟 and 嘚 2 px thicker (fixtures from the npm data, outside the 801): the skeleton rounds
    // 口's bottom-right corner, the 横折's 竖 into the bottom 横, to 58–59° over the wide
    // span, under a rounded corner's limit, and the 横折 ran on round it into the 横. No
    // stroke runs down and then flat to the left without rising (graph::down_then_left): split
    // there, every stroke found.
    for (ch, n) in [('喟', 12), ('嘚', 14)] {
        let (rc, ex) = extracted(ch, 2);
        assert!(
            ex.decisions.iter().any(|d| d.rule == "down_then_left_split"
                && d.angle_deg.is_some_and(|a| a > scribe::strokes::graph::DOWN_THEN_LEFT_TURN_DEG)),
            "{ch} +2 px: no down_then_left_split"
        );
        let s = scored(&rc, &ex);
        assert_eq!((rc.medians.len(), s.n_pred, s.matched), (n, n, n), "{ch} +2 px");
    }
}

#[test]
fn hong_thick_eroded_a_ti_turning_back_into_the_dot_is_split() {
    // 紅 2 px thicker (fixture from the npm data, outside the 801): on ink the pen rules eroded
    // by graph::DASH_ERODED_MIN_PX, 糸's second 提 rises and its free end turns back up-left
    // into the upper half of the 点 laid across its tip, within graph's serif zone, with no
    // junction left; split there (graph::TIP_TURN_MIN_DEG), 紅 counts all its 9 strokes (8
    // with the 点 run into the 提).
    let (rc, ex) = extracted('紅', 2);
    let turn = |d: &&scribe::strokes::decision::Decision| {
        d.rule == "tip_turn_split"
            && d.angle_deg.is_some_and(|a| a >= scribe::strokes::graph::TIP_TURN_MIN_DEG)
    };
    assert!(ex.decisions.iter().any(|d| turn(&d)), "紅 +2 px: no tip turn split");
    let s = scored(&rc, &ex);
    assert_eq!((rc.medians.len(), ex.strokes.len(), s.matched), (9, 9, 9), "紅 +2 px");
}

#[test]
fn jiu_liu_thick_a_ti_takes_no_hook_back_up_left() {
    // 糾 and 留 2 px thicker (fixtures from the npm data, outside the 801): 糾's 点 laid across
    // its second 提's tip is cut off the 提 (tip_turn_split) and 留's 点 leaves the tip of its
    // 竖提 back up-left; each was joined to the 提 as its hook. A piece rising to the right up
    // to connect::TI_BACK_MAX_RISE_DEG and joined at its other end takes no hook back up-left:
    // 8 and 10 strokes, all matched (7 and 9 with the hook joined).
    for (ch, n) in [('糾', 8), ('留', 10)] {
        let (rc, ex) = extracted(ch, 2);
        assert!(ex.decisions.iter().any(|d| d.rule == "no_hook_back_off_ti"), "{ch} +2 px: no refused hook");
        let s = scored(&rc, &ex);
        assert_eq!((rc.medians.len(), ex.strokes.len(), s.matched), (n, n, n), "{ch} +2 px");
    }
}

#[test]
fn chun_sha_a_short_straight_dash_across_the_ti_tip_is_a_dot() {
    // 純 and 紗 (fixtures from the npm data, outside the 801): 纟's lower 点 crosses the 提's
    // tip as a dash of only 2.4–2.9 stroke radii, under graph::SHORT_DASH_RADII, but it runs
    // 167–176° straight through the junction (graph::SHORT_DASH_MIN_ANGLE_DEG): kept, 10
    // strokes each (9 with the 点 pruned and the 提 running on into it).
    for ch in ['純', '紗'] {
        let (rc, ex) = extracted(ch, 0);
        let short = |d: &&scribe::strokes::decision::Decision| {
            d.rule == "spur_kept_dot_across_tip" && d.text.as_str().contains("for a dash under")
        };
        assert!(ex.decisions.iter().any(|d| short(&d)), "{ch}: no short dash kept");
        assert_eq!((rc.medians.len(), ex.strokes.len()), (10, 10), "{ch}");
    }
}

#[test]
fn luo_cai_thick_a_short_dash_across_the_ti_tip_needs_only_the_thick_angle() {
    // 絡 and 綵 1 px thicker (fixtures from the npm data, outside the 801): the wider ink's
    // median radius reads 糸's 点 across the 提's tip as a dash under graph::SHORT_DASH_RADII,
    // bent under graph::SHORT_DASH_MIN_ANGLE_DEG by the wider crossing. On thick ink a short
    // dash needs only graph::DASH_MIN_ANGLE_THICK_DEG: the 点 is kept and every stroke counted
    // (one fewer with the 点 pruned and the 提 running on into it).
    for ch in ['絡', '綵'] {
        let (rc, ex) = extracted(ch, 1);
        let bent = |d: &&scribe::strokes::decision::Decision| {
            d.rule == "spur_kept_dot_across_tip"
                && d.angle_deg.is_some_and(|a| a < scribe::strokes::graph::SHORT_DASH_MIN_ANGLE_DEG)
        };
        assert!(ex.decisions.iter().any(|d| bent(&d)), "{ch} +1 px: no bent 点 kept");
        assert_eq!(ex.strokes.len(), rc.medians.len(), "{ch} +1 px");
    }
}

#[test]
fn peng_a_short_bent_dash_past_a_crossing_is_pruned() {
    // 椪 (fixture from the npm data, outside the 801): a spur and a free branch past a crossing
    // make a dash of 2.8 stroke radii bent to 141°, under graph::SHORT_DASH_MIN_ANGLE_DEG for a
    // dash that short: not a 点, the spur is pruned: 12 strokes (13 with it kept).
    let (rc, ex) = extracted('椪', 0);
    assert_eq!((rc.medians.len(), ex.strokes.len()), (12, 12), "椪");
}

#[test]
fn ding_kong_the_heng_gou_takes_its_hook_past_the_pressed_corner_knob() {
    // 定 and 空 (fixtures from the npm data, outside the 801): 宀's 横钩 forks at its pressed
    // corner into a short knob running on to the corner's point and the hook leaving down-left.
    // The 横 takes the hook and the knob is no stroke (connect::heng_gou::KNOB_MAX_RATIO): 8 strokes
    // each, all matched (9 with the hook a stroke of its own).
    for ch in ['定', '空'] {
        assert_fired_and_matched(ch, "heng_gou_knob", 8);
    }
}

#[test]
fn qu_light_shu_zhe_corner_of_ma_turns_down_again() {
    // 驱 (fixture from the npm data, outside the 801): the narrow 马's 竖折折钩 turns from its
    // short 竖 to the 横 at a corner as light as two strokes meeting square (1.2 radii of ink
    // behind it), but the 横 runs on past the 横折's foot and turns down again, which a box's
    // bottom does not (connect::ZHE_ZHE_MIN_DROP_RADII): one stroke, 7 in all, all matched (8
    // with the 竖 a stroke of its own).
    assert_fired_and_matched('驱', "zhe_zhe_corner", 7);
}

#[test]
fn jiu_the_pie_on_niao_s_top_left_corner_is_a_stroke_of_its_own() {
    // 鸠 (fixture from the npm data, outside the 801): 鸟's short 撇 ends on the corner where
    // its 横折钩 and 竖折折钩 start, 28° off the 竖 (under the usual 35° the tracer's pairing
    // keeps a 撇 and a 竖 apart from): at a frame's top-left corner it keeps them apart from
    // 20° (trace::PIE_ON_CORNER_MIN_TURN_DEG), and the connection joins the 撇 with neither
    // the 竖 nor the 横 (connect::pie_onto_frame_corner): 7 strokes, all matched (6 with the 撇
    // run on into the 竖, or turned into the 横 as a 撇折).
    let ex = assert_fired_and_matched('鸠', "no_join_pie_on_frame_corner", 7);
    assert!(
        ex.decisions.iter().any(|d| d.rule == "pie_then_down_pair" && d.angle_deg.is_some_and(|a| a < 35.0)),
        "鸠: no pie_then_down_pair under the usual 35°"
    );
}

#[test]
fn wan_the_heng_gou_knob_folding_back_from_the_hook_tip_is_no_stroke() {
    // 完 (fixture from the npm data, outside the 801): 宀's 横钩 does not fork at its pressed
    // corner; the skeleton drops from the 横's corner down the hook to its tip and folds back
    // there (about 178°) into the knob, up and on to the right to a free tip. The knob's two
    // pieces are the corner, not strokes (connect::heng_gou::FOLD_MAX_DEG): 7 strokes, all matched (9
    // with the knob's two pieces strokes of their own).
    assert_fired_and_matched('完', "heng_gou_fold", 7);
}

#[test]
fn han_shou_thick_the_heng_gou_stub_dipping_into_the_corner_takes_the_hook() {
    // 罕 and 守 (fixtures from the npm data, outside the 801) 2 px thicker: 冖/宀's 横 dips
    // into its pressed corner and the skeleton splits the dip off as a stub of about 10 px,
    // too steep alone for the 横钩's shoulder, before forking into the knob and the hook. The
    // stub is read across its corner with the 横 (connect::heng_gou::KNOB_STUB_MAX_RATIO): the knob is no
    // stroke, 7 and 6 strokes all matched (8 and 7 with the knob a stroke of its own).
    for (ch, n) in [('罕', 7), ('守', 6)] {
        let (rc, ex) = extracted(ch, 2);
        assert!(ex.decisions.iter().any(|d| d.rule == "heng_gou_knob"), "{ch}: no heng_gou_knob");
        let pred: Vec<Vec<[f64; 2]>> = ex.strokes.iter().map(|s| s.points_px.clone()).collect();
        let s = score_char(&pred, &rc.medians_px(256), 12.8);
        assert_eq!((rc.medians.len(), s.n_pred, s.matched), (n, n, n), "{ch} at +2 px: {s:?}");
    }
}

#[test]
fn shan_at_128_px_a_dot_kept_with_its_blob_stays_kept() {
    // 繕 at 128 px: 糸's 点 crosses the 提's tip and its far half ends in a small blob, shrunk
    // to a free end when the 点 is first kept. The pruning reads the junction again on its next
    // pass, where the shrunk half's chain reads differently; the 点 stays kept (it was pruned
    // there, and the 提 ran on into it): 18 strokes.
    let rc = load_char(&fixtures(), '繕').unwrap();
    let img = render_char(&rc, 128);
    let ex = extract_image(&DynamicImage::ImageLuma8(img), &ExtractionConfig::default()).unwrap();
    assert!(ex.decisions.iter().any(|d| d.rule == "dot_half_blob_ended"), "繕: no dot_half_blob_ended");
    assert_eq!((rc.medians.len(), ex.strokes.len()), (18, 18), "繕 at 128 px");
}

#[test]
fn golden_gua_ti_thick_below_the_crossing_is_one_stroke() {
    // 掛: 扌's 提 is much thicker at its start below the 竖钩 than at its tip above, and the
    // pairing leaves its halves unpaired (an entry knob); in line, rising right to two free
    // ends, they are one 提 (connect::ti_halves), and all eleven strokes are found in order.
    assert_golden('掛', 11);
}

#[test]
fn wa_stacked_tu_verticals_swinging_aside_are_two_strokes() {
    // 圭 in 洼: the lower 土's 竖 starts a little left of the upper one's foot and its skeleton
    // swings over to it under the middle 横, with no wider entry knob; the bend on the lower
    // side only keeps them apart (trace::entry_bend). All nine strokes found and matched.
    let (gt, s) = golden('洼');
    assert_eq!(gt, 9);
    assert_eq!((s.n_pred, s.matched), (9, 9), "洼: {s:?}");
}

#[test]
fn golden_sui_shan_right_vertical_is_no_hook() {
    // 山 in 岁: the right 竖 meets the end of the 竖折's 横 and is short enough to be a hook,
    // but no hook rises straight up off a 横 (connect::flat_then_up): three strokes.
    assert_golden('岁', 6);
}

#[test]
fn golden_gou_si_dot_is_no_hook() {
    // 厶 in 构: the dot touches the end of the 撇折's rising piece and is short enough to be
    // its hook, but no hook turns back up-left off a flat piece joined at its other end.
    assert_strokes_found('构', 8);
}

#[test]
fn golden_de_pie_then_dot_is_two_strokes() {
    // 的: a 撇 and the piece running on steeply down-right from its end are two strokes
    // (connect::pie_then_steep_right).
    assert_golden('的', 8);
}

#[test]
fn golden_sao_ti_then_dot_is_two_strokes() {
    // 搔: 虫's 提 rises into the corner where its 点 hangs down-right from the tip; they are two
    // strokes (connect::ti_then_dot), and so are 公's 撇折 and 点 in 凇.
    assert_golden('搔', 12);
    assert_golden('凇', 10);
}

#[test]
fn golden_hun_shu_ti_read_from_the_chords() {
    // 昏: 氏's 竖提 turns about 139° (past the largest turn) and its skeleton bends left into
    // the corner; read from the whole pieces the 竖 runs straight down and the 提 rises right
    // to a free end: one stroke (connect "shu_ti_by_the_chords").
    assert_golden('昏', 8);
}

#[test]
fn yong_pie_takes_no_hook() {
    // 涌: the short piece leaving the foot of a 撇 back to the left, rising, at a corner is no
    // hook of it (connect::pie_then_back_left): all ten strokes found and directed right.
    assert_strokes_found('涌', 10);
}

#[test]
fn golden_liao_pie_then_down_by_the_chords() {
    // 疗: a 撇 and a piece running straight down from its end are two strokes, read from the
    // whole pieces (their joint's directions bend towards each other).
    assert_strokes_found('疗', 7);
}

#[test]
fn golden_ju_square_corner_is_two_strokes() {
    // 拘: 句's 口 turns down then right at its bottom-left corner, but the corner is square (no
    // 竖折's heavy corner, connect::SQUARE_CORNER_MAX_BEHIND_RADII): the left 竖 and the bottom
    // 横 are two strokes.
    assert_golden('拘', 8);
}

#[test]
fn golden_tun_shu_wan_gou_keeps_its_hook() {
    // 屯: the 竖弯钩's hook rises off the 弯 turning back only about 58° at the joint
    // (connect::HOOK_BACK_MIN_TURN_DEG): still the stroke's hook, not a stroke of its own.
    assert_strokes_found('屯', 4);
}

#[test]
fn golden_ze_vertical_entry_is_its_head() {
    // 则: 贝's right 竖 starts with a short pressed-in piece at the junction under the 横折;
    // it runs into the joint its own way while the 竖 leaves it, so it is the 竖's head, not
    // a hook written against it (which left it a stroke of its own).
    assert_golden('则', 6);
}

#[test]
fn golden_hua_steep_ti_after_the_vertical_is_one_stroke() {
    // 话: 讠's 横折提 ends in a 提 steep enough to read as a 撇 written into the 竖's foot; it
    // is much thicker there than at its tip, so it starts there: one stroke with the 竖.
    assert_golden('话', 8);
}

#[test]
fn golden_you_water_radical_ti_is_written_upwards() {
    // 油: 氵's third stroke rises at about 72° from a pressed foot to a thin tip; read as a steep
    // 撇 it was written top-down. All 8 strokes, their directions and the order.
    assert_golden('油', 8);
}

#[test]
fn golden_qiao_flat_pie_is_written_from_its_right_end() {
    // 喬: 夭's first stroke is a flat 撇 (about 11°), pressed at its right end and tapering to
    // the left; read left to right as a 横 its direction was wrong. Placed in the order by its
    // top-left end, it stays the first stroke.
    assert_golden('喬', 12);
}

#[test]
fn golden_kui_short_first_piece_at_a_junction_is_no_hook() {
    // 亏's 竖折折钩 leaves the second 横 with a short piece turning sharply into the middle 横;
    // it looks like a hook, but its outer end is the junction with the 横, not a free tip: the
    // stroke starts there and the real hook, at the free bottom-left tip, goes last.
    assert_golden('亏', 3);
}

#[test]
fn jian_shi_pie_runs_on_past_the_kou_corner() {
    // 石 in 碱: the 撇 crosses 口's top-left corner, where 口's 竖 leaves the junction nearly as
    // straight on from the 撇's upper part as the 撇's own lower part; further out the 撇's two
    // parts are the straighter pair (trace::OUTER_PAIR_BRANCHES), so the 撇 stays one stroke and
    // 口's 竖 another. All fourteen strokes found and matched (order 89 of 91, not asserted).
    assert_strokes_found('碱', 14);
}

#[test]
fn golden_tong_pie_over_the_kou_corner_is_one_stroke() {
    // 石 in 硐: the 撇 crosses 口's top-left corner, where 口's 竖 shares the branch below the
    // junction with the 撇 for a few pixels. That shared ink is wider than the 撇 above, which
    // the entry knob rule read as a 竖's pressed-in entry and left the 撇 in two pieces; the
    // branch ends at the next junction before its far line, so the knob is not taken
    // (trace::knob_branch_reaches, decision knob_on_shared_branch).
    assert_golden('硐', 11);
    let (_, ex) = extracted('硐', 0);
    assert!(
        ex.decisions.iter().any(|d| d.rule == "knob_on_shared_branch"),
        "硐: no knob_on_shared_branch decision"
    );
}

#[test]
fn golden_wan_shu_wan_gou_hook_by_the_chords() {
    // 碗's 㔾: the skeleton rounds the 竖弯钩's corner into its hook, which turns only 49° at the
    // joint but about 139° as whole pieces, and is longer than the paper's hook length; read
    // from the chords it turns back (connect::turns_back) and is joined as the hook.
    assert_strokes_found('碗', 13);
    let (_, ex) = extracted('碗', 0);
    assert!(
        ex.decisions.iter().any(|d| d.rule == "hook_back_by_the_chords"),
        "碗: no hook_back_by_the_chords"
    );
}

#[test]
fn golden_lian_pie_through_the_merged_crossing() {
    // 奩's 大: the 撇 crosses the 横 where thinning merged two junctions, so its halves meet the
    // crossing offset and the pairing gives neither a partner; the upper half already leans
    // left and the pair bends left as a 撇 does (connect::pie_halves): one stroke, 14 in all.
    assert_strokes_found('奩', 14);
    let (_, ex) = extracted('奩', 0);
    assert!(ex.decisions.iter().any(|d| d.rule == "pie_through_crossing"), "奩: no pie_through_crossing");
}

#[test]
fn golden_wei_pie_cuts_the_kou_corner() {
    // 硙's 石: the 撇 cuts 口's top-left corner, so thinning leaves it two T-junctions, one on
    // 口's 横 and one on its 竖, joined only round the corner node; the split crossing runs
    // straight across the corner (trace::split_crossings, `split_crossing_corner`): one 撇, all 11 strokes found.
    assert_strokes_found('硙', 11);
    let (_, ex) = extracted('硙', 0);
    assert!(ex.decisions.iter().any(|d| d.rule == "split_crossing_corner"), "硙: no split_crossing_corner");
}

#[test]
fn golden_ju_pie_stops_at_the_shi_corner() {
    // 倨's 尸: the 撇, traced up from its tip, reaches the box's top-left corner with D (summed
    // over the whole curve) within 45° of the 横, but the skeleton turns about 95° there; the
    // trace stops at the corner (trace::arrival_dir) and the 撇 and the 横折 stay two strokes.
    // All ten strokes found and matched (order 43 of 45 pairs, not asserted).
    assert_strokes_found('倨', 10);
    // The basic stroke that stopped there says why: aligned with D, not with the corner.
    let (_, ex) = extracted('倨', 0);
    let corner_stops: Vec<(f64, f64)> = ex
        .basic_strokes
        .iter()
        .filter_map(|b| match b.stop {
            scribe::strokes::StopReason::CornerTurn { d_angle_deg, local_angle_deg } => {
                Some((d_angle_deg, local_angle_deg))
            }
            _ => None,
        })
        .collect();
    assert!(!corner_stops.is_empty(), "no basic stroke of 倨 stopped at a corner turn");
    for (d, local) in corner_stops {
        assert!(d < 45.0 && local >= 45.0, "D {d}°, local {local}°");
    }
}

#[test]
fn golden_kou_frame_closed_last() {
    // The bottom-left corner closes a cycle: left side and bottom are two strokes, bottom last.
    assert_golden('口', 3);
}

#[test]
fn golden_xiao_middle_before_sides() {
    assert_golden('小', 3);
}

#[test]
fn golden_mu_left_falling_before_right_falling() {
    assert_golden('木', 4);
}

#[test]
fn golden_zai_pie_then_vertical_hook_is_two_strokes() {
    // 仔's 子: the 横撇 ends where the 竖钩 starts, a corner no compound stroke turns (a 撇 then
    // straight down). All five strokes are found and matched; the order is 9 of 10 pairs (the
    // 子's 横 crosses the 竖钩 and is written before it), so it is not asserted.
    assert_strokes_found('仔', 5);
}

#[test]
fn golden_zheng_sharp_shu_ti_is_one_stroke() {
    // 钲's 钅 ends in a 竖提 that turns up sharply (141°, past `join_max_turn_deg`); all ten
    // strokes are found and matched. The order is 43 of 45 pairs (not asserted).
    assert_strokes_found('钲', 10);
}

#[test]
fn golden_you_shu_ti_foot_is_no_stroke() {
    // 铀's 钅 ends in a 竖提 whose turn thins to a junction with a foot running on down into
    // the corner's ink (trace::corner_foot): left out, the 竖 and the 提 end at the junction
    // and are joined; without it the 竖 ran on into the foot and the 提 was a stroke of its
    // own (11 strokes, 9 matched).
    assert_golden('铀', 10);
}

#[test]
fn golden_dun_shi_radical_shu_ti_is_one_stroke() {
    // 饨's 饣: the same foot under its 竖提 (7 strokes, not 8). The order is 20 of 21 pairs
    // (not asserted).
    assert_strokes_found('饨', 7);
}

#[test]
fn golden_zhuang_nv_pie_dian_is_one_stroke() {
    // 妝's 女: the 撇点 turns down-right at the corner of the triangle it closes with the 撇 and
    // the 横; a frame's closing bottom is flat, so this corner is no frame corner and the 撇点
    // stays one stroke. All seven strokes are found and matched (order 17 of 21, not asserted).
    assert_strokes_found('妝', 7);
}

#[test]
fn golden_jiao_nv_crossed_heng_and_pie_are_two_strokes() {
    // 姣's 女: the 横 runs into the corner where the 撇 starts, but the 撇点 crossed it on the
    // way (and crosses the 撇 below): on that closed triangle a 横 and a 撇 are two strokes
    // (connect: no_join_crossed_heng_pie), not a 横撇. All nine strokes found and matched (order
    // 33 of 36 pairs, not asserted).
    assert_strokes_found('姣', 9);
}

#[test]
fn golden_jiao_zhui_box_side_and_bottom_are_two_strokes() {
    // 膲's 隹: the left 竖 hangs from the 撇 and turns at its foot into the bottom 横, which runs
    // on past the right 竖 standing on it to a free tip: a box's side and bottom (connect:
    // no_join_box_side), not a 竖折.
    assert_golden('膲', 16);
}

#[test]
fn golden_yan_jiu_box_side_and_bottom_are_two_strokes() {
    // 焰's 臼: the left 竖 starts at the corner with the short 撇, carries the inner 横 standing
    // on it and turns at its foot into the bottom 横, which ends at the corner with the right
    // side: a box's side and bottom (connect: no_join_box_corner), not a 竖折. All twelve
    // strokes found and matched (order 64 of 66 pairs, not asserted).
    assert_strokes_found('焰', 12);
}

#[test]
fn golden_heng_shu_gou_hook_off_a_short_vertical() {
    // 亨's 了: the 竖钩's 竖 is cut short by the 横撇 ending on it, and its hook, leaving the
    // foot to the left and rising, is 0.57 of what is left of the 竖 (over HOOK_BACK_RATIO):
    // still its hook (connect::SHU_GOU_RATIO), not a stroke of its own.
    assert_golden('亨', 7);
}

#[test]
fn golden_yi_gong_shu_zhe_closing_a_frame_is_one_stroke() {
    // 夷's 弓: the 竖折折钩's 竖 leans out to the left as it runs down into a corner on a closed
    // loop, and the ink there reaches two radii behind the corner (connect: frame_shu_zhe); a
    // frame's left side stands upright or leans in and was kept apart from its bottom.
    assert_golden('夷', 6);
}

#[test]
fn golden_ao_heng_running_out_of_a_loop_corner_is_one_stroke() {
    // 凹's 横折折折 runs down into a corner of a closed skeleton loop, but its last 横 runs on
    // flat through the foot of the inner 竖 to a free end (connect: shu_zhe_runs_out); a
    // frame's bottom stops at its right side and was kept apart (no_join_frame): 6 strokes.
    assert_golden('凹', 5);
}

#[test]
fn mei_mu_shu_zhe_closing_a_frame_is_one_stroke() {
    // 梅's 母: the first stroke, a 竖折 leaning left into the heavy bottom-left corner of the
    // closed frame, is one stroke (connect: frame_shu_zhe). All eleven strokes found and
    // matched (order 49 of 55 pairs, not asserted).
    assert_strokes_found('梅', 11);
}

#[test]
fn golden_jiu_two_strokes() {
    assert_golden('九', 2);
}

#[test]
fn golden_wo_seven_strokes() {
    assert_golden('我', 7);
}

#[test]
fn output_is_in_the_input_frame() {
    // The demo glyph pasted at (300, 100) into a larger page: the strokes move with it.
    let g = demo_glyph();
    let mut page = GrayImage::from_pixel(900, 600, Luma([255]));
    image::imageops::overlay(&mut page, &g, 300, 100);
    let cfg = ExtractionConfig::default();
    let a = extract_image(&DynamicImage::ImageLuma8(g.clone()), &cfg).unwrap();
    let b = extract_image(&DynamicImage::ImageLuma8(page), &cfg).unwrap();
    assert_eq!((b.image_width, b.image_height), (900, 600));
    assert_eq!(a.strokes.len(), b.strokes.len());
    let (ba, bb) = (a.bbox_px(), b.bbox_px());
    assert!((bb[0] - ba[0] - 300.0).abs() < 2.0 && (bb[1] - ba[1] - 100.0).abs() < 2.0, "{ba:?} {bb:?}");
    for s in &b.strokes {
        assert_eq!(s.points_px.len(), s.width_px.len());
        // About one point per pixel.
        let step = s.length_px() / (s.points_px.len().max(2) - 1) as f64;
        assert!(step <= 1.5, "spacing {step}");
    }
    let j = b.to_json();
    assert_eq!(j["image"]["width"], 900);
    assert!(j["strokes"][0]["points"].is_array() && j["strokes"][0]["width"].is_array());
}

#[test]
fn bad_inputs_are_errors() {
    let cfg = ExtractionConfig::default();
    let dir = tempfile::tempdir().unwrap();
    // Unreadable: missing file and garbage bytes.
    assert!(extract_file(&dir.path().join("missing.png"), &cfg).is_err());
    let junk = dir.path().join("junk.png");
    std::fs::write(&junk, b"this is not an image").unwrap();
    assert!(extract_file(&junk, &cfg).is_err());
    // Truncated PNG.
    let good = dir.path().join("good.png");
    demo_glyph().save(&good).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let cut = dir.path().join("cut.png");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    assert!(extract_file(&cut, &cfg).is_err());
    assert!(extract_file(&good, &cfg).is_ok());
    // Truncated JPEG (the decoder alone would fill the missing scan with gray).
    let jpg = dir.path().join("good.jpg");
    DynamicImage::ImageLuma8(demo_glyph()).to_rgb8().save(&jpg).unwrap();
    let bytes = std::fs::read(&jpg).unwrap();
    let cut = dir.path().join("cut.jpg");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 4]).unwrap();
    let e = extract_file(&cut, &cfg).unwrap_err();
    assert!(e.to_string().contains("truncated JPEG"), "{e}");
    assert!(extract_file(&jpg, &cfg).is_ok());
    // No ink, all ink.
    let blank = DynamicImage::ImageLuma8(GrayImage::from_pixel(64, 64, Luma([250])));
    assert!(matches!(extract_image(&blank, &cfg), Err(ExtractError::Glyph(_))));
    let ink = DynamicImage::ImageLuma8(GrayImage::from_pixel(64, 64, Luma([5])));
    let e = extract_image(&ink, &cfg).unwrap_err();
    assert!(e.to_string().contains("all ink"), "{e}");
    // Too large (checked from the header before decoding).
    let big = dir.path().join("big.png");
    GrayImage::from_pixel(300, 300, Luma([255])).save(&big).unwrap();
    let small = ExtractionConfig { max_pixels: 10_000, ..ExtractionConfig::default() };
    let e = extract_file(&big, &small).unwrap_err();
    assert!(e.to_string().contains("max_pixels"), "{e}");
    // Zero size.
    let zero = DynamicImage::ImageLuma8(GrayImage::new(0, 0));
    assert!(extract_image(&zero, &cfg).is_err());
}

#[test]
fn each_edit_and_its_undo() {
    let cfg = ExtractionConfig::default();
    let ex = extract_image(&DynamicImage::ImageLuma8(demo_glyph()), &cfg).unwrap();
    let n = ex.strokes.len();
    assert!(n >= 2);
    let s0 = ex.strokes[0].clone();
    let mid = s0.points_px[s0.points_px.len() / 2];
    let list = EditList {
        edits: vec![
            Edit::Split { stroke: 0, at_px: mid },
            Edit::Merge { first: 0, second: 1 },
            Edit::Reverse { stroke: 0 },
            Edit::Move { stroke: 0, to: n - 1 },
            Edit::Delete { stroke: n - 1 },
            Edit::Rejoin { parts: vec![BasicRef { basic: 0, reversed: false }], at: 0 },
        ],
    };
    // Prefix 0 = the automatic result (everything undone).
    assert_eq!(list.apply_prefix(&ex, 0).unwrap(), ex.strokes);
    let split = list.apply_prefix(&ex, 1).unwrap();
    assert_eq!(split.len(), n + 1);
    assert_eq!(split[0].points_px.last(), split[1].points_px.first());
    let merged = list.apply_prefix(&ex, 2).unwrap();
    assert_eq!(merged.len(), n);
    assert_eq!(merged[0].points_px.first(), s0.points_px.first());
    let rev = list.apply_prefix(&ex, 3).unwrap();
    assert_eq!(rev[0].points_px.first(), s0.points_px.last());
    let moved = list.apply_prefix(&ex, 4).unwrap();
    assert_eq!(moved[n - 1].points_px, rev[0].points_px);
    let deleted = list.apply_prefix(&ex, 5).unwrap();
    assert_eq!(deleted.len(), n - 1);
    let rejoined = list.apply(&ex).unwrap();
    assert_eq!(rejoined[0].basic, vec![BasicRef { basic: 0, reversed: false }]);
    // Undo then redo: replaying the same prefix gives the same strokes.
    assert_eq!(list.apply_prefix(&ex, 3).unwrap(), rev);
    // YAML round trip.
    let y = list.to_yaml().unwrap();
    assert_eq!(EditList::from_yaml(&y).unwrap(), list);
    // Bad indices are errors.
    let bad = EditList { edits: vec![Edit::Delete { stroke: 99 }] };
    assert!(bad.apply(&ex).is_err());
    let bad = EditList {
        edits: vec![Edit::Rejoin { parts: vec![BasicRef { basic: 999, reversed: false }], at: 0 }],
    };
    assert!(bad.apply(&ex).is_err());
}

#[test]
fn decision_log_explains_the_result() {
    let ex = extract_image(&DynamicImage::ImageLuma8(demo_glyph()), &ExtractionConfig::default()).unwrap();
    use scribe::strokes::Stage;
    for stage in [Stage::Trace, Stage::Direction, Stage::Order] {
        assert!(ex.decisions.iter().any(|d| d.stage == stage), "no {stage:?} decision");
    }
    // One ordering step per stroke; each basic stroke with its D history.
    assert_eq!(ex.decisions.iter().filter(|d| d.stage == Stage::Order).count(), ex.strokes.len());
    for b in &ex.basic_strokes {
        assert_eq!(b.d_history.len(), b.pixels.len());
    }
    let json = serde_json::to_string(&ex).unwrap();
    assert!(json.contains("d_history"));
}

/// The Kai font of the robustness row (`scribe bench strokes --font`), Debian's
/// fonts-arphic-ukai (installed by .ci/run); `SCRIBE_KAI_FONT` overrides the path.
fn kai_font() -> Option<scribe::strokes::font::GlyphFont> {
    let path = std::env::var_os("SCRIBE_KAI_FONT")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/share/fonts/truetype/arphic/ukai.ttc"));
    if !path.exists() {
        // CI installs the font: there a missing font is a failure, not a skip.
        assert!(std::env::var_os("CI").is_none(), "{} missing on CI", path.display());
        eprintln!("skipped: no Kai font at {} (apt-get install fonts-arphic-ukai)", path.display());
        return None;
    }
    Some(scribe::strokes::font::GlyphFont::open(&path, 0).unwrap())
}

#[test]
fn kai_font_glyphs_extract_in_the_reference_frame() {
    let Some(font) = kai_font() else { return };
    assert!(font.name().contains("UKai"), "{}", font.name());
    // Another design than the reference outlines (AR PL UKai), drawn where the medians are:
    // every stroke of 中 and 永 found, directed and ordered as the reference strokes.
    for (ch, n) in [('中', 4), ('永', 5)] {
        let rc = load_char(&fixtures(), ch).unwrap();
        let img = font.render(ch, 256, 0.0).unwrap();
        assert_ne!(img, render_char(&rc, 256), "{ch}: the font's glyph is not the reference outline");
        let ex = extract_image(&DynamicImage::ImageLuma8(img), &ExtractionConfig::default()).unwrap();
        let pred: Vec<Vec<[f64; 2]>> = ex.strokes.iter().map(|s| s.points_px.clone()).collect();
        let s = score_char(&pred, &rc.medians_px(256), 12.8);
        assert_eq!((s.n_pred, s.matched, s.direction_ok), (n, n, n), "{ch}: {s:?}");
        assert!(s.order_exact, "{ch}: order {}/{}", s.order_ok, s.order_pairs);
    }
    // A character the font lacks renders as nothing rather than as a blank glyph.
    assert!(font.render('\u{E000}', 256, 0.0).is_none());
}

#[test]
fn golden_cai_dot_left_by_the_ring_cut_is_kept() {
    // 採's 爫: the middle 点 thins to a tiny ring on a junction; cutting the ring left the
    // junction with no branch, and the dot was lost (graph: ring_dot keeps it). 11 strokes.
    assert_strokes_found('採', 11);
    let (_, ex) = extracted('採', 0);
    assert!(ex.decisions.iter().any(|d| d.rule == "ring_dot"), "採: no ring_dot");
}

#[test]
fn golden_jing_frame_side_stops_above_the_pie() {
    // 境's 竟: 日's left side runs straight down into the junction where its bottom leaves to the
    // corner that closes the frame, and the pairing pairs it with 儿's 撇 under it; a frame's
    // side ends at its bottom (connect::frame_foot_pie): two strokes, 14 in all.
    assert_golden('境', 14);
    let (_, ex) = extracted('境', 0);
    assert!(ex.decisions.iter().any(|d| d.rule == "no_join_frame_foot"), "境: no no_join_frame_foot");
}

#[test]
fn golden_dot_across_ti_tip_is_its_own_stroke() {
    // 締 and 蜿: the 点 of 糸 and of 虫 lies across the tip of the 提 before it; each half is
    // shorter than the spur limit at that junction, but together they run straight through it,
    // a short dash across a stroke rising into it (graph::SkeletonGraph::dot_across_tip): kept,
    // the 点 its own stroke.
    assert_strokes_found('締', 15);
    assert_strokes_found('蜿', 14);
}

/// `ch` rendered 2 px thinner on each side: all `n` strokes found and matched, the decision
/// `rule` taken.
fn assert_thin_strokes_found(ch: char, n: usize, rule: &str) {
    let (rc, ex) = extracted(ch, -2);
    assert_eq!(rc.medians.len(), n, "fixture {ch} has {} strokes", rc.medians.len());
    let pred: Vec<Vec<[f64; 2]>> = ex.strokes.iter().map(|s| s.points_px.clone()).collect();
    let s = score_char(&pred, &rc.medians_px(256), 12.8);
    assert_eq!((s.n_pred, s.matched), (n, n), "{ch} at -2 px: {s:?}");
    assert!(ex.decisions.iter().any(|d| d.rule == rule), "{ch} at -2 px: no {rule}");
}

#[test]
fn thin_zhi_frame_top_is_read_with_the_usual_pens_widths() {
    // 吱 2 px thinner (fixture from the npm data, outside the 801): 口's top rises to its corner
    // steeply enough to be a flat diagonal, and its corner end is 1.77× its start on the thin
    // ink (1.65× as drawn): read from that thick end, it would be written against the 横折's
    // direction and the corner kept apart. Its end widths read as the usual pen would draw them
    // (connect::usual_pen_pad), it runs left to right and the 横折 is one stroke: 7 in all.
    assert_thin_strokes_found('吱', 7, "thin_pen_widths");
}

#[test]
fn suo_di_a_flat_stroke_rounded_into_one_running_down_splits_at_the_corner() {
    // 所's 斤: its first 撇 runs flat to the left into the 竖撇's head, and 底's 广: its 横 ends
    // where the 撇 starts down. The skeleton rounds either corner to 50–60°, under a rounded
    // corner's limit, but no stroke steepens so (graph::left_then_down): split there.
    for ch in ['所', '底'] {
        assert_strokes_found(ch, 8);
        let (_, ex) = extracted(ch, 0);
        assert!(
            ex.decisions.iter().any(|d| d.rule == "left_then_down_split"),
            "{ch}: no left_then_down_split"
        );
    }
}

#[test]
fn jue_turned_a_thin_stroke_off_a_corner_is_no_heel() {
    // 橛 turned by the benchmark's ±1° angle of seed 0: a branch leaves a sharp corner on its
    // outward bisector, longer than the spur limit, on ink the thin-pen gate reads as thinner
    // than the usual pen, but it is a stroke of its own: barely a median radius wide a quarter
    // along, where a corner's heel is still as wide as the corner's blob
    // (graph::CORNER_HEEL_MIN_ROOT_RADII). It is not judged as a heel: 16 strokes, not 15.
    let rc = load_char(&fixtures(), '橛').unwrap();
    let deg = jitter_rotation_deg('橛', 1.0, 0);
    let img = render_char_rotated(&rc, 256, deg);
    let ex = extract_image(&DynamicImage::ImageLuma8(img), &ExtractionConfig::default()).unwrap();
    assert!(
        !ex.decisions.iter().any(|d| d.rule == "spur_corner_heel"),
        "橛 turned {deg:.2}°: spur_corner_heel"
    );
    assert_eq!((rc.medians.len(), ex.strokes.len()), (16, 16), "橛 turned {deg:.2}°");
}
