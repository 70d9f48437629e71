//! Writing order. The paper's rule is the base: strokes are taken top-to-bottom, left-to-right by
//! their start point (key `y + 0.5·x`, image px). With `order_rules` the standard rules are
//! added as constraints: a horizontal (level within the slope of a rising Kai 横) is written
//! before a steeper stroke that crosses it (十, 中, 丰, 木), and of two strokes starting at the same point the one that turns (横折 of a
//! frame, by its pieces or by its shape when the corner was traced through) comes after the
//! other (口). Constraints are resolved by a topological sort that, among
//! the strokes whose predecessors are written, takes the smallest key (a cycle falls back to the
//! key). Before all of these the character is cut into components where the strokes' extents
//! leave a gap (left before right, then top before bottom, recursively; an overlap is a gap
//! only when it is small beside the part before it, so the thin side of a box stays with the
//! box). Where no straight column cut leaves a gap, a stepped one may: groups of touching
//! strokes split into a left and a right part that do not touch, each part's centre outside
//! the other's box, the left part starting at the top (the 提 of 土 钅 虫 reaching under the
//! right part: 堵 镜 蜘). A bottom-left enclosure (辶, 廴: a narrow left column of a few strokes and a sweep
//! from its foot under the rest) is written after its inside, and a top-right dot (beside a
//! 斜钩 as in 戈, or free at the top right of the character as in 尤) goes last in its
//! component. The 斜钩 of 戈 (from the top, crossing a 横) comes after
//! the strokes starting below and left of its start that do not cross it (我 式 载 武). What a 竖折 encloses from the bottom left (匚,
//! 凵) is written before it, the right side of 凵 after it. The rules then apply
//! within a component. No column cut separates a 撇 from the 横 that starts where it starts:
//! they are the side and roof of an enclosure (广, 疒, 厂), written roof first.

use super::decision::{Decision, Stage, Text};
use super::trace::BasicStroke;
use super::{Stroke, dist};
use crate::lazy_text;
use crate::profile::ExtractionConfig;

/// A component spans at least this fraction of its group across the cut (height of a column,
/// width of a row).
pub const COMPONENT_MIN_EXTENT: f64 = 0.3;

/// Two components may overlap by this fraction of the character size and still be apart.
pub const COMPONENT_OVERLAP: f64 = 0.05;

/// ... and by at most this fraction of the extent of the part before the cut.
pub const COMPONENT_OVERLAP_OF_PART: f64 = 0.25;

/// The end of a stroke that places it in the top-to-bottom/left-to-right order: the one with
/// the smaller key y + 0.5x (input image px), usually its start. A flat 撇 written from its right
/// end (禾's first stroke) is placed by its left end, a 提 written up from its foot by its tip:
/// its start is further down the order than the stroke is.
fn key_point(s: &Stroke) -> [f64; 2] {
    let p = s.points_px.first().copied().unwrap_or([0.0, 0.0]);
    let q = s.points_px.last().copied().unwrap_or(p);
    if q[1] + 0.5 * q[0] < p[1] + 0.5 * p[0] { q } else { p }
}

fn key(s: &Stroke) -> f64 {
    let p = key_point(s);
    p[1] + 0.5 * p[0]
}

/// Mean width of a stroke, px.
fn width(s: &Stroke) -> f64 {
    if s.width_px.is_empty() { 1.0 } else { s.width_px.iter().sum::<f64>() / s.width_px.len() as f64 }
}

/// Every third point of a stroke with its index: the polyline [`crossing_in`] tests.
fn crossing_samples(s: &Stroke) -> Vec<(usize, [f64; 2])> {
    s.points_px.iter().copied().enumerate().step_by(3).collect()
}

/// Margin of the box test in [`crossing_in`], image px: segments whose boxes are farther apart
/// than this cannot pass [`seg_intersect`] (only four points collinear to within rounding
/// could, where its answer is rounding noise).
const CROSSING_BOX_MARGIN_PX: f64 = 1e-6;

/// [`crossing_in`], the boxes computed here (the tests' entry).
#[cfg(test)]
fn crossing(pa: &[(usize, [f64; 2])], pb: &[(usize, [f64; 2])]) -> Option<(usize, usize)> {
    crossing_in(pa, sample_box(pa), pb, sample_box(pb))
}

/// The box of sampled points ([`crossing_samples`]), `[x0, y0, x1, y1]` image px.
fn sample_box(p: &[(usize, [f64; 2])]) -> [f64; 4] {
    p.iter().fold(NO_BOX, |b, &(_, q)| union(b, [q[0], q[1], q[0], q[1]]))
}

/// Where the sampled strokes `pa` and `pb` ([`crossing_samples`]) cross (segment
/// intersection), with the index along each: the first crossing segment of `pa`, then of `pb`;
/// `ba` and `bb` are their boxes ([`sample_box`], computed once per stroke).
fn crossing_in(
    pa: &[(usize, [f64; 2])],
    ba: [f64; 4],
    pb: &[(usize, [f64; 2])],
    bb: [f64; 4],
) -> Option<(usize, usize)> {
    let m = CROSSING_BOX_MARGIN_PX;
    // `bb` is the box of all of `pb`: a segment of `pa` apart from it crosses none of `pb`; and
    // when all of `pa` is apart from it, so is every segment (the same test on the whole box).
    if bb[2] < ba[0] - m || bb[0] > ba[2] + m || bb[3] < ba[1] - m || bb[1] > ba[3] + m {
        return None;
    }
    for wa in pa.windows(2) {
        let (p1, p2) = (wa[0].1, wa[1].1);
        let (x0, x1) = (p1[0].min(p2[0]) - m, p1[0].max(p2[0]) + m);
        let (y0, y1) = (p1[1].min(p2[1]) - m, p1[1].max(p2[1]) + m);
        if bb[2] < x0 || bb[0] > x1 || bb[3] < y0 || bb[1] > y1 {
            continue;
        }
        for wb in pb.windows(2) {
            let (q1, q2) = (wb[0].1, wb[1].1);
            // Box test first (cheap), then the exact test.
            if (q1[0] < x0 && q2[0] < x0)
                || (q1[0] > x1 && q2[0] > x1)
                || (q1[1] < y0 && q2[1] < y0)
                || (q1[1] > y1 && q2[1] > y1)
            {
                continue;
            }
            if seg_intersect(p1, p2, q1, q2) {
                return Some((wa[0].0, wb[0].0));
            }
        }
    }
    None
}

/// [`crossing_in`] without the box test, for the equivalence test.
#[cfg(test)]
fn crossing_plain(pa: &[(usize, [f64; 2])], pb: &[(usize, [f64; 2])]) -> Option<(usize, usize)> {
    for wa in pa.windows(2) {
        for wb in pb.windows(2) {
            if seg_intersect(wa[0].1, wa[1].1, wb[0].1, wb[1].1) {
                return Some((wa[0].0, wb[0].0));
            }
        }
    }
    None
}

fn seg_intersect(p1: [f64; 2], p2: [f64; 2], q1: [f64; 2], q2: [f64; 2]) -> bool {
    let cross =
        |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let d1 = cross(q1, q2, p1);
    let d2 = cross(q1, q2, p2);
    let d3 = cross(p1, p2, q1);
    let d4 = cross(p1, p2, q2);
    // Touching at a vertex counts (traces through a junction share its centre); collinear does not.
    let degenerate = d1 == 0.0 && d2 == 0.0;
    !degenerate && (d1 * d2 <= 0.0) && (d3 * d4 <= 0.0)
}

/// Local direction of `s` around point index `i`.
fn local_dir(s: &Stroke, i: usize, reach: usize) -> [f64; 2] {
    let n = s.points_px.len();
    let a = s.points_px[i.saturating_sub(reach)];
    let b = s.points_px[(i + reach).min(n - 1)];
    [b[0] - a[0], b[1] - a[1]]
}

/// Strokes starting within this many stroke widths of each other: 撇 before 捺.
pub const PIE_NA_START_WIDTHS: f64 = 2.0;

/// Whether a stroke falls to the left (撇: Some(true)) or to the right (捺, 点: Some(false)),
/// from its start to its end; None when it is flat, vertical or rising.
fn falls(s: &Stroke) -> Option<bool> {
    let (a, b) = (s.points_px[0], s.points_px[s.points_px.len() - 1]);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    if dy <= 0.0 || dx.abs() < 0.36 * dy || dy < 0.27 * dx.abs() {
        return None;
    }
    Some(dx < 0.0)
}

/// A 横 at a crossing rises (Kai) or falls by at most this slope (|dy| / |dx|): a horizontal
/// of [`is_level`].
pub const CROSSING_LEVEL_SLOPE: f64 = 0.5;

/// Whether the direction `d` is that of a 横 at a crossing: [`CROSSING_LEVEL_SLOPE`] (Kai 横
/// rise to the right, near a junction the traced centre line more so).
fn is_level(d: [f64; 2]) -> bool {
    d[0].abs() > 0.0 && d[1].abs() < CROSSING_LEVEL_SLOPE * d[0].abs()
}

/// A horizontal crossing a 竖钩 at or below this fraction of the 竖钩's height (0 at its top, 1
/// at its lowest point) comes after it.
pub const LOW_CROSSING_DEPTH: f64 = 0.5;

/// A 竖钩 crossed by more horizontals than this is written after all of them (事 争), so the
/// lower-half exception does not apply to it.
pub const LOW_CROSSING_MAX_LEVEL: usize = 2;

/// When the horizontal `h` crossing `c` at `c`'s point `ic` is written after `c`, the rule:
/// a 竖钩 crossed by at most [`LOW_CROSSING_MAX_LEVEL`] horizontals (`c_level_crossings`)
/// first when the horizontal crosses its lower half (the 提 of 扌 and 我; the 横 across the top of
/// 寸 手 才 still comes first); a 撇 first when it crosses the horizontal of
/// a 横折弯钩 (九 丸; 力 刀, whose 横折钩 ends leftwards, keep the 横 first).
fn crossing_exception(h: &Stroke, c: &Stroke, ic: usize, c_level_crossings: usize) -> Option<&'static str> {
    if c.kind.contains('钩')
        && c_level_crossings <= LOW_CROSSING_MAX_LEVEL
        && is_down(c)
        && depth_fraction(c, ic) >= LOW_CROSSING_DEPTH
    {
        return Some("vertical_hook_before_low_crossing");
    }
    if falls(c) == Some(true) && turns(h) && ends_rightwards(h) {
        return Some("pie_before_heng_zhe_wan_gou");
    }
    None
}

/// For each stroke, how many level strokes ([`is_level`] where they cross) cross it; counted
/// for downward 钩 strokes only (the others are never asked), 0 elsewhere.
fn level_crossings(
    strokes: &[Stroke],
    samples: &[Vec<(usize, [f64; 2])>],
    sboxes: &[[f64; 4]],
    widths: &[f64],
) -> Vec<usize> {
    let mut out = vec![0; strokes.len()];
    for (k, c) in strokes.iter().enumerate() {
        if !c.kind.contains('钩') || c.points_px.len() < 2 || !is_down(c) {
            continue;
        }
        for (j, h) in strokes.iter().enumerate() {
            if j == k || h.points_px.len() < 2 {
                continue;
            }
            if let Some((ih, _)) = crossing_in(&samples[j], sboxes[j], &samples[k], sboxes[k]) {
                let reach = (1.5 * 0.5 * (widths[j] + widths[k])).max(8.0) as usize;
                if is_level(local_dir(h, ih, reach)) {
                    out[k] += 1;
                }
            }
        }
    }
    out
}

/// How far down a stroke's point `i` lies within the stroke's vertical extent (0 at its
/// highest point, 1 at its lowest).
fn depth_fraction(s: &Stroke, i: usize) -> f64 {
    let p = &s.points_px;
    let Some(&at) = p.get(i).or(p.last()) else {
        return 0.0;
    };
    let (top, bottom) =
        p.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(t, b), q| (t.min(q[1]), b.max(q[1])));
    if bottom > top { (at[1] - top) / (bottom - top) } else { 0.0 }
}

/// Whether a stroke runs mainly downwards from its start to its end.
fn is_down(s: &Stroke) -> bool {
    let (Some(a), Some(b)) = (s.points_px.first(), s.points_px.last()) else {
        return false;
    };
    b[1] - a[1] > 2.0 * (b[0] - a[0]).abs()
}

/// Whether a stroke's last tenth of points (at least 3 steps) heads right, level or rising.
fn ends_rightwards(s: &Stroke) -> bool {
    let p = &s.points_px;
    let n = p.len();
    if n < 4 {
        return false;
    }
    let k = (n / 10).max(3).min(n - 1);
    let (a, b) = (p[n - 1 - k], p[n - 1]);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    dx > 0.0 && dy < 0.5 * dx
}

fn is_flat(d: [f64; 2]) -> bool {
    d[0].abs() > 0.0 && d[1].abs() < 0.3 * d[0].abs()
}

fn interior(s: &Stroke, i: usize, margin: f64) -> bool {
    let n = s.points_px.len();
    let before = super::polyline_length(&s.points_px[..=i.min(n - 1)]);
    let after = super::polyline_length(&s.points_px[i.min(n - 1)..]);
    before > margin && after > margin
}

/// Whether a stroke's first piece is a flat horizontal followed by a turn (横折): by its
/// pieces, or by its shape ([`turns_down`]) when the corner was traced through as one piece.
fn turns(s: &Stroke) -> bool {
    s.kind.contains('折') || (s.basic.len() > 1 && s.kind != "line") || turns_down(s)
}

/// A corner counts when it stands this fraction of the chord's length off the chord.
pub const TURN_CORNER_OFFSET: f64 = 0.25;

/// Whether a stroke runs flat to the right, then turns down at a corner (the shape of a
/// 横折, the top and right side of a frame): its point farthest from the chord stands
/// [`TURN_CORNER_OFFSET`] of the chord off it, the piece before it is flat and rightwards and
/// the piece after it falls steeply.
fn turns_down(s: &Stroke) -> bool {
    let p = &s.points_px;
    let (Some(&a), Some(&b)) = (p.first(), p.last()) else {
        return false;
    };
    let chord = dist(a, b);
    if chord <= 0.0 {
        return false;
    }
    let Some((c, off_c)) = farthest_from_chord(p, a, b, chord) else {
        return false;
    };
    if off_c < TURN_CORNER_OFFSET * chord {
        return false;
    }
    let (d1, d2) = ([c[0] - a[0], c[1] - a[1]], [b[0] - c[0], b[1] - c[1]]);
    is_flat(d1) && d1[0] > 0.0 && d2[1] > 0.0 && d2[0].abs() < 0.6 * d2[1]
}

/// The point of `p` farthest from the chord `a`–`b` (of length `chord`, above 0) and its
/// distance from it, image px: the last of the farthest, as `max_by` on the distances picks,
/// each distance computed once.
fn farthest_from_chord(p: &[[f64; 2]], a: [f64; 2], b: [f64; 2], chord: f64) -> Option<([f64; 2], f64)> {
    let off = |q: [f64; 2]| ((b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0])).abs() / chord;
    let (&first, rest) = p.split_first()?;
    let mut best = (first, off(first));
    for &q in rest {
        let o = off(q);
        if best.1.total_cmp(&o) != std::cmp::Ordering::Greater {
            best = (q, o);
        }
    }
    Some(best)
}

/// The empty box (the identity of [`union`]).
const NO_BOX: [f64; 4] = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];

/// The smallest box holding boxes `a` and `b`, `[x0, y0, x1, y1]` image px.
fn union(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [a[0].min(b[0]), a[1].min(b[1]), a[2].max(b[2]), a[3].max(b[3])]
}

/// Bounding box of a stroke, `[x0, y0, x1, y1]` image px.
fn bbox(s: &Stroke) -> [f64; 4] {
    s.points_px.iter().fold(NO_BOX, |b, p| union(b, [p[0], p[1], p[0], p[1]]))
}

/// Splits `ids` along one axis (0 = x: left/right columns, 1 = y: top/bottom rows) where the
/// strokes' extents leave a gap, allowing `tol` px of overlap; the parts in writing order, or
/// None if there is no such gap.
fn cut(
    ids: &[usize],
    boxes: &[[f64; 4]],
    roof: &[Vec<bool>],
    axis: usize,
    tol: f64,
) -> Option<Vec<Vec<usize>>> {
    let mut v: Vec<usize> = ids.to_vec();
    v.sort_by(|&a, &b| boxes[a][axis].total_cmp(&boxes[b][axis]));
    let mut parts: Vec<Vec<usize>> = vec![Vec::new()];
    let mut reach = f64::NEG_INFINITY;
    let mut start = f64::NEG_INFINITY;
    for &i in &v {
        let (lo, hi) = (boxes[i][axis], boxes[i][axis + 2]);
        let cur = parts.last_mut()?;
        // Overlap is allowed only when it is small beside the part's own extent: a thin part
        // (the side of a box) overlapped by a stroke starting on it is not apart from it.
        let overlap = (reach - lo).max(0.0);
        if !cur.is_empty() && overlap <= tol && overlap <= COMPONENT_OVERLAP_OF_PART * (reach - start) {
            parts.push(vec![i]);
            reach = hi;
            start = lo;
        } else {
            if cur.is_empty() {
                start = lo;
            }
            cur.push(i);
            reach = reach.max(hi);
        }
    }
    // A 撇 starting where a 横 of the next column starts is the side of an enclosure under that
    // roof (广, 疒, 厂): no columns there.
    if axis == 0 {
        let mut k = 0;
        while k + 1 < parts.len() {
            if parts[k].iter().any(|&i| parts[k + 1].iter().any(|&j| roof[i][j])) {
                let p = parts.remove(k + 1);
                parts[k].extend(p);
            } else {
                k += 1;
            }
        }
    }
    // A part much smaller across the cut than the whole (the dots of 疒, a side stroke of a box)
    // is no component of its own: it joins its neighbour before it (or after it, if first).
    {
        let c = 1 - axis;
        let ext = |p: &[usize]| {
            let lo = p.iter().map(|&i| boxes[i][c]).fold(f64::INFINITY, f64::min);
            let hi = p.iter().map(|&i| boxes[i][c + 2]).fold(f64::NEG_INFINITY, f64::max);
            hi - lo
        };
        let full = ext(ids);
        let mut k = 0;
        while parts.len() > 1 && k < parts.len() {
            if ext(&parts[k]) < COMPONENT_MIN_EXTENT * full {
                let p = parts.remove(k);
                let into = if k == 0 { 0 } else { k - 1 };
                parts[into].extend(p);
                k = 0;
            } else {
                k += 1;
            }
        }
    }
    (parts.len() > 1).then_some(parts)
}

/// `roof[i][j]` (`widths`: each stroke's [`width`]): stroke `i` is a 撇 or 竖撇 (ending below and left of its start) that starts where the flat horizontal `j` starts, within
/// [`PIE_NA_START_WIDTHS`] stroke widths: the left side and roof of an enclosure (广, 疒, 厂).
fn roofs(strokes: &[Stroke], widths: &[f64]) -> Vec<Vec<bool>> {
    let n = strokes.len();
    let mut r = vec![vec![false; n]; n];
    for i in 0..n {
        let pi = &strokes[i].points_px;
        if pi.len() < 2 {
            continue;
        }
        // Down and to the left (a 撇 or 竖撇).
        let (dx, dy) = (pi[pi.len() - 1][0] - pi[0][0], pi[pi.len() - 1][1] - pi[0][1]);
        if dy <= 0.0 || dx > -0.1 * dy {
            continue;
        }
        for j in 0..n {
            let pj = &strokes[j].points_px;
            if i == j || pj.len() < 2 {
                continue;
            }
            let d = [pj[pj.len() - 1][0] - pj[0][0], pj[pj.len() - 1][1] - pj[0][1]];
            let w = 0.5 * (widths[i] + widths[j]);
            r[i][j] =
                is_flat(d) && d[0] > 0.0 && dist(strokes[i].points_px[0], pj[0]) < PIE_NA_START_WIDTHS * w;
        }
    }
    r
}

/// Three columns whose middle is one stroke, taller than both sides and reaching above and
/// below their centres: the middle is written first (小, 水, 承).
fn middle_first(parts: &[Vec<usize>], boxes: &[[f64; 4]]) -> bool {
    if parts.len() != 3 || parts[1].len() != 1 {
        return false;
    }
    let m = boxes[parts[1][0]];
    let ext = |p: &[usize]| p.iter().fold(NO_BOX, |a, &i| union(a, boxes[i]));
    [ext(&parts[0]), ext(&parts[2])].iter().all(|s| {
        let cy = 0.5 * (s[1] + s[3]);
        m[3] - m[1] > 1.5 * (s[3] - s[1]) && m[1] < cy && m[3] > cy
    })
}

/// The character split into components in writing order (standard rule: left before right,
/// top before bottom), recursively; each leaf is a group of stroke indices.
fn components(ids: Vec<usize>, geo: &Geometry, tol: f64, log: &mut Vec<Decision>, out: &mut Vec<Vec<usize>>) {
    let (boxes, roof) = (&geo.boxes[..], &geo.roof[..]);
    if ids.len() > 1 {
        if let Some((inside, enclosure)) = bottom_left_enclosure(&ids, geo, tol) {
            let names = |p: &[usize]| p.iter().map(|i| format!("S{i}")).collect::<Vec<_>>();
            log.push(Decision::new(
                Stage::Order,
                "enclosure_last",
                names(&enclosure),
                format!(
                    "a bottom-left enclosure (辶, 廴: a narrow left column and a sweep under the rest) \
                     is written after its inside: {} | {}",
                    names(&inside).join(" "),
                    names(&enclosure).join(" ")
                ),
            ));
            components(inside, geo, tol, log, out);
            out.push(enclosure);
            return;
        }
        let axes =
            [(0, "left_before_right", "columns, left first"), (1, "top_before_bottom", "rows, top first")];
        for (axis, rule, what) in axes {
            if let Some(parts) = cut(&ids, boxes, roof, axis, tol) {
                let groups = parts.clone();
                let names = move || {
                    let names: Vec<String> = groups
                        .iter()
                        .map(|p| p.iter().map(|i| format!("S{i}")).collect::<Vec<_>>().join(" "))
                        .collect();
                    names.join(" | ")
                };
                log.push(Decision::new(Stage::Order, rule, ids.iter().map(|i| format!("S{i}")).collect(), {
                    let n_parts = parts.len();
                    lazy_text!("{n_parts} components apart ({what}): {}", names())
                }));
                let mut parts = parts;
                if axis == 0 && middle_first(&parts, boxes) {
                    log.push(Decision::new(
                        Stage::Order,
                        "middle_before_sides",
                        parts[1].iter().map(|i| format!("S{i}")).collect(),
                        "a tall middle stroke between two sides: the middle first (小, 水)".to_string(),
                    ));
                    parts.swap(0, 1);
                }
                for p in parts {
                    components(p, geo, tol, log, out);
                }
                return;
            }
            if axis == 0
                && let Some(parts) = stepped_cut(&ids, geo)
            {
                let names: Vec<String> = parts
                    .iter()
                    .map(|p| p.iter().map(|i| format!("S{i}")).collect::<Vec<_>>().join(" "))
                    .collect();
                log.push(Decision::new(
                    Stage::Order,
                    "left_before_right_stepped",
                    ids.iter().map(|i| format!("S{i}")).collect(),
                    lazy_text!(
                        "2 components apart by a stepped cut (no stroke of one touches the other, each \
                         centre outside the other's box), left first: {}",
                        names.join(" | ")
                    ),
                ));
                for p in parts {
                    components(p, geo, tol, log, out);
                }
                return;
            }
        }
    }
    out.push(ids);
}

/// The corner of a 竖折 that encloses from the bottom left (匚, 凵: 区, 凶, 巨): the stroke
/// falls steeply at least 3 widths, then runs level to the right at least 3 widths; None for
/// other shapes. The strokes inside it (standard rule: inside before the bottom-left
/// enclosure) are written before it, and a 竖 ending at its end (the right side of 凵) after it.
/// (Taken only for a stroke joined at a sharp 折: with the round 竖弯 too, 84 characters
/// fired for +62/−28 pairs, against 57 for +56/−6.)
fn l_corner(s: &Stroke) -> Option<[f64; 2]> {
    let p = &s.points_px;
    let (&a, &b) = (p.first()?, p.last()?);
    let chord = dist(a, b);
    if chord <= 0.0 {
        return None;
    }
    let (c, off_c) = farthest_from_chord(p, a, b, chord)?;
    if off_c < TURN_CORNER_OFFSET * chord {
        return None;
    }
    let (d1, d2) = ([c[0] - a[0], c[1] - a[1]], [b[0] - c[0], b[1] - c[1]]);
    let w = width(s);
    let steep = d1[1] > 3.0 * w && d1[0].abs() < 0.5 * d1[1];
    (steep && is_level(d2) && d2[0] > 3.0 * w).then_some(c)
}

/// A dot is at most this fraction of its component's size long.
pub const DOT_MAX_FRACTION: f64 = 0.2;

/// The top-right dots in a component of at least three strokes (standard rule: the dot at the
/// top right goes last, 戈, 我, 武, 成, 尤, 求, 甫): short strokes falling steeply to the right
/// whose centre lies in the right 40 % and the top 35 % of the component's box, and either
/// right of the start of a 斜钩 ([`slants_right_under`]: the dot of 戈) or free-standing (no
/// other stroke's box within a stroke width) in the right 30 % and the top 30 % of the whole
/// character. (Any top-right dot of a component lost more than it won: the short strokes at
/// the right of small components are of many kinds.)
fn top_right_dots(ids: &[usize], boxes: &[[f64; 4]], strokes: &[Stroke]) -> Vec<usize> {
    if ids.len() < 3 {
        return Vec::new();
    }
    let g = ids.iter().fold(NO_BOX, |a, &i| union(a, boxes[i]));
    let all = boxes.iter().fold(NO_BOX, |a, &b| union(a, b));
    let (w, h) = (g[2] - g[0], g[3] - g[1]);
    ids.iter()
        .copied()
        .filter(|&i| {
            let p = &strokes[i].points_px;
            let (Some(&a), Some(&b)) = (p.first(), p.last()) else {
                return false;
            };
            let c = [0.5 * (boxes[i][0] + boxes[i][2]), 0.5 * (boxes[i][1] + boxes[i][3])];
            strokes[i].length_px() <= DOT_MAX_FRACTION * w.max(h)
                && b[0] > a[0]
                && b[1] > a[1]
                && !is_flat([b[0] - a[0], b[1] - a[1]])
                && c[0] >= g[0] + 0.6 * w
                && c[1] <= g[1] + 0.35 * h
                && (ids.iter().any(|&j| slants_right_under(&strokes[j], c, h))
                    || (c[0] >= all[0] + 0.7 * (all[2] - all[0])
                        && c[1] <= all[1] + 0.3 * (all[3] - all[1])
                        && ids.iter().all(|&j| {
                            let m = width(&strokes[i]);
                            j == i
                                || boxes[j][0] > boxes[i][2] + m
                                || boxes[j][2] < boxes[i][0] - m
                                || boxes[j][1] > boxes[i][3] + m
                                || boxes[j][3] < boxes[i][1] - m
                        })))
        })
        .collect()
}

/// Whether `s` is a 斜钩 (a long stroke falling to the right, at least half the component
/// height `h` tall) that starts left of the point `c` and ends below it: `c` is the place of
/// the dot of 戈.
fn slants_right_under(s: &Stroke, c: [f64; 2], h: f64) -> bool {
    let (Some(&a), Some(&b)) = (s.points_px.first(), s.points_px.last()) else {
        return false;
    };
    b[1] - a[1] >= 0.5 * h && b[0] - a[0] >= 0.3 * (b[1] - a[1]) && a[0] < c[0] && b[1] > c[1]
}

/// The 斜钩 of 戈 (standard rule: it is written after the strokes at its left, 我 找 式 成 载
/// 武): a stroke falling to the right from near the top of the character, at least
/// [`SLANT_HOOK_MIN_HEIGHT`] of its height tall, that crosses a level 横 (the 横 of 戈),
/// comes after every stroke starting below its start and left of it (with its box centre left
/// of it too) that does not cross it; the 撇 crossing it and the dot come after it.
fn slant_hook_after_its_left(
    strokes: &[Stroke],
    samples: &[Vec<(usize, [f64; 2])>],
    sboxes: &[[f64; 4]],
    boxes: &[[f64; 4]],
    before: &mut [Vec<(usize, &'static str)>],
) {
    let all = boxes.iter().fold(NO_BOX, |a, &b| union(a, b));
    let h = all[3] - all[1];
    for k in 0..strokes.len() {
        let p = &strokes[k].points_px;
        let (Some(&a), Some(&b)) = (p.first(), p.last()) else {
            continue;
        };
        let w = width(&strokes[k]);
        let slants = b[1] - a[1] >= SLANT_HOOK_MIN_HEIGHT * h
            && b[0] - a[0] >= 0.3 * (b[1] - a[1])
            && a[1] <= all[1] + 0.25 * h
            && !is_flat([p[p.len().min(6) - 1][0] - a[0], p[p.len().min(6) - 1][1] - a[1]]);
        if !slants {
            continue;
        }
        let crosses = |j: usize| crossing_in(&samples[k], sboxes[k], &samples[j], sboxes[j]);
        let ge = (0..strokes.len()).any(|j| {
            j != k
                && crosses(j)
                    .is_some_and(|(_, ij)| is_level(local_dir(&strokes[j], ij, (1.5 * w).max(8.0) as usize)))
        });
        if !ge {
            continue;
        }
        for j in 0..strokes.len() {
            let q = &strokes[j].points_px;
            if j == k || q.len() < 2 {
                continue;
            }
            let cx = 0.5 * (boxes[j][0] + boxes[j][2]);
            if q[0][0] < a[0] && cx < a[0] && q[0][1] > a[1] + w && crosses(j).is_none() {
                before[k].push((j, "slant_hook_after_its_left"));
            }
        }
    }
}

/// The 斜钩 of [`slant_hook_after_its_left`] is at least this fraction of the character's
/// height tall.
pub const SLANT_HOOK_MIN_HEIGHT: f64 = 0.5;

/// What [`components`] needs of each stroke: its box, its start and end (image px), and
/// [`roofs`].
struct Geometry {
    boxes: Vec<[f64; 4]>,
    ends: Vec<([f64; 2], [f64; 2])>,
    roof: Vec<Vec<bool>>,
    /// `touch[i][j]`: strokes `i` and `j` come within [`TOUCH_WIDTHS`] stroke widths
    /// ([`touching`]).
    touch: Vec<Vec<bool>>,
}

/// Two strokes touch when their centre lines come within this many mean stroke widths.
pub const TOUCH_WIDTHS: f64 = 1.0;

/// Whether the sampled strokes `pa` and `pb` ([`crossing_samples`]) come within `margin` px
/// (with `boxes` their boxes, tested first; `scratch`: a buffer for the points of `pb` near `pa`).
fn touching(
    pa: &[(usize, [f64; 2])],
    pb: &[(usize, [f64; 2])],
    ba: [f64; 4],
    bb: [f64; 4],
    margin: f64,
    scratch: &mut Vec<[f64; 2]>,
) -> bool {
    if ba[2] + margin < bb[0] || bb[2] + margin < ba[0] || ba[3] + margin < bb[1] || bb[3] + margin < ba[1] {
        return false;
    }
    let m2 = margin * margin;
    // Only the points of each near the box of the other can be near the other.
    let near = |q: &[f64; 2], b: [f64; 4]| {
        q[0] >= b[0] - margin && q[0] <= b[2] + margin && q[1] >= b[1] - margin && q[1] <= b[3] + margin
    };
    scratch.clear();
    scratch.extend(pb.iter().map(|&(_, q)| q).filter(|q| near(q, ba)));
    let qb = &scratch[..];
    pa.iter()
        .map(|&(_, q)| q)
        .filter(|q| near(q, bb))
        .any(|p| qb.iter().any(|q| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) <= m2))
}

/// The left part of a stepped cut starts in this top fraction of the group's height (a left
/// component reaches the top: 土 钅 口; the 横撇 of 永 beside its 竖钩 starts halfway down).
/// (0.3 / 0.25 / 0.2: order 0.959 / 0.959 / 0.960 all, 0.958 / 0.961 / 0.961 held-out; without
/// it 0.956 / 0.955 and 永 broke.)
pub const STEPPED_LEFT_TOP: f64 = 0.2;

/// A stepped column cut (standard rule: left before right) for a left part whose strokes reach
/// under or over the right part (the 提 of 土, 钅, 虫 under the right part's strokes, the 撇
/// of a right part reaching left under the left part), where no straight cut leaves a gap: the
/// strokes are grouped by touching ([`TOUCH_WIDTHS`]), the groups sorted by the centre of
/// their box across, and the first split into a left and a right part is taken where no
/// stroke of one part touches the other, the centre of each part's box lies outside the
/// other's box, each part spans at least [`COMPONENT_MIN_EXTENT`] of the height and the left
/// part starts in the top [`STEPPED_LEFT_TOP`] of it. (A stacked
/// pair like 吕 is no such split: each centre lies inside the other's box.)
fn stepped_cut(ids: &[usize], geo: &Geometry) -> Option<Vec<Vec<usize>>> {
    if ids.len() < 2 {
        return None;
    }
    // Touching groups (union-find over `ids`).
    let mut root: Vec<usize> = (0..ids.len()).collect();
    fn find(root: &mut [usize], mut k: usize) -> usize {
        while root[k] != k {
            root[k] = root[root[k]];
            k = root[k];
        }
        k
    }
    for a in 0..ids.len() {
        for b in a + 1..ids.len() {
            if geo.touch[ids[a]][ids[b]] {
                let (ra, rb) = (find(&mut root, a), find(&mut root, b));
                root[ra] = rb;
            }
        }
    }
    let mut groups: Vec<(f64, Vec<usize>)> = Vec::new();
    let mut slot = vec![usize::MAX; ids.len()];
    for (k, &i) in ids.iter().enumerate() {
        let r = find(&mut root, k);
        if slot[r] == usize::MAX {
            slot[r] = groups.len();
            groups.push((0.0, Vec::new()));
        }
        groups[slot[r]].1.push(i);
    }
    if groups.len() < 2 {
        return None;
    }
    let ext = |p: &[usize]| p.iter().fold(NO_BOX, |a, &i| union(a, geo.boxes[i]));
    for g in &mut groups {
        let b = ext(&g.1);
        g.0 = 0.5 * (b[0] + b[2]);
    }
    groups.sort_by(|a, b| a.0.total_cmp(&b.0));
    let all = ext(ids);
    let h = all[3] - all[1];
    for k in 1..groups.len() {
        let left: Vec<usize> = groups[..k].iter().flat_map(|g| g.1.iter().copied()).collect();
        let right: Vec<usize> = groups[k..].iter().flat_map(|g| g.1.iter().copied()).collect();
        let (l, r) = (ext(&left), ext(&right));
        let apart = 0.5 * (l[0] + l[2]) < r[0] && 0.5 * (r[0] + r[2]) > l[2];
        let tall = l[3] - l[1] >= COMPONENT_MIN_EXTENT * h && r[3] - r[1] >= COMPONENT_MIN_EXTENT * h;
        let top = l[1] <= all[1] + STEPPED_LEFT_TOP * h;
        if apart && tall && top {
            return Some(vec![left, right]);
        }
    }
    None
}

/// The left column of a bottom-left enclosure has at most this many strokes (辶: 点, 横折折撇
/// and in the traditional form one more 点; 廴: 横折折撇).
pub const ENCLOSURE_MAX_COLUMN_STROKES: usize = 3;

/// A bottom-left enclosure (辶, 廴) in `ids`: a sweep (the 捺 that starts at the left and runs
/// along the bottom to the right, under at least [`ENCLOSURE_SWEEP_SPAN`] of the width) and a
/// narrow left column of at most [`ENCLOSURE_MAX_COLUMN_STROKES`] strokes, apart from the
/// rest (the inside) as a column cut, which the sweep runs under. Returns (inside, enclosure).
fn bottom_left_enclosure(ids: &[usize], geo: &Geometry, tol: f64) -> Option<(Vec<usize>, Vec<usize>)> {
    if ids.len() < 3 {
        return None;
    }
    let all = ids.iter().fold(NO_BOX, |a, &i| union(a, geo.boxes[i]));
    let (w, h) = (all[2] - all[0], all[3] - all[1]);
    let sweep = ids.iter().copied().find(|&i| {
        let (a, b) = geo.ends[i];
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        dx >= ENCLOSURE_SWEEP_SPAN * w
            && dy.abs() < dx
            && a[0] <= all[0] + 0.3 * w
            && b[1] >= all[3] - 0.25 * h
            && geo.boxes[i][1] >= all[1] + 0.5 * h
    })?;
    let rest: Vec<usize> = ids.iter().copied().filter(|&i| i != sweep).collect();
    let parts = cut(&rest, &geo.boxes, &geo.roof, 0, tol)?;
    let column = &parts[0];
    let cb = column.iter().fold(NO_BOX, |a, &i| union(a, geo.boxes[i]));
    let inside: Vec<usize> = parts[1..].iter().flatten().copied().collect();
    let ib = inside.iter().fold(NO_BOX, |a, &i| union(a, geo.boxes[i]));
    let (a, b) = geo.ends[sweep];
    let fits = column.len() <= ENCLOSURE_MAX_COLUMN_STROKES
        && a[0] <= 0.5 * (cb[0] + cb[2])
        && a[1] >= 0.5 * (cb[1] + cb[3])
        && cb[2] < ib[0]
        && cb[2] - cb[0] > 0.12 * w
        && cb[2] - cb[0] < 0.4 * w
        && cb[3] - cb[1] > 0.4 * h
        && a[0] <= ib[0] + tol
        && b[0] >= 0.5 * (ib[0] + ib[2])
        && ib[3] <= geo.boxes[sweep][3] + tol;
    fits.then(|| {
        let mut enclosure = column.clone();
        enclosure.push(sweep);
        (inside, enclosure)
    })
}

/// The sweep of a bottom-left enclosure spans at least this fraction of the group's width.
pub const ENCLOSURE_SWEEP_SPAN: f64 = 0.5;

/// Orders the strokes for writing; records each placement.
pub fn order(
    strokes: Vec<Stroke>,
    _basics: &[BasicStroke],
    cfg: &ExtractionConfig,
    log: &mut Vec<Decision>,
) -> Vec<Stroke> {
    let n = strokes.len();
    // before[i] = strokes that must come before i, with the rule.
    let mut before: Vec<Vec<(usize, &'static str)>> = vec![Vec::new(); n];
    // Computed once for the rules and the components.
    let samples: Vec<Vec<(usize, [f64; 2])>> =
        if cfg.order_rules { strokes.iter().map(crossing_samples).collect() } else { Vec::new() };
    let sboxes: Vec<[f64; 4]> = samples.iter().map(|p| sample_box(p)).collect();
    let widths: Vec<f64> = strokes.iter().map(width).collect();
    let boxes: Vec<[f64; 4]> = strokes.iter().map(bbox).collect();
    let level_crossed =
        if cfg.order_rules { level_crossings(&strokes, &samples, &sboxes, &widths) } else { vec![0; n] };
    if cfg.order_rules {
        for i in 0..n {
            for j in 0..n {
                if i >= j {
                    continue;
                }
                let (a, b) = (&strokes[i], &strokes[j]);
                if a.points_px.len() < 2 || b.points_px.len() < 2 {
                    continue;
                }
                let w = 0.5 * (widths[i] + widths[j]);
                let (sa, sb) = (a.points_px[0], b.points_px[0]);
                if dist(sa, sb) < PIE_NA_START_WIDTHS * w {
                    match (falls(a), falls(b)) {
                        (Some(true), Some(false)) => {
                            before[j].push((i, "left_falling_before_right_falling"));
                            continue;
                        }
                        (Some(false), Some(true)) => {
                            before[i].push((j, "left_falling_before_right_falling"));
                            continue;
                        }
                        _ => {}
                    }
                }
                if let Some((ia, ib)) = crossing_in(&samples[i], sboxes[i], &samples[j], sboxes[j]) {
                    let reach = (1.5 * w).max(8.0) as usize;
                    let da = local_dir(a, ia, reach);
                    let db = local_dir(b, ib, reach);
                    let (fa, fb) = (is_level(da), is_level(db));
                    if fa && !fb && interior(b, ib, w) && interior(a, ia, 0.5 * w) {
                        match crossing_exception(a, b, ib, level_crossed[j]) {
                            Some(rule) => before[i].push((j, rule)),
                            None => before[j].push((i, "horizontal_before_crossing")),
                        }
                        continue;
                    } else if fb && !fa && interior(a, ia, w) && interior(b, ib, 0.5 * w) {
                        match crossing_exception(b, a, ia, level_crossed[i]) {
                            Some(rule) => before[j].push((i, rule)),
                            None => before[i].push((j, "horizontal_before_crossing")),
                        }
                        continue;
                    }
                }
                if dist(sa, sb) < 1.5 * w {
                    match (turns(a), turns(b)) {
                        (true, false) => before[i].push((j, "frame_side_before_turn")),
                        (false, true) => before[j].push((i, "frame_side_before_turn")),
                        _ => {}
                    }
                }
            }
        }
        for k in 0..n {
            // A sharp 折 only: a round 竖弯(钩) (尢 of 尴) encloses what is written after it.
            if !strokes[k].kind.contains('折') {
                continue;
            }
            let Some(corner) = l_corner(&strokes[k]) else {
                continue;
            };
            let p = &strokes[k].points_px;
            let (a, e) = (p[0], p[p.len() - 1]);
            let w = widths[k];
            for j in 0..n {
                if j == k || strokes[j].points_px.len() < 2 {
                    continue;
                }
                let b = boxes[j];
                let q = &strokes[j].points_px;
                let cy = 0.5 * (b[1] + b[3]);
                if b[0] >= corner[0] - w && b[2] <= e[0] + w && cy > a[1] && b[3] < corner[1] - 0.5 * w {
                    before[k].push((j, "inside_before_bottom_left_corner"));
                } else if dist(q[q.len() - 1], e) < 1.5 * w && q[q.len() - 1][1] - q[0][1] > 2.0 * w {
                    before[j].push((k, "inside_before_bottom_left_corner"));
                }
            }
        }
        slant_hook_after_its_left(&strokes, &samples, &sboxes, &boxes, &mut before);
    }
    let keys: Vec<f64> = strokes.iter().map(key).collect();
    // Components first (each stroke's group rank), then the rules and the key within a group.
    let mut rank = vec![0usize; n];
    // Strokes written last within their group.
    let mut last = vec![false; n];
    if cfg.order_rules && n > 1 {
        let ext = boxes.iter().fold(NO_BOX, |a, &b| union(a, b));
        let size = (ext[2] - ext[0]).max(ext[3] - ext[1]).max(1.0);
        let mut groups = Vec::new();
        let ends = strokes
            .iter()
            .map(|s| match (s.points_px.first(), s.points_px.last()) {
                (Some(&a), Some(&b)) => (a, b),
                _ => ([0.0, 0.0], [0.0, 0.0]),
            })
            .collect();
        let mut touch = vec![vec![false; n]; n];
        let mut scratch = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let m = TOUCH_WIDTHS * 0.5 * (widths[i] + widths[j]);
                let t = touching(&samples[i], &samples[j], boxes[i], boxes[j], m, &mut scratch);
                touch[i][j] = t;
                touch[j][i] = t;
            }
        }
        let geo = Geometry { boxes, ends, roof: roofs(&strokes, &widths), touch };
        components((0..n).collect(), &geo, COMPONENT_OVERLAP * size, log, &mut groups);
        for (g, ids) in groups.iter().enumerate() {
            for &i in ids {
                rank[i] = g;
            }
        }
        for ids in &groups {
            for i in top_right_dots(ids, &geo.boxes, &strokes) {
                last[i] = true;
                log.push(Decision::new(
                    Stage::Order,
                    "top_right_dot_last",
                    vec![format!("S{i}")],
                    lazy_text!("S{i} is the dot at the top right of its component (beside a 斜钩, 戈 我 武, or free at the top right of the character, 尤 求): it goes last there"),
                ));
            }
        }
        // A rule between two components gives way to the component order.
        for i in 0..n {
            before[i].retain(|&(p, _)| rank[p] == rank[i]);
        }
    }
    let cmp = |a: &usize, b: &usize| {
        rank[*a].cmp(&rank[*b]).then(last[*a].cmp(&last[*b])).then(keys[*a].total_cmp(&keys[*b]))
    };
    let mut done = vec![false; n];
    let mut out_idx = Vec::with_capacity(n);
    for step in 0..n {
        let ready = (0..n).filter(|&i| !done[i] && before[i].iter().all(|&(p, _)| done[p]));
        let pick = ready.min_by(cmp);
        let (i, forced) = match pick {
            Some(i) => (i, false),
            None => {
                let Some(i) = (0..n).filter(|&i| !done[i]).min_by(cmp) else {
                    break;
                };
                (i, true)
            }
        };
        done[i] = true;
        out_idx.push(i);
        let p0 = strokes[i].points_px.first().copied().unwrap_or([0.0, 0.0]);
        let kp = key_point(&strokes[i]);
        let by = if kp == p0 { "its start" } else { "its end (key y + 0.5x below its start's)" };
        let (after, is_last, key) = (before[i].clone(), last[i], keys[i]);
        let rule = if forced {
            "order_cycle"
        } else if is_last {
            "top_right_dot_last"
        } else if after.is_empty() {
            "top_down_left_right"
        } else {
            "order_rules"
        };
        let text = Text::lazy(move || {
            let rules: Vec<String> = after.iter().map(|&(p, r)| format!("after S{p} ({r})")).collect();
            if is_last && !forced {
                format!(
                    "#{}: S{i}, the dot at the top right of its component after the rest of it{}",
                    step + 1,
                    if rules.is_empty() { String::new() } else { format!(" ({})", rules.join(", ")) }
                )
            } else if forced {
                format!(
                    "#{}: S{i}, the top-left-most left (rules in a cycle, key y + 0.5x = {:.0})",
                    step + 1,
                    key
                )
            } else if rules.is_empty() {
                format!(
                    "#{}: S{i}, top-to-bottom/left-to-right by {by} ({:.0}, {:.0})",
                    step + 1,
                    kp[0],
                    kp[1]
                )
            } else {
                format!("#{}: S{i}, {} then by {by} ({:.0}, {:.0})", step + 1, rules.join(", "), kp[0], kp[1])
            }
        });
        log.push(Decision::new(Stage::Order, rule, vec![format!("S{i}")], text).at(p0));
    }
    let mut slots: Vec<Option<Stroke>> = strokes.into_iter().map(Some).collect();
    out_idx.into_iter().filter_map(|i| slots[i].take()).collect()
}

#[cfg(test)]
mod crossing_tests {
    use super::*;

    #[test]
    fn the_farthest_point_is_the_one_max_by_picks() {
        let mut rng = fastrand::Rng::with_seed(17);
        for k in 0..5000 {
            // On a half-pixel grid, so that ties are common.
            let mut g = || (2.0 * 40.0 * rng.f64()).round() / 2.0;
            let p: Vec<[f64; 2]> = (0..k % 25).map(|_| [g(), g()]).collect();
            let (a, b) = ([g(), g()], [g(), g()]);
            let chord = dist(a, b);
            if chord <= 0.0 {
                continue;
            }
            let off =
                |q: [f64; 2]| ((b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0])).abs() / chord;
            let want = p.iter().max_by(|x, y| off(**x).total_cmp(&off(**y))).map(|&c| (c, off(c)));
            assert_eq!(
                farthest_from_chord(&p, a, b, chord).map(|(c, o)| (c, o.to_bits())),
                want.map(|(c, o)| (c, o.to_bits()))
            );
        }
    }

    /// The box test never changes the answer: random walks (some collinear, axis-aligned, on
    /// a half-pixel grid or anywhere) against the plain all-pairs test.
    #[test]
    fn box_test_keeps_every_crossing() {
        let mut rng = fastrand::Rng::with_seed(5);
        let walk = |rng: &mut fastrand::Rng, grid: bool| -> Vec<(usize, [f64; 2])> {
            let n = rng.usize(0..30);
            let mut p = [rng.f64() * 40.0, rng.f64() * 40.0];
            let step = [rng.f64() * 4.0 - 2.0, rng.f64() * 4.0 - 2.0];
            (0..n)
                .map(|i| {
                    if rng.u8(..4) == 0 {
                        p = [p[0] + rng.f64() * 6.0 - 3.0, p[1] + rng.f64() * 6.0 - 3.0];
                    } else {
                        p = [p[0] + step[0], p[1] + step[1]];
                    }
                    if grid {
                        p = [(2.0 * p[0]).round() / 2.0, (2.0 * p[1]).round() / 2.0];
                    }
                    (3 * i, p)
                })
                .collect()
        };
        let mut found = 0;
        for k in 0..20_000 {
            let grid = k % 2 == 0;
            let (a, b) = (walk(&mut rng, grid), walk(&mut rng, grid));
            let got = crossing(&a, &b);
            assert_eq!(got, crossing_plain(&a, &b), "{a:?} {b:?}");
            found += got.is_some() as usize;
        }
        assert!(found > 1000, "the test must see crossings ({found})");
    }
}

#[cfg(test)]
mod rule_tests {
    use super::*;

    /// A stroke along the polyline `corners` (image px), one point per pixel or so, 6 px wide.
    pub(super) fn stroke(corners: &[[f64; 2]]) -> Stroke {
        let mut points = vec![corners[0]];
        for w in corners.windows(2) {
            let n = dist(w[0], w[1]).ceil().max(1.0) as usize;
            for k in 1..=n {
                let t = k as f64 / n as f64;
                points.push([w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])]);
            }
        }
        let width_px = vec![6.0; points.len()];
        Stroke { points_px: points, width_px, basic: Vec::new(), kind: "line".to_string() }
    }

    /// The order of `strokes` as input indices, with the decisions.
    pub(super) fn order_of(strokes: &[Stroke]) -> (Vec<usize>, Vec<Decision>) {
        let mut log = Vec::new();
        let out = order(strokes.to_vec(), &[], &ExtractionConfig::default(), &mut log);
        let idx = out.iter().filter_map(|s| strokes.iter().position(|t| t == s)).collect();
        (idx, log)
    }

    /// 口 whose 横折 was traced as one piece (kind `line`): the left side first, then the
    /// 横折 that starts where it starts, then the closing bottom.
    #[test]
    fn traced_through_frame_corner_comes_after_the_side() {
        let s = [
            stroke(&[[10.0, 10.0], [60.0, 10.0], [60.0, 60.0]]),
            stroke(&[[10.0, 10.0], [10.0, 60.0]]),
            stroke(&[[10.0, 60.0], [60.0, 60.0]]),
        ];
        assert!(turns_down(&s[0]) && !turns_down(&s[1]) && !turns_down(&s[2]));
        // A 竖钩 and a 撇 do not turn down from a flat start.
        assert!(!turns_down(&stroke(&[[10.0, 10.0], [10.0, 60.0], [2.0, 52.0]])));
        assert!(!turns_down(&stroke(&[[40.0, 10.0], [35.0, 40.0], [10.0, 60.0]])));
        let (idx, log) = order_of(&s);
        assert_eq!(idx, vec![1, 0, 2]);
        assert!(log.iter().any(|d| d.rule == "order_rules" && d.text.contains("frame_side_before_turn")));
    }

    /// The thin left side of a box with the strokes starting on it is no column of its own
    /// (the overlap is all of its width); two real columns overlapping a little are.
    #[test]
    fn thin_side_is_not_cut_off_as_a_column() {
        let roof = vec![vec![false; 2]; 2];
        let side_and_inside = [[10.0, 10.0, 11.0, 50.0], [10.5, 20.0, 50.0, 50.0]];
        assert!(cut(&[0, 1], &side_and_inside, &roof, 0, 5.0).is_none());
        let columns = [[0.0, 0.0, 40.0, 50.0], [38.0, 0.0, 80.0, 50.0]];
        assert_eq!(cut(&[0, 1], &columns, &roof, 0, 5.0), Some(vec![vec![0], vec![1]]));
    }

    /// 辶 around an inside of a 横 and a 竖: the inside first (横 before the crossing 竖), then
    /// the 点, the 横折折撇 and the sweep under it all; a bottom 横 starting at the right of a
    /// narrow left column (亻 over the 横 of 隹) is no sweep.
    #[test]
    fn bottom_left_enclosure_is_written_after_its_inside() {
        let mut s = vec![
            stroke(&[[10.0, 10.0], [14.0, 16.0]]),
            stroke(&[[5.0, 25.0], [20.0, 25.0], [8.0, 50.0], [18.0, 58.0]]),
            stroke(&[[5.0, 62.0], [40.0, 68.0], [90.0, 72.0]]),
            stroke(&[[35.0, 20.0], [80.0, 20.0]]),
            stroke(&[[55.0, 10.0], [55.0, 55.0]]),
        ];
        let (idx, log) = order_of(&s);
        assert_eq!(idx, vec![3, 4, 0, 1, 2]);
        let d = log.iter().find(|d| d.rule == "enclosure_last").expect("the enclosure is found");
        let mut subjects = d.subjects.clone();
        subjects.sort();
        assert_eq!(subjects, ["S0", "S1", "S2"]);
        s[2] = stroke(&[[18.0, 62.0], [40.0, 68.0], [90.0, 72.0]]);
        let (idx, log) = order_of(&s);
        assert!(!log.iter().any(|d| d.rule == "enclosure_last"));
        assert_eq!(idx[..2], [0, 1]);
    }

    /// 戈: 横, 斜钩 (after the 横 it crosses), 撇, and the dot at the top right last; with a
    /// 竖 in place of the 斜钩 (and the dot not free) the dot is not moved.
    #[test]
    fn dot_of_ge_goes_last() {
        let mut s = vec![
            stroke(&[[10.0, 40.0], [80.0, 35.0]]),
            stroke(&[[35.0, 10.0], [75.0, 80.0], [80.0, 70.0]]),
            stroke(&[[60.0, 50.0], [20.0, 85.0]]),
            stroke(&[[65.0, 15.0], [72.0, 22.0]]),
        ];
        let (idx, log) = order_of(&s);
        assert_eq!(idx, vec![0, 1, 2, 3]);
        assert!(log.iter().any(|d| d.rule == "top_right_dot_last" && d.subjects == ["S3"]));
        // A 竖 in place of the 斜钩, and a 横 near enough that the dot is not free.
        s[0] = stroke(&[[10.0, 30.0], [80.0, 26.0]]);
        s[1] = stroke(&[[35.0, 10.0], [35.0, 80.0]]);
        let (_, log) = order_of(&s);
        assert!(!log.iter().any(|d| d.rule == "top_right_dot_last"));
    }

    /// 十 in Kai: the 横 rises to the right (slope 0.4); it is still written before the 竖
    /// that starts above it and crosses it. A 撇-steep stroke is no 横.
    #[test]
    fn rising_horizontal_before_the_vertical_crossing_it() {
        let s = [stroke(&[[50.0, 10.0], [50.0, 90.0]]), stroke(&[[10.0, 60.0], [90.0, 28.0]])];
        let (idx, log) = order_of(&s);
        assert_eq!(idx, vec![1, 0]);
        assert!(log.iter().any(|d| d.text.contains("after S1 (horizontal_before_crossing)")));
        assert!(is_level([80.0, -32.0]) && !is_level([80.0, -45.0]));
    }

    /// 我 / 扌: the 提 crossing the lower half of the 竖钩 comes after it; a 横 across its top
    /// (寸) still comes first.
    #[test]
    fn vertical_hook_before_the_ti_crossing_its_lower_half() {
        let mut hook = stroke(&[[60.0, 10.0], [60.0, 100.0], [50.0, 92.0]]);
        hook.kind = "钩".into();
        let ti = stroke(&[[30.0, 80.0], [90.0, 62.0]]);
        let (idx, log) = order_of(&[ti.clone(), hook.clone()]);
        assert_eq!(idx, vec![1, 0]);
        assert!(log.iter().any(|d| d.text.contains("(vertical_hook_before_low_crossing)")));
        let top = stroke(&[[30.0, 30.0], [90.0, 26.0]]);
        let (idx, _) = order_of(&[hook.clone(), top]);
        assert_eq!(idx, vec![1, 0]);
        // A plain 竖 (no hook) keeps the 横 first (十 土).
        let mut plain = hook;
        plain.kind = "line".into();
        let (idx, _) = order_of(&[plain, ti]);
        assert_eq!(idx, vec![1, 0]);
    }

    /// 事: a 竖钩 crossed by three horizontals is written after all of them, the low one too.
    #[test]
    fn vertical_hook_crossed_by_many_comes_last() {
        let mut hook = stroke(&[[60.0, 10.0], [60.0, 100.0], [50.0, 92.0]]);
        hook.kind = "钩".into();
        let hs = [30.0, 55.0, 80.0].map(|y| stroke(&[[30.0, y], [90.0, y - 4.0]]));
        let (idx, log) = order_of(&[hook, hs[0].clone(), hs[1].clone(), hs[2].clone()]);
        assert_eq!(idx, vec![1, 2, 3, 0]);
        assert!(!log.iter().any(|d| d.text.contains("vertical_hook_before_low_crossing")));
    }

    /// 九: the 撇 crossing the 横 of the 横折弯钩 comes first; the 横折钩 of 力 (ending
    /// leftwards) keeps its 横 first.
    #[test]
    fn pie_before_the_heng_zhe_wan_gou_it_crosses() {
        let pie = stroke(&[[60.0, 5.0], [55.0, 50.0], [20.0, 110.0]]);
        let mut yi =
            stroke(&[[20.0, 40.0], [80.0, 36.0], [78.0, 90.0], [86.0, 100.0], [110.0, 100.0], [112.0, 88.0]]);
        yi.kind = "折钩".into();
        let (idx, log) = order_of(&[yi, pie.clone()]);
        assert_eq!(idx, vec![1, 0]);
        assert!(log.iter().any(|d| d.text.contains("(pie_before_heng_zhe_wan_gou)")));
        let mut li = stroke(&[[20.0, 40.0], [80.0, 36.0], [76.0, 100.0], [64.0, 92.0]]);
        li.kind = "折钩".into();
        let (idx, _) = order_of(&[pie, li]);
        assert_eq!(idx, vec![1, 0]);
    }

    /// 凶 with its 竖折 joined at a 折: the 撇 and 点 inside, then the 竖折, then the right
    /// side ending at its end; the same shape as one traced `line` (no 折) is not taken.
    #[test]
    fn inside_before_the_bottom_left_corner() {
        let mut l = stroke(&[[10.0, 20.0], [10.0, 80.0], [80.0, 80.0]]);
        l.kind = "折".to_string();
        let s = vec![
            stroke(&[[50.0, 30.0], [25.0, 70.0]]),
            stroke(&[[35.0, 40.0], [65.0, 70.0]]),
            l,
            stroke(&[[80.0, 15.0], [80.0, 80.0]]),
        ];
        assert!(l_corner(&s[2]).is_some() && l_corner(&s[0]).is_none());
        let (idx, log) = order_of(&s);
        assert_eq!(idx, vec![0, 1, 2, 3]);
        assert!(log.iter().any(|d| d.text.contains("after S0 (inside_before_bottom_left_corner)")));
        let mut s = s;
        s[2].kind = "line".to_string();
        let (_, log) = order_of(&s);
        assert!(!log.iter().any(|d| d.text.contains("inside_before_bottom_left_corner")));
    }

    /// A free dot at the top right of the character goes last (尤, 求); touching the 横 it is
    /// not moved.
    #[test]
    fn free_top_right_dot_goes_last() {
        let mut s = vec![
            stroke(&[[10.0, 30.0], [80.0, 30.0]]),
            stroke(&[[40.0, 10.0], [40.0, 90.0]]),
            stroke(&[[70.0, 8.0], [76.0, 14.0]]),
            stroke(&[[10.0, 70.0], [80.0, 70.0]]),
        ];
        let (idx, log) = order_of(&s);
        assert_eq!(idx, vec![0, 3, 1, 2]);
        assert!(log.iter().any(|d| d.rule == "top_right_dot_last" && d.subjects == ["S2"]));
        s[2] = stroke(&[[70.0, 23.0], [76.0, 29.0]]);
        let (_, log) = order_of(&s);
        assert!(!log.iter().any(|d| d.rule == "top_right_dot_last"));
    }

    /// 地-like: a left part (土: 横, 竖, and a 提 reaching right under the right part) and a
    /// right part (a 横 and a 竖 starting higher) that no straight cut separates: the stepped
    /// cut writes the left part first. 吕 (two 口 stacked, the lower one wider) is not cut.
    #[test]
    fn stepped_cut_writes_the_left_part_first() {
        let s = [
            stroke(&[[10.0, 40.0], [40.0, 40.0]]),
            stroke(&[[25.0, 20.0], [25.0, 80.0]]),
            stroke(&[[8.0, 85.0], [60.0, 70.0]]),
            stroke(&[[50.0, 25.0], [95.0, 25.0]]),
            stroke(&[[75.0, 10.0], [75.0, 95.0]]),
        ];
        let (idx, log) = order_of(&s);
        assert_eq!(idx, vec![0, 1, 2, 3, 4]);
        assert!(log.iter().any(|d| d.rule == "left_before_right_stepped"));
        let lu = [
            stroke(&[[40.0, 10.0], [41.0, 40.0]]),
            stroke(&[[40.0, 10.0], [70.0, 10.0], [70.0, 40.0]]),
            stroke(&[[40.0, 40.0], [70.0, 40.0]]),
            stroke(&[[30.0, 55.0], [31.0, 95.0]]),
            stroke(&[[30.0, 55.0], [80.0, 55.0], [80.0, 95.0]]),
            stroke(&[[30.0, 95.0], [80.0, 95.0]]),
        ];
        let (idx, log) = order_of(&lu);
        assert!(!log.iter().any(|d| d.rule == "left_before_right_stepped"));
        assert_eq!(idx, vec![0, 1, 2, 3, 4, 5]);
        // The left part starting halfway down (the 横撇 of 永) is no left component.
        let low: Vec<Stroke> = s[..3]
            .iter()
            .map(|t| {
                stroke(&[
                    [t.points_px[0][0], t.points_px[0][1] + 40.0],
                    [t.points_px[t.points_px.len() - 1][0], t.points_px[t.points_px.len() - 1][1] + 40.0],
                ])
            })
            .chain(s[3..].iter().cloned())
            .collect();
        let (_, log) = order_of(&low);
        assert!(!log.iter().any(|d| d.rule == "left_before_right_stepped"));
    }

    /// 式-like: the 横 of 戈, its 斜钩 from the top, and a 竖 at its lower left: the 竖 is
    /// written before the 斜钩; with a 竖 in place of the 斜钩 no such rule fires.
    #[test]
    fn slant_hook_comes_after_the_strokes_at_its_left() {
        let mut s = vec![
            stroke(&[[10.0, 40.0], [90.0, 35.0]]),
            stroke(&[[45.0, 10.0], [85.0, 90.0]]),
            stroke(&[[20.0, 50.0], [20.0, 85.0]]),
        ];
        let (idx, log) = order_of(&s);
        assert_eq!(idx, vec![0, 2, 1]);
        assert!(log.iter().any(|d| d.text.contains("after S2 (slant_hook_after_its_left)")));
        s[1] = stroke(&[[45.0, 10.0], [45.0, 90.0]]);
        let (_, log) = order_of(&s);
        assert!(!log.iter().any(|d| d.text.contains("slant_hook_after_its_left")));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stroke(points_px: Vec<[f64; 2]>) -> Stroke {
        let width_px = vec![4.0; points_px.len()];
        Stroke { points_px, width_px, basic: Vec::new(), kind: "line".into() }
    }

    #[test]
    fn a_stroke_is_placed_by_its_top_left_end() {
        // A 横 from the left: its start. A flat 撇 written from its right end (165, 27) is
        // placed by its left end (80, 44): key 84 rather than 109.5.
        let heng = stroke(vec![[40.0, 100.0], [200.0, 98.0]]);
        assert_eq!(key_point(&heng), [40.0, 100.0]);
        let pie = stroke(vec![[165.0, 27.0], [80.0, 44.0]]);
        assert_eq!(key_point(&pie), [80.0, 44.0]);
        assert!((key(&pie) - 84.0).abs() < 1e-12);
    }
}
