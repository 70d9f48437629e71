//! Connection, paper §III-B: basic strokes whose ends coincide are joined into strokes. A turn
//! of up to `join_max_turn_deg` at a shared corner or junction makes a turning stroke (折, 弯);
//! a short basic stroke (below `hook_ratio` of the median length) that touches another one is a
//! hook: its points are ordered away from the stroke it touches (reversed if needed) and it is
//! appended at the end — so is a piece up to [`HOOK_BACK_RATIO`] of the stroke it turns back
//! from sharply, ending in a free tip (子's 竖钩), or up to [`SHU_GOU_RATIO`] of a 竖 it leaves
//! at the foot to the left, rising (了's 竖钩 under a crossing stroke); a basic stroke that touches nothing stays
//! alone (a dot, or a plain line). At a junction, two nearly straight ends are joined only if the
//! tracer's pairing paired their branches.
//! Then each stroke gets its writing direction: a hook goes last; otherwise the paper's rule,
//! top-to-bottom for vertical-ish pieces and left-to-right for horizontal-ish ones, except that a
//! flat rising/falling diagonal (提 or a flat 撇) starts at its thicker end, and a long steep one
//! much thicker at its foot is a 提 written upwards (氵, 冫).

mod heng_gou;

use super::decision::{Decision, Stage};
use super::graph::{DASH_ERODED_MIN_PX, NodeKind, SkeletonGraph, angle_between};
use super::trace::{BasicStroke, PAIR_MAX_DEG};
use super::{BasicRef, Stroke, dist, resample_step};
use crate::lazy_text;
use crate::profile::ExtractionConfig;

/// A piece that turns back sharply (over [`HOOK_BACK_MIN_TURN_DEG`]) from the stroke it hangs
/// from, ends in a free tip and is at most this fraction of that stroke's length is its hook
/// (子's 竖钩, 卯's 横折钩).
pub const HOOK_BACK_RATIO: f64 = 0.5;

/// A 竖钩's hook (the 竖 straight down, the hook leaving its foot to the left and rising, ending
/// in a free tip) is its hook up to this fraction of the 竖's length: a 竖 cut short by the
/// strokes crossing it (亨 了, 槳 丬's neighbour, 帮) leaves a hook of 0.5–0.75 of what is left.
pub const SHU_GOU_RATIO: f64 = 0.8;

/// Whether a piece whose chord runs `into` a joint (image px, y down) runs straight down (within
/// about 20°) and the next one's chord leaves it `out` to the left, rising by about 11–45°: a
/// 竖钩's turn.
pub(crate) fn down_then_rise_left(into: [f64; 2], out: [f64; 2]) -> bool {
    let down = into[1] > 0.0 && into[0].abs() < 0.36 * into[1];
    down && out[0] < 0.0 && -out[1] > 0.2 * -out[0] && -out[1] < -out[0]
}

/// Smallest turn of a hook that turns back from its stroke, degrees: a 竖弯钩's hook (屯, 死,
/// 乚) rises off the flat end of the 弯 at only 50–60° as the joint's directions are measured.
pub const HOOK_BACK_MIN_TURN_DEG: f64 = 50.0;

/// Whether a piece turns back sharply enough from the one it hangs on to be a hook longer than
/// the paper's hook length ([`HOOK_BACK_MIN_TURN_DEG`]): by the turn at the joint
/// (`joint_deg`, over two stroke radii) or by the whole pieces' chords (`chord_deg`), both
/// degrees from straight on. The skeleton rounds a 竖弯钩's corner into its hook, so the
/// joint can turn under 50° where the pieces turn over 130° (碗's 㔾).
pub fn turns_back(joint_deg: f64, chord_deg: f64) -> bool {
    joint_deg.max(chord_deg) > HOOK_BACK_MIN_TURN_DEG
}

/// Smallest turn, degrees, at which `orient` takes a short end piece for a hook when it sets a
/// stroke's direction (written last, so the stroke runs away from it). Stricter than
/// [`HOOK_BACK_MIN_TURN_DEG`], which only decides the join: at 50° here direction accuracy
/// falls 0.986 → 0.985 and exact order 0.422 → 0.417 on the 801 (session 6).
pub const ORIENT_HOOK_MIN_TURN_DEG: f64 = 60.0;

/// One end of a basic stroke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct EndRef {
    basic: usize,
    /// false = first traced pixel, true = last.
    last: bool,
}

/// Outward unit direction at one end of a basic stroke (pointing out of the stroke), measured
/// over about `reach` px.
fn out_dir(b: &BasicStroke, last: bool, reach: f64) -> [f64; 2] {
    let p = &b.pixels;
    let n = p.len();
    if n < 2 {
        return [0.0, 0.0];
    }
    let k = (reach.round() as usize).clamp(1, n - 1);
    let (tip, inner) = if last { (p[n - 1], p[n - 1 - k]) } else { (p[0], p[k]) };
    [(tip[0] - inner[0]) as f64, (tip[1] - inner[1]) as f64]
}

/// Outward direction of a whole basic stroke at its end `r` (its chord, from the other end):
/// the shape of the piece, not of the joint.
fn chord_of(basics: &[BasicStroke], r: EndRef) -> [f64; 2] {
    let b = &basics[r.basic];
    out_dir(b, r.last, b.pixels.len() as f64)
}

/// Direction a whole basic stroke leaves its end `r`'s node in (its chord towards the other
/// end, work px, y down): [`chord_of`] reversed.
fn leaving_chord(basics: &[BasicStroke], r: EndRef) -> [f64; 2] {
    let c = chord_of(basics, r);
    [-c[0], -c[1]]
}

/// Largest turn of a 竖提 (straight down, then up to the right), degrees.
const TI_MAX_TURN_DEG: f64 = 160.0;

/// Whether a piece running `into` a joint (image px, y down) runs straight down (within about
/// 27°) and the next one leaves it `out` rising to the right (more than about 11°): a 竖提.
pub(crate) fn down_then_rise(into: [f64; 2], out: [f64; 2]) -> bool {
    into[1] > 0.0 && into[0].abs() < 0.5 * into[1] && rises_right(out)
}

/// Whether a piece leaving a joint in direction `out` (image px, y down) rises to the right by
/// more than about 11° (a 提).
fn rises_right(out: [f64; 2]) -> bool {
    out[0] > 0.0 && -out[1] > 0.2 * out[0]
}

/// Whether a piece running `into` a joint (image px, y down) runs flat to the right (within
/// about 20°) and the next one leaves it `out` straight up (within about 20°): a turn no
/// stroke makes (山: the 竖折's 横 and the right 竖).
pub(crate) fn flat_then_up(into: [f64; 2], out: [f64; 2]) -> bool {
    let flat = into[0] > 0.0 && into[1].abs() < 0.36 * into[0];
    let up = out[1] < 0.0 && out[0].abs() < 0.36 * -out[1];
    flat && up
}

/// Whether a piece running `into` a joint (image px, y down) runs flat to the right (within
/// about 20°) and the next one leaves it `out` up and to the left: 厶's dot read from the end of
/// its 撇折 (the caller also asks that the flat piece is joined at its other end).
pub(crate) fn flat_then_back_up(into: [f64; 2], out: [f64; 2]) -> bool {
    let flat = into[0] > 0.0 && into[1].abs() < 0.36 * into[0];
    flat && out[1] < 0.0 && out[0] < 0.0
}

/// Steepest rise (degrees above the horizontal, rightwards) of a piece that
/// [`rise_then_back_up`] reads as a 提 taking no hook back up-left. 2 px thicker, the 点 at a
/// 提's tip (traditional 糸 in 糾, cut off the 提 by `tip_turn_split`; 留's 竖提, 贸 餅 既) is
/// a short piece leaving the tip back up-left; the 提 rises past [`flat_then_back_up`]'s 20°,
/// and the 点 was joined to it as its hook. Over the unseen +2 px tuning split 35°, 45°, 60°
/// and 75° all gained the same 5 of 7019 (5335 → 5340) and lost none. Asked only on ink the
/// pen rules eroded by at least [`DASH_ERODED_MIN_PX`]: on every ink it cost the 801 2 px
/// thinner, at 128 px and turned (seed 2) 2 characters each (慨 終 繕 餌 喲, hooks of 食 既 糸
/// and 勺 that the reference joins).
pub const TI_BACK_MAX_RISE_DEG: f64 = 45.0;

/// Whether a piece running `into` a joint (image px, y down) rises to the right by up to
/// [`TI_BACK_MAX_RISE_DEG`] and the next one leaves it `out` up and to the left: a 提 whose
/// tip meets a 点 (traditional 糸), or 厶's dot at the end of a rising 撇折 (the caller also
/// asks that the rising piece is joined at its other end: 心's 卧钩, free at its start, keeps
/// its hook).
pub(crate) fn rise_then_back_up(into: [f64; 2], out: [f64; 2]) -> bool {
    let rise =
        into[0] > 0.0 && into[1] < 0.0 && -into[1] <= TI_BACK_MAX_RISE_DEG.to_radians().tan() * into[0];
    rise && out[1] < 0.0 && out[0] < 0.0
}

/// Whether a piece whose chord runs `into` a joint (image px, y down) is a 撇 (down-left, at
/// least about 27° off vertical) and the next one's chord leaves it `out` down-right steeper
/// than about 20°: a 撇 then a 捺 or 点, two strokes (a 撇点's second half is flatter).
pub(crate) fn pie_then_steep_right(into: [f64; 2], out: [f64; 2]) -> bool {
    let pie = into[1] > 0.0 && -into[0] > 0.5 * into[1];
    pie && out[0] > 0.0 && out[1] > 0.36 * out[0]
}

/// Whether a piece whose chord runs `into` a joint (image px, y down) runs flat to the right
/// (within about 27°) and the next one's chord leaves it `out` down-left at least about 27°
/// off vertical (a 撇): a 横撇's turn (or 女's 横 meeting its 撇).
pub(crate) fn flat_then_pie(into: [f64; 2], out: [f64; 2]) -> bool {
    into[0] > 0.0 && into[1].abs() < 0.5 * into[0] && out[1] > 0.0 && -out[0] > 0.5 * out[1]
}

/// Whether basic stroke `b` passes through a junction between its two ends (another stroke
/// crosses it or ends on it there).
fn crosses_junction(g: &SkeletonGraph, b: &BasicStroke) -> bool {
    g.nodes.iter().enumerate().any(|(i, nd)| {
        nd.alive
            && nd.kind == NodeKind::Junction
            && i != b.start_node
            && i != b.end_node
            && nd.pixels.iter().any(|p| b.pixels.contains(p))
    })
}

/// Whether a piece running `into` a joint (image px, y down; measured over the joint's reach)
/// rises to the right there by more than about 14°, its whole chord `ci` rising too, and the
/// next piece's chord `co` leaves it down-right more than about 11° off vertical: a 提 and the
/// 点 touching its tip (虫's, 厶's in 公), two strokes. A 横 runs into a 横折's or 横斜钩's
/// shoulder flat (at most about 11° up there over the 801).
pub(crate) fn ti_then_dot(into: [f64; 2], ci: [f64; 2], co: [f64; 2]) -> bool {
    let rising = into[0] > 0.0 && -into[1] > 0.25 * into[0] && ci[0] > 0.0 && ci[1] < 0.0;
    rising && co[1] > 0.0 && co[0] > 0.2 * co[1]
}

/// Largest turn, degrees, at which [`ti_halves`] reads two unpaired pieces at a crossing as one
/// 提 (the 提's halves in 扌 meet at 0–11°).
const TI_CROSSING_MAX_TURN_DEG: f64 = 12.0;

/// Whether two pieces meeting at a junction, with chords `ca` and `cb` pointing out of it
/// through the joint (as [`chord_of`], image px, y down), make one 提: both run on a diagonal
/// rising to the right 15–50° off horizontal, and the piece at the lower left (the 提's start)
/// is at least 1.3 times as thick on average (widths `wa`, `wb`, px) as the one at the upper
/// right (its tip).
fn ti_halves(ca: [f64; 2], wa: &[f64], cb: [f64; 2], wb: &[f64]) -> bool {
    let diagonal = |c: [f64; 2]| {
        let l = c[0].hypot(c[1]);
        l > 0.0 && c[0] * c[1] < 0.0 && (0.26..0.77).contains(&(c[1].abs() / l))
    };
    let mean = |w: &[f64]| if w.is_empty() { 0.0 } else { w.iter().sum::<f64>() / w.len() as f64 };
    // `ca` points from a's far end into the joint: down-left if a is the upper-right half.
    let (lower, upper) = if ca[0] < 0.0 { (wb, wa) } else { (wa, wb) };
    diagonal(ca) && diagonal(cb) && mean(lower) > 1.3 * mean(upper)
}

/// Smallest and largest turn, degrees, of the whole pieces' chords at which [`pie_halves`] reads
/// two unpaired pieces meeting nearly straight at a crossing as one 撇 bending left through it
/// (奩's 大, 耂 in 者 and 老: 16–40° over the 801).
const PIE_CROSSING_CHORD_DEG: std::ops::Range<f64> = 10.0..60.0;

/// Whether two pieces meeting at a junction, with chords `ca` and `cb` pointing out of it
/// through the joint (as [`chord_of`], image px, y down), make one 撇 that crosses a stroke
/// there: the upper piece already runs down and to the left into the joint, the lower one
/// leaves it down-left and the pair bends to the left (as a 撇 does) by `chord_deg` within
/// [`PIE_CROSSING_CHORD_DEG`]. A 竖 ending on a 横 above a 撇 that starts under it (土 over 厶 in
/// 溘, 覀 over 大 in 躚) runs straight down or to the right into the joint.
fn pie_halves(ca: [f64; 2], cb: [f64; 2], chord_deg: f64) -> bool {
    // The upper piece's chord points down into the joint; the lower one's, up.
    let (upper, lower) = if ca[1] > 0.0 { (ca, cb) } else { (cb, ca) };
    let leave = [-lower[0], -lower[1]];
    let bends_left = upper[0] * leave[1] - upper[1] * leave[0] > 0.0;
    upper[1] > 0.0
        && upper[0] < 0.0
        && leave[1] > 0.0
        && leave[0] < 0.0
        && bends_left
        && PIE_CROSSING_CHORD_DEG.contains(&chord_deg)
}

/// Whether a piece whose chord runs `into` a junction (image px, y down) runs straight down
/// (within about 20°), the piece paired with it leaves the junction `out` as a 撇 (down-left,
/// at least about 27° off vertical) and the junction's third branch leaves it `side` flat to the
/// right (within about 27°): a frame's left side, its bottom, and a 撇 under the frame (日 over
/// 儿 in 境, 目 over 儿 in 見), when that bottom closes the frame (see [`runs_to_corner`]).
pub(crate) fn side_foot_then_pie(into: [f64; 2], out: [f64; 2], side: [f64; 2]) -> bool {
    let down = into[1] > 0.0 && into[0].abs() < 0.36 * into[1];
    let pie = out[1] > 0.0 && -out[0] > 0.5 * out[1];
    let flat_right = side[0] > 0.0 && side[1].abs() < 0.5 * side[0];
    down && pie && flat_right
}

/// Most junctions [`runs_to_corner`] passes through.
const FRAME_BOTTOM_MAX_HOPS: usize = 4;

/// The end of a basic stroke at node `n` on graph edge `e`.
fn end_on_edge(basics: &[BasicStroke], n: usize, e: usize) -> Option<EndRef> {
    basics.iter().find_map(|b| {
        [false, true]
            .into_iter()
            .find(|&l| end_node(b, l) == n && (if l { b.end_edge } else { b.start_edge }) == e)
            .map(|l| EndRef { basic: b.id, last: l })
    })
}

/// Whether the stroke leaving a node by basic-stroke end `r` runs on, through the junctions
/// whose pairing continues it (at most [`FRAME_BOTTOM_MAX_HOPS`]), into a corner: a frame's
/// bottom ends at the corner where its right side comes down (日), on a cycle of the skeleton,
/// while the inner 横 of 月 ends on a side that runs on through it. `bridge` is
/// [`SkeletonGraph::bridges`].
fn runs_to_corner(g: &SkeletonGraph, basics: &[BasicStroke], r: EndRef, bridge: &[bool]) -> bool {
    let mut cur = r;
    for _ in 0..=FRAME_BOTTOM_MAX_HOPS {
        let b = &basics[cur.basic];
        let far = !cur.last;
        let m = end_node(b, far);
        match g.nodes[m].kind {
            NodeKind::Corner => return g.on_cycle(m, bridge),
            NodeKind::Junction => {
                let partner = if far { b.end_partner } else { b.start_partner };
                match partner.and_then(|e| end_on_edge(basics, m, e)) {
                    Some(next) if next.basic != cur.basic => cur = next,
                    _ => return false,
                }
            }
            _ => return false,
        }
    }
    false
}

/// At junction `n` with three live branches, on a cycle of the skeleton, the pieces `a` and `b`
/// as (upper, lower) when the upper starts at a corner or junction, lies on the cycle (not a
/// bridge: a frame's own side) and runs straight down into `n`, the lower leaves it as a 撇
/// and the third branch is a flat piece running right to the corner that closes a frame
/// ([`side_foot_then_pie`], [`runs_to_corner`]).
fn frame_foot_pie(
    g: &SkeletonGraph,
    basics: &[BasicStroke],
    n: usize,
    a: EndRef,
    b: EndRef,
    edge_at: &impl Fn(EndRef) -> usize,
    bridge: &[bool],
) -> Option<(EndRef, EndRef)> {
    let live: Vec<usize> = g.nodes[n].edges.iter().copied().filter(|&e| g.edges[e].alive).collect();
    if live.len() != 3 || !g.on_cycle(n, bridge) {
        return None;
    }
    let third = live.iter().copied().find(|&e| e != edge_at(a) && e != edge_at(b))?;
    let side = end_on_edge(basics, n, third)?;
    let (ca, cb) = (chord_of(basics, a), chord_of(basics, b));
    let (upper, lower, cu, cl) = if ca[1] > cb[1] { (a, b, ca, cb) } else { (b, a, cb, ca) };
    let cs = chord_of(basics, side);
    // A frame's side starts at its top corner or hangs from a stroke, not at a free end (a 撇
    // that a 横撇 starts from, ⺈ in 鲦).
    let side_start = !is_free_tip(g, &basics[upper.basic], !upper.last);
    // ... and lies on the frame's cycle itself: a 撇 coming down onto a frame from above (石's
    // 撇 onto 口's top) is a bridge into it.
    let on_frame = !bridge.get(edge_at(upper)).copied().unwrap_or(true);
    let found = side_start
        && on_frame
        && side_foot_then_pie(cu, [-cl[0], -cl[1]], [-cs[0], -cs[1]])
        && runs_to_corner(g, basics, side, bridge);
    found.then_some((upper, lower))
}

/// Whether the tracer's pairing kept a pair of branches at junction `n` apart by an entry knob,
/// an entry bend or a weaker bend with a slightly wider start (`knob_bend`), or as a stroke's end
/// touching there (`taper_touch`, on ink as drawn also
/// a 撇's tail: `trace::pie_tail`; its decisions in `log`): a stroke ends there and another
/// starts under it, or runs past it.
fn kept_apart_at(log: &[Decision], n: usize) -> bool {
    let node = format!("N{n}");
    log.iter().any(|d| {
        d.stage == Stage::Trace
            && matches!(d.rule.as_str(), "entry_knob" | "entry_bend" | "knob_bend" | "taper_touch")
            && d.subjects.first() == Some(&node)
    })
}

/// Whether a piece whose chord runs `into` a joint (image px, y down) is a 撇 (down-left, more
/// than about 24° off vertical) and the short piece read as its hook leaves it `out` to the left
/// and rising by less than 45°: no stroke hooks off a 撇 (a 竖钩's or 弯钩's stem runs closer
/// to vertical, 刀's leans about 20°).
pub(crate) fn pie_then_back_left(into: [f64; 2], out: [f64; 2]) -> bool {
    let pie = into[1] > 0.0 && -into[0] > 0.45 * into[1];
    pie && out[0] < 0.0 && out[1] < 0.0 && -out[1] < -out[0]
}

/// Smallest turn at which [`pie_then_down`] keeps two pieces apart, degrees.
pub(crate) const PIE_THEN_DOWN_MIN_TURN_DEG: f64 = 35.0;

/// Whether a piece running `into` a joint (image px, y down) is a 撇 (down-left, at least about
/// 27° off vertical) and the next piece leaves it `out` straight down (within about 17° to the
/// left and 27° to the right, a Kai 竖's entry): a turn no
/// standard compound stroke makes (after a 撇 come only 撇折's rightward and 撇点's down-right
/// pieces).
pub(crate) fn pie_then_down(into: [f64; 2], out: [f64; 2]) -> bool {
    let pie = into[1] > 0.0 && -into[0] > 0.5 * into[1];
    let down = out[1] > 0.0 && -0.3 * out[1] < out[0] && out[0] < 0.5 * out[1];
    pie && down
}

/// The flat piece (the 横) of a frame's top-left corner leaves within this many degrees of
/// horizontal ([`pie_onto_frame_corner`], `trace::PIE_ON_CORNER_MIN_TURN_DEG`).
pub const FRAME_TOP_MAX_SLOPE_DEG: f64 = 30.0;

/// Whether a direction `d` (image px, y down) runs to the right within
/// [`FRAME_TOP_MAX_SLOPE_DEG`] of horizontal.
pub(crate) fn flat_right(d: [f64; 2]) -> bool {
    d[0] > 0.0 && d[1].abs() < FRAME_TOP_MAX_SLOPE_DEG.to_radians().tan() * d[0]
}

/// Whether a piece running `into` a junction (image px, y down) is a 撇 ([`pie_then_down`]'s
/// test) and the next leaves it `out` flat to the right (within [`FRAME_TOP_MAX_SLOPE_DEG`] of
/// horizontal) while one of the `others` (the directions other pieces leave the junction in)
/// leaves it straight down: the 撇 ends on a frame's top-left corner (鸟, 白), where the frame's
/// side and top start.
pub(crate) fn pie_onto_frame_corner(
    into: [f64; 2],
    out: [f64; 2],
    mut others: impl Iterator<Item = [f64; 2]>,
) -> bool {
    flat_right(out) && others.any(|d| pie_then_down(into, d))
}

/// A 竖折's corner is heavy: the ink reaches well behind the corner, past the 竖's outer edge
/// (the brush presses on before turning). Two strokes meeting at a square corner (臼's left 竖
/// and its bottom 横, 閻, 鼬) show no more ink behind the corner than the 竖's half width: below
/// this many node radii (measured from the corner's centre straight back against the 横), the
/// turn is two strokes.
pub const SQUARE_CORNER_MAX_BEHIND_RADII: f64 = 1.3;

/// Least descent (drop over run of its chord, about 11°) of the piece leaving a down-then-right
/// corner after a piece that leans out to the left as it runs down (a 撇) for `pie_dian_corner`
/// to read the turn as 女's 撇点 and not test its ink behind the corner: a 撇点's 点 runs down to
/// the right, while a 横 meeting a 撇's foot square (年, 气) runs flat or rises.
pub const PIE_DIAN_MIN_DESCENT: f64 = 0.2;

/// Whether a corner whose first piece's whole chord is `ci` and whose second piece's is `co`
/// (image px, y down, both in writing direction) turns like 女's 撇点: the first piece leans
/// out to the left as it runs down ([`leans_out`]) and the second runs down to the right by more
/// than [`PIE_DIAN_MIN_DESCENT`] of its run, but not so steeply after a 撇 that
/// [`pie_then_steep_right`] keeps the two apart anyway (衤's 横撇 and its 点: `no_join_pie_then_na`).
fn pie_then_dian(ci: [f64; 2], co: [f64; 2]) -> bool {
    leans_out(ci) && co[0] > 0.0 && co[1] > PIE_DIAN_MIN_DESCENT * co[0] && !pie_then_steep_right(ci, co)
}

/// A 竖折折(钩)'s first corner (马, 鸟, 弓 as a narrow left part; 廴) may be as light as two
/// strokes meeting square, but its 横 turns down again where it ends, while a box's bottom
/// (口, 臼) ends where the box's other side comes down from above: a piece leaving the 横's far
/// end downwards (within 45° of vertical) and dropping at least this many median radii lets
/// the light corner join as a 竖折.
pub const ZHE_ZHE_MIN_DROP_RADII: f64 = 3.0;

/// Most pieces a 横 leaving a light corner is followed through, junction by junction, while a
/// piece runs on to the right from its far end (a stroke crossing or standing on it there):
/// the 横 of 马's 竖折折钩 meets the 横折 above it before it turns down.
const ZHE_ZHE_MAX_PIECES: usize = 2;

/// Whether the 横 that leaves a corner to the right at end `second` turns down again where it
/// ends: followed on through junctions where a piece runs on to the right (within 45° of
/// horizontal, at most [`ZHE_ZHE_MAX_PIECES`] pieces), it ends at a node another piece leaves
/// downwards (within 45° of vertical), dropping at least [`ZHE_ZHE_MIN_DROP_RADII`] median
/// radii; the drop, work px, if so.
fn turns_down_again(g: &SkeletonGraph, basics: &[BasicStroke], second: EndRef) -> Option<f64> {
    let min_drop = ZHE_ZHE_MIN_DROP_RADII * g.median_radius.max(1.0);
    let mut cur = second;
    for _ in 0..ZHE_ZHE_MAX_PIECES {
        let b = &basics[cur.basic];
        let far = end_node(b, !cur.last);
        if far == end_node(b, cur.last) || g.nodes[far].kind == NodeKind::End {
            return None;
        }
        // Each other piece at the far node, by the end there and its leaving chord.
        let leaving: Vec<(EndRef, [f64; 2])> = ends_at(basics, far)
            .into_iter()
            .filter(|e| e.basic != cur.basic)
            .map(|e| (e, leaving_chord(basics, e)))
            .collect();
        if let Some(&(on, _)) = leaving.iter().find(|(_, d)| d[0] > 0.0 && d[1].abs() < d[0]) {
            cur = on;
            continue;
        }
        return leaving
            .iter()
            .map(|(_, d)| *d)
            .filter(|d| d[1] >= min_drop && d[0].abs() <= d[1])
            .map(|d| d[1])
            .reduce(f64::max);
    }
    None
}

/// A frame's left side runs down upright or leaning in (Kai's 口, 日); a 竖折 closing a frame
/// (母, 毌, 弓's 竖折折钩) leans out: its chord's leftward share, |dx| / length (about 6°), above
/// which `no_join_frame` lets the turn join when its corner is heavy too.
const FRAME_SHU_ZHE_MIN_LEAN: f64 = 0.1;

/// Whether a piece whose chord is `c` (image px, y down, written downwards) leans out to the
/// left as it runs down by more than [`FRAME_SHU_ZHE_MIN_LEAN`] of its length: no frame's or
/// box's side (they stand upright or lean in) but a 撇 or a 竖折's leaning 竖.
fn leans_out(c: [f64; 2]) -> bool {
    c[0] < -FRAME_SHU_ZHE_MIN_LEAN * c[0].hypot(c[1])
}

/// ... and the ink behind that corner reaches at least this many node radii (measured as for
/// [`SQUARE_CORNER_MAX_BEHIND_RADII`]; a frame's square corner shows about 1.2) ...
const FRAME_SHU_ZHE_MIN_BEHIND_RADII: f64 = 1.7;

/// Largest slope (rise over run of its chord, about 35°) of the 横 that `no_join_frame` lets a
/// corner of a closed skeleton cycle join as a 竖折 when it runs on through a stroke to a free tip.
const RUN_OUT_MAX_SLOPE: f64 = 0.7;

/// Length of the ink run from `c` along `d` in the distance map `dist` (row-major, `width`
/// wide, 0 = background), work px (at most 64 px).
/// How far the ink reaches behind corner node `n`, against the direction `so` the second piece
/// leaves it by (outward, as [`out_dir`]), in node radii: a 竖折's heavy corner reaches farther
/// than two strokes meeting square.
fn ink_behind_radii(dist: &[f32], g: &SkeletonGraph, n: usize, so: [f64; 2]) -> f64 {
    let node = &g.nodes[n];
    ink_run(dist, g.work_width, node.centre, so) / node.radius.max(1.0)
}

pub(crate) fn ink_run(dist: &[f32], width: usize, c: [f64; 2], d: [f64; 2]) -> f64 {
    let l = d[0].hypot(d[1]);
    if l <= 0.0 || width == 0 {
        return 0.0;
    }
    let (ux, uy) = (d[0] / l, d[1] / l);
    let height = dist.len() / width;
    let mut t = 0.0;
    while t < 64.0 {
        let (x, y) = ((c[0] + t * ux).round(), (c[1] + t * uy).round());
        if x < 0.0 || y < 0.0 || x as usize >= width || y as usize >= height {
            return t;
        }
        if dist[y as usize * width + x as usize] <= 0.0 {
            return t;
        }
        t += 0.5;
    }
    t
}

/// Whether a piece running `into` a joint (image px, y down) runs down (within about 27° of
/// vertical) and the next one leaves it `out` to the right (within about 27° of flat): a
/// 竖折's turn.
pub(crate) fn down_then_right(into: [f64; 2], out: [f64; 2]) -> bool {
    into[1] > 0.0 && into[0].abs() < 0.5 * into[1] && out[0] > 0.0 && out[1].abs() < 0.5 * out[0]
}

fn end_node(b: &BasicStroke, last: bool) -> usize {
    if last { b.end_node } else { b.start_node }
}

/// Whether basic stroke `b`'s end (its last traced pixel if `last`) is a line end: a hook is
/// the tip of its stroke, not a piece between a junction or corner and its neighbour.
fn is_free_tip(g: &SkeletonGraph, b: &BasicStroke, last: bool) -> bool {
    g.nodes[end_node(b, last)].kind == NodeKind::End
}

/// The root of `x` in the union-find forest `p` (basic stroke indices), halving the path.
fn find(p: &mut [usize], x: usize) -> usize {
    let mut r = x;
    while p[r] != r {
        r = p[r];
    }
    let mut y = x;
    while p[y] != r {
        let nx = p[y];
        p[y] = r;
        y = nx;
    }
    r
}

/// Joins basic strokes into strokes and gives each its writing direction (not yet ordered).
/// `dist` is the glyph's distance map (work px, row-major, `g.work_width` wide): the ink around
/// a corner tells a 竖折 from two strokes meeting square.
pub fn connect(
    g: &SkeletonGraph,
    dist: &[f32],
    basics: &[BasicStroke],
    cfg: &ExtractionConfig,
    log: &mut Vec<Decision>,
) -> Vec<Stroke> {
    let mut lens: Vec<f64> = basics.iter().map(|b| b.length).collect();
    lens.sort_by(f64::total_cmp);
    let median = lens.get(lens.len() / 2).copied().unwrap_or(1.0).max(1.0);
    let hook_len = cfg.hook_ratio * median;
    let reach = (2.0 * g.median_radius).max(3.0);
    let scale = basics.first().map(px_scale).unwrap_or(1.0);
    // Candidate joins: two ends at the same corner or junction node.
    let mut cands: Vec<(f64, EndRef, EndRef, usize)> = Vec::new();
    for n in 0..g.nodes.len() {
        if !g.nodes[n].alive || !matches!(g.nodes[n].kind, NodeKind::Corner | NodeKind::Junction) {
            continue;
        }
        let ends = ends_at(basics, n);
        for i in 0..ends.len() {
            for j in i + 1..ends.len() {
                let (a, b) = (ends[i], ends[j]);
                if a.basic == b.basic {
                    continue;
                }
                let oa = out_dir(&basics[a.basic], a.last, reach);
                let ob = out_dir(&basics[b.basic], b.last, reach);
                let turn = angle_between(oa, [-ob[0], -ob[1]]);
                cands.push((turn, a, b, n));
            }
        }
    }
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    let pad = usual_pen_pad(g);
    let natural: Vec<bool> = basics
        .iter()
        .map(|b| {
            let rule = piece_rule(b, false, false, pad);
            if pad > 0.0
                && let (Some((fw, r)), Some((fw0, r0))) = (rule, piece_rule(b, false, false, 0.0))
                && fw != fw0
            {
                let id = b.id;
                log.push(Decision::new(
                    Stage::Connect,
                    "thin_pen_widths",
                    vec![format!("B{id}")],
                    lazy_text!(
                        "B{id}'s end widths read as the usual pen would draw them ({pad:.1} work px wider, the ink being {:.1} px narrower on each side): it is written {} ({}), not {} ({}), when joined",
                        0.5 * pad,
                        if fw { "as traced" } else { "against its trace" },
                        rule_name(r),
                        if fw0 { "as traced" } else { "against its trace" },
                        rule_name(r0)
                    ),
                ));
            }
            rule.is_none_or(|(fw, _)| fw)
        })
        .collect();
    // Whether a piece was read from a thick end ([`PieceRule::FlatThickEnd`]) and, if so, which
    // way it runs read by its shape alone (`corner_knob_direction`): asked only at a corner
    // whose pair the direction rules keep apart.
    let plain = |b: &BasicStroke| match piece_rule(b, false, false, pad) {
        Some((_, PieceRule::FlatThickEnd)) => piece_rule_plain(b),
        _ => None,
    };
    let mut parent: Vec<usize> = (0..basics.len()).collect();
    // link[basic][end] = (other basic, other end, turn)
    let mut link: Vec<[Option<(EndRef, f64)>; 2]> = vec![[None, None]; basics.len()];
    // The graph does not change while joining: its bridges are found once.
    let bridge = g.bridges();
    let edge_at = |r: EndRef| if r.last { basics[r.basic].end_edge } else { basics[r.basic].start_edge };
    let partner_at =
        |r: EndRef| if r.last { basics[r.basic].end_partner } else { basics[r.basic].start_partner };
    // A 横钩's pressed corner (宀 in 安 定 空 完): its knob is part of the corner, not a stroke.
    let mut knob = vec![false; basics.len()];
    heng_gou::fork_corners(g, basics, median, reach, &mut parent, &mut link, &mut knob, log);
    heng_gou::folded_corners(g, basics, median, &mut knob, log);
    for (turn, a, b, n) in cands {
        if link[a.basic][a.last as usize].is_some() || link[b.basic][b.last as usize].is_some() {
            continue;
        }
        if knob[a.basic] || knob[b.basic] {
            continue;
        }
        // At a junction, two pieces that run on nearly straight were offered to the tracer's
        // pairing: if it gave one of them a straighter partner, they are not one stroke.
        if g.nodes[n].kind == NodeKind::Junction && turn < PAIR_MAX_DEG {
            let partners = partner_at(a) == Some(edge_at(b));
            // ... unless both were left without a partner where a stroke crosses a 提: the
            // 提's thick start below the crossing reads as another stroke's entry knob to the
            // pairing (扌 in 掛 攔 擰), and the two halves run on in line to free ends.
            let ti_crossing = !partners
                && partner_at(a).is_none()
                && partner_at(b).is_none()
                && turn < TI_CROSSING_MAX_TURN_DEG
                && g.nodes[n].edges.iter().filter(|&&e| g.edges[e].alive).count() == 4
                && is_free_tip(g, &basics[a.basic], !a.last)
                && is_free_tip(g, &basics[b.basic], !b.last)
                && ti_halves(
                    chord_of(basics, a),
                    &basics[a.basic].width_px,
                    chord_of(basics, b),
                    &basics[b.basic].width_px,
                );
            if ti_crossing {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "ti_through_crossing",
                        vec![format!("B{}", a.basic), format!("B{}", b.basic)],
                        lazy_text!(
                            "B{} and B{} are unpaired at crossing N{n} but run on in line (turn {turn:.0}°) as a diagonal rising to the right to two free ends, thicker at its lower left: one 提 crossing a stroke (扌), not a stroke ending on it and another starting",
                            a.basic, b.basic
                        ),
                    )
                    .angle(turn),
                );
            }
            // ... or where a 撇 crosses a stroke: its two halves meet the junction offset (a
            // merged crossing) and the pairing finds no straight pair for either.
            let pie_crossing = !partners
                && !ti_crossing
                && partner_at(a).is_none()
                && partner_at(b).is_none()
                && turn < TI_CROSSING_MAX_TURN_DEG
                && g.nodes[n].edges.iter().filter(|&&e| g.edges[e].alive).count() == 4
                && !kept_apart_at(log, n)
                && {
                    let (ca, cb) = (chord_of(basics, a), chord_of(basics, b));
                    pie_halves(ca, cb, angle_between(ca, [-cb[0], -cb[1]]))
                };
            if pie_crossing {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "pie_through_crossing",
                        vec![format!("B{}", a.basic), format!("B{}", b.basic)],
                        lazy_text!(
                            "B{} and B{} are unpaired at crossing N{n} but run on in line (turn {turn:.0}°), the upper one already leaning left and the pair bending left as a 撇 does: one 撇 crossing a stroke (大, 耂), not a 竖 ending on it and a 撇 starting",
                            a.basic, b.basic
                        ),
                    )
                    .angle(turn),
                );
            }
            if !partners && !ti_crossing && !pie_crossing {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "no_join_unpaired",
                        vec![format!("B{}", a.basic), format!("B{}", b.basic)],
                        lazy_text!(
                            "B{} and B{} meet at junction N{n} almost straight (turn {turn:.0}°) but the junction pairs their branches otherwise: kept apart",
                            a.basic, b.basic
                        ),
                    )
                    .angle(turn),
                );
                continue;
            }
        }
        // A frame's left side paired at its foot with a 撇 under the frame: two strokes.
        if g.nodes[n].kind == NodeKind::Junction
            && turn < PAIR_MAX_DEG
            && let Some((upper, lower)) = frame_foot_pie(g, basics, n, a, b, &edge_at, &bridge)
        {
            log.push(
                Decision::new(
                    Stage::Connect,
                    "no_join_frame_foot",
                    vec![format!("B{}", upper.basic), format!("B{}", lower.basic)],
                    lazy_text!(
                        "B{} runs straight down into junction N{n}, where a flat piece leaves to the right and runs on to the corner that closes a frame, and B{} leaves it as a 撇 (turn {turn:.0}°): a frame's side ends at its bottom and the 撇 under it is a stroke of its own (日 over 儿), kept apart",
                        upper.basic, lower.basic
                    ),
                )
                .angle(turn),
            );
            continue;
        }
        let (la, lb) = (basics[a.basic].length, basics[b.basic].length);
        // A hook: much shorter than the basic strokes (the paper), or than the stroke it turns
        // back from (a sharp turn onto a short piece).
        // Relative to its partner, a hook turns back from a long piece that is written into the
        // joint, and leaves the joint against its own natural direction.
        let (na, nb) = (natural[a.basic], natural[b.basic]);
        let (long_in, short_back) =
            if la < lb { (nb == b.last, na == a.last) } else { (na == a.last, nb == b.last) };
        // ... and a hook is the tip of its stroke: its far end is a line end, not a junction
        // (the half of 田's bottom that turns off the 横折 continues through the middle vertical).
        let short = if la < lb { a } else { b };
        let tip_free = is_free_tip(g, &basics[short.basic], !short.last);
        let chord_turn = {
            let (ca, cb) = (chord_of(basics, a), chord_of(basics, b));
            angle_between(ca, [-cb[0], -cb[1]])
        };
        let back = turns_back(turn, chord_turn) && long_in && short_back;
        // Taken for a hook only by the whole pieces' turn (logged as its own rule).
        let back_by_chords = back && turn <= HOOK_BACK_MIN_TURN_DEG && la.min(lb) >= hook_len;
        let short_hook = la.min(lb) < hook_len || (back && la.min(lb) < HOOK_BACK_RATIO * la.max(lb));
        // A 竖钩's hook may be longer, against a 竖 cut short by the strokes crossing it.
        let shu_gou = !short_hook && back && la.min(lb) < SHU_GOU_RATIO * la.max(lb) && {
            let long = if la < lb { b } else { a };
            let (ci, co) = (chord_of(basics, long), chord_of(basics, short));
            down_then_rise_left(ci, [-co[0], -co[1]])
        };
        let hook = tip_free && (short_hook || shu_gou);
        let at_px = basics[a.basic].points_px[if a.last { basics[a.basic].points_px.len() - 1 } else { 0 }];
        // Both pieces keep their natural writing direction in the joined stroke: A then B, or
        // B then A. A hook only needs the long piece to run into the joint.
        let mut a_then_b = na == a.last && nb != b.last;
        let b_then_a = nb == b.last && na != a.last;
        let hook_ok = if la < lb { nb == b.last } else { na == a.last };
        // A short piece that runs into the joint its own way while the long one leaves it is the
        // stroke's head, not its hook (a Kai 竖's pressed-in entry at a junction: 李 聊 则).
        let head = hook && !hook_ok && (a_then_b || b_then_a);
        let hook = hook && !head;
        let mut natural_ok = if hook { hook_ok } else { a_then_b || b_then_a };
        // A steep 提 leaving the foot of a 竖 (讠's 横折提: 话 诰) reads as a 撇 written into the
        // joint; it starts there if it is clearly thicker at the joint than at its tip (as a flat
        // diagonal starts at its thick end, THICK_END_RATIO): a 撇 ending there tapers into it.
        let mut ti_start: Option<usize> = None;
        if !natural_ok && !hook {
            for (v, t) in [(a, b), (b, a)] {
                let (ci, co) = (chord_of(basics, v), chord_of(basics, t));
                let w = &basics[t.basic].width_px;
                let (w_joint, w_tip) = (mean_width(w, !t.last), mean_width(w, t.last));
                if natural[v.basic] == v.last
                    && down_then_rise(ci, [-co[0], -co[1]])
                    && w_joint > THICK_END_RATIO * w_tip
                {
                    natural_ok = true;
                    a_then_b = v == a;
                    ti_start = Some(t.basic);
                    break;
                }
            }
        }
        // A 折's corner is pressed: a flat diagonal piece that reads as starting at the corner
        // because its end there is the thicker may only carry the corner's knob (口's rising top
        // 横 read from its right end: 叻 窑 at +2 px, where the pressed ink bulges, and 呲 咻 喧
        // 1 px thinner, where both ends lose the same px and their width ratio grows past
        // THICK_END_RATIO). At a corner, such a piece is read by its shape alone if that lets
        // the two pieces run on as one stroke. Read on thick ink only (session 21), it left the
        // thinner rows' corners apart.
        if !natural_ok && !hook && g.nodes[n].kind == NodeKind::Corner {
            let (qa, qb) = (plain(&basics[a.basic]), plain(&basics[b.basic]));
            let q = |r: EndRef| if r.basic == a.basic { qa } else { qb };
            let thick_at_joint = |r: EndRef| q(r).is_some() && natural[r.basic] != r.last;
            let (pa, pb) = (
                if thick_at_joint(a) { qa.unwrap_or(na) } else { na },
                if thick_at_joint(b) { qb.unwrap_or(nb) } else { nb },
            );
            let (ab, ba) = (pa == a.last && pb != b.last, pb == b.last && pa != a.last);
            // ... as the 横 of a 横折 or 横撇: the re-read piece runs into the corner and the
            // other leaves it downwards (a flat 撇 whose head touches a 横's start, 夕 in 侈 多,
            // really starts there).
            let (first, second) = if ab { (a, b) } else { (b, a) };
            let down = {
                let co = chord_of(basics, second);
                -co[1] > CORNER_KNOB_MIN_DOWN * co[0].abs()
            };
            // ... and the re-read piece rises no more than a 横 does (a 提 or a flat 撇 is
            // steeper and its thick end is its start: 侈 眷 矿).
            let flat = {
                let p = &basics[first.basic].points_px;
                p.first()
                    .zip(p.last())
                    .is_some_and(|(s, e)| (e[1] - s[1]).abs() <= CORNER_KNOB_MAX_SLOPE * (e[0] - s[0]).abs())
            };
            // ... and, off thick ink, is short enough for its end quarter to be the knob's
            // (a long 横 wider at its end is drawn so: 燭 蠹).
            let short = g.thick_ink || basics[first.basic].length <= CORNER_KNOB_MAX_LEN_PX;
            let reread_first = thick_at_joint(first) && !thick_at_joint(second) && flat && short;
            if (pa != na || pb != nb) && (ab || ba) && reread_first && down {
                let (fb, sb) = (first.basic, second.basic);
                let wf = &basics[fb].width_px;
                let (wj, wt) = (mean_width(wf, !first.last), mean_width(wf, first.last));
                let (lf, ls) = (basics[fb].length * scale, basics[sb].length * scale);
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "corner_knob_direction",
                        vec![format!("B{}", a.basic), format!("B{}", b.basic)],
                        lazy_text!(
                            "B{} and B{} meet at corner N{n} (turn {turn:.0}°) and B{} reads as starting there from its thicker end ({:.1} against {:.1} px wide as drawn, {:.0} px long; B{} {:.0} px), but a 折's corner is pressed wider than the 横 running into it: read by its shape, the two run on as one stroke",
                            a.basic, b.basic, fb, wj, wt, lf, sb, ls
                        ),
                    )
                    .at(at_px)
                    .angle(turn),
                );
                natural_ok = true;
                a_then_b = ab;
            }
        }
        if !natural_ok {
            log.push(
                Decision::new(
                    Stage::Connect,
                    "no_join_direction",
                    vec![format!("B{}", a.basic), format!("B{}", b.basic)],
                    lazy_text!(
                        "B{} and B{} meet at N{n} (turn {turn:.0}°) but one would be written against its direction: kept apart",
                        a.basic, b.basic
                    ),
                )
                .at(at_px)
                .angle(turn),
            );
            continue;
        }
        // No hook rises straight up off a 横: 山's right 竖 meets the end of the 竖折's 横 and is
        // a stroke of its own (a 竖弯钩's hook leaves a curve that runs down-right). Nor does one
        // turn back up-left off a flat piece that is itself joined at its other end: 厶's dot
        // at the end of the 撇折 (构 迨 翁); 心's 卧钩, free at its start, keeps its hook.
        if hook {
            let (long, short) = if la < lb { (b, a) } else { (a, b) };
            // Whole pieces (their chords), not the joint: a 斜钩 flattens just before its hook.
            let (into, so) = (chord_of(basics, long), chord_of(basics, short));
            let out = [-so[0], -so[1]];
            let far_free = g.nodes[end_node(&basics[long.basic], !long.last)].kind == NodeKind::End;
            // (At a corner: at a junction the short piece is often a crossing stroke's end.)
            if g.nodes[n].kind == NodeKind::Corner && pie_then_back_left(into, out) {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "no_hook_off_pie",
                        vec![format!("B{}", long.basic), format!("B{}", short.basic)],
                        lazy_text!(
                            "B{} would be a hook of B{} at N{n}, but B{} is a 撇 (down-left, well off vertical) and B{} leaves its foot back to the left, rising (turn {turn:.0}°): a 撇 takes no hook, two strokes",
                            short.basic, long.basic, long.basic, short.basic
                        ),
                    )
                    .at(at_px)
                    .angle(turn),
                );
                continue;
            }
            // ... nor, on ink the pen rules eroded, off a 提 joined at its other end (traditional
            // 糸's 点 at its tip).
            let eroded = g.eroded_px >= DASH_ERODED_MIN_PX;
            if eroded && !far_free && !flat_then_back_up(into, out) && rise_then_back_up(into, out) {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "no_hook_back_off_ti",
                        vec![format!("B{}", long.basic), format!("B{}", short.basic)],
                        lazy_text!(
                            "B{} would be a hook of B{} at N{n}, but on ink the pen rules eroded B{} rises to the right (a 提, up to {TI_BACK_MAX_RISE_DEG:.0}°) from a joint at its other end and B{} leaves its tip back up-left (turn {turn:.0}°): a 提 takes no hook, the 点 at its tip is a stroke of its own (糸)",
                            short.basic, long.basic, long.basic, short.basic
                        ),
                    )
                    .at(at_px)
                    .angle(turn),
                );
                continue;
            }
            if flat_then_up(into, out) || (!far_free && flat_then_back_up(into, out)) {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "no_hook_up_off_flat",
                        vec![format!("B{}", long.basic), format!("B{}", short.basic)],
                        lazy_text!(
                            "B{} would be a hook of B{} at N{n}, but it rises off a flat piece (turn {turn:.0}°): no stroke does, two strokes",
                            short.basic, long.basic
                        ),
                    )
                    .at(at_px)
                    .angle(turn),
                );
                continue;
            }
        }
        // The joint in writing order: the direction the first piece runs into it and the one
        // the second leaves it in (for a joint that is not a hook).
        let (first, second) = if a_then_b { (a, b) } else { (b, a) };
        let into = out_dir(&basics[first.basic], first.last, reach);
        let so = out_dir(&basics[second.basic], second.last, reach);
        let out = [-so[0], -so[1]];
        // A counter-clockwise turn (down then right, 竖折) at a corner that closes a cycle of the
        // skeleton is two strokes meeting at a frame corner (口, 日, 田: the bottom is written
        // last), not one turning stroke; an open 竖折 (山, 凵) is on no cycle.
        let mut shu_zhe_frame = false;
        // Set when the corner closes a cycle but its 横 runs out (logged with the join below).
        let mut shu_zhe_runs_out = false;
        if !hook && turn > 45.0 {
            let cross = into[0] * out[1] - into[1] * out[0];
            // ... unless the second piece rises to the right: a 竖提 (民, 讠) turns up sharply.
            // ... and a frame's closing bottom is flat: 女's 撇点 turns down-right (steeper than
            // about 27°) at the corner its own triangle closes, and stays one stroke.
            let steep = out[1].abs() > 0.5 * out[0].abs();
            let closed = cross < 0.0 && !rises_right(out) && !steep && g.on_cycle(n, &bridge);
            // ... unless the bottom runs on through a stroke crossing or standing on it to a free
            // tip: a frame's bottom ends at its right side, a 竖折's 横 runs out past it (母's in
            // 嗨 莓 毒, the last 折 of 凹's 横折折折 under the inner 竖): the cycle is closed by the
            // other strokes, not this corner.
            // (A 竖 that leans in as it runs down is a frame's side all the same (騖 鄖), and a
            // 横 runs out flat: a 捺 leaving a 撇's foot (攵 in 微) is steeper.)
            let runs_out = closed
                && is_free_tip(g, &basics[second.basic], !second.last)
                && crosses_junction(g, &basics[second.basic])
                && {
                    let (ci, so) = (chord_of(basics, first), chord_of(basics, second));
                    ci[0] < FRAME_SHU_ZHE_MIN_LEAN * ci[0].hypot(ci[1])
                        && so[1].abs() < RUN_OUT_MAX_SLOPE * so[0].abs()
                };
            shu_zhe_runs_out = runs_out;
            let frame = closed && !runs_out;
            // ... unless the 竖 starts at a corner (毌's and 母's where the 横折 starts, 弓's) and
            // leans out to the left as it runs down (a frame's left side stands upright or leans
            // in) into a heavy corner: a 竖折 closing a frame (母, 毌, 弓), and no box's side.
            let leaning =
                frame && g.nodes[end_node(&basics[first.basic], !first.last)].kind == NodeKind::Corner && {
                    let ci = chord_of(basics, first);
                    ci[0] < -FRAME_SHU_ZHE_MIN_LEAN * ci[0].hypot(ci[1])
                };
            let behind = if leaning { ink_behind_radii(dist, g, n, so) } else { 0.0 };
            if leaning && behind >= FRAME_SHU_ZHE_MIN_BEHIND_RADII {
                shu_zhe_frame = true;
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "frame_shu_zhe",
                        vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                        lazy_text!(
                            "B{} leans left as it runs down into corner N{n} of a closed frame and B{} leaves it to the right (turn {turn:.0}°), the ink reaching {behind:.1} radii behind the corner: a 竖折's heavy corner (母, 毌, 弓), not a frame's side and bottom",
                            first.basic, second.basic
                        ),
                    )
                    .at(at_px)
                    .angle(turn),
                );
            } else if frame {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "no_join_frame",
                        vec![format!("B{}", a.basic), format!("B{}", b.basic)],
                        lazy_text!(
                            "B{} and B{} meet at a corner turning {turn:.0}° counter-clockwise that closes a frame: two strokes",
                            first.basic, second.basic
                        ),
                    )
                    .at(at_px)
                    .angle(turn),
                );
                continue;
            }
        }
        // The box rules and the square corner below all read a sharp turn at a corner from down
        // to the right.
        let down_right_corner =
            !hook && turn > 45.0 && g.nodes[n].kind == NodeKind::Corner && down_then_right(into, out);
        let first_start = g.nodes[end_node(&basics[first.basic], !first.last)].kind;
        let hangs_into_run_out = down_right_corner
            && !shu_zhe_frame
            && first_start == NodeKind::Junction
            && is_free_tip(g, &basics[second.basic], !second.last)
            && crosses_junction(g, &basics[second.basic]);
        let side_leans_out = hangs_into_run_out && leans_out(chord_of(basics, first));
        if side_leans_out {
            log.push(
                Decision::new(
                    Stage::Connect,
                    "box_side_leans_out",
                    vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                    lazy_text!(
                        "B{} hangs from another stroke and runs down into corner N{n}, and B{} leaves it to the right past a stroke standing on it (turn {turn:.0}°), but B{} leans out to the left as it runs down: a 撇 (女's 撇点), not a box's side",
                        first.basic,
                        second.basic,
                        first.basic
                    ),
                )
                .at(at_px)
                .angle(turn),
            );
        }
        let box_rule = if !down_right_corner || shu_zhe_frame {
            None
        } else if hangs_into_run_out && !side_leans_out {
            // A 竖折's 竖 starts free (山, 凵) or where its stroke's 横 starts (匚): one hanging
            // from the middle of another stroke, turning into a 横 that runs on past a stroke
            // ending on it to a free tip, is a box's side and bottom (隹's left 竖 hangs from the
            // 撇, its right 竖 stands on the bottom 横): two strokes. A piece that leans out to
            // the left as it runs down is no box's side but a 撇 (女's 撇点, whose top touches
            // the stroke above it on thicker ink: 姜 接 毒): the turn is left to the rules below.
            Some((
                "no_join_box_side",
                lazy_text!(
                    "B{} hangs from another stroke and runs down into corner N{n}, and B{} leaves it to the right past a stroke standing on it (turn {turn:.0}°): a box's side and bottom (隹), two strokes",
                    first.basic,
                    second.basic
                ),
            ))
        } else if first_start != NodeKind::End
            && g.nodes[end_node(&basics[second.basic], !second.last)].kind == NodeKind::Corner
            && crosses_junction(g, &basics[first.basic])
        {
            // Nor is a 竖 that starts at another stroke and carries strokes standing on it a
            // 竖折's, when the 横 it turns into ends at a corner too: 臼's left side (its inner 横
            // stand on it) and its bottom. (A corner on a cycle was already kept apart by
            // `no_join_frame` above unless its bottom rises; this rule takes the open ones and
            // the rising bottoms.)
            Some((
                "no_join_box_corner",
                lazy_text!(
                    "B{} starts at another stroke, carries strokes standing on it and runs down into corner N{n}; B{} leaves it to the right to another corner (turn {turn:.0}°): a box's side and bottom (臼), two strokes",
                    first.basic,
                    second.basic
                ),
            ))
        } else {
            None
        };
        if let Some((rule, text)) = box_rule {
            log.push(
                Decision::new(
                    Stage::Connect,
                    rule,
                    vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                    text,
                )
                .at(at_px)
                .angle(turn),
            );
            continue;
        }
        // A 竖折 at a square corner is two strokes (臼's left 竖 and bottom 横 when the frame
        // does not close on the right).
        if down_right_corner {
            let behind = ink_behind_radii(dist, g, n, so);
            let light = behind < SQUARE_CORNER_MAX_BEHIND_RADII;
            // A 撇 turning into a piece that runs down to the right is 女's 撇点, however light
            // its corner (1 px thinner it shows 0.8 to 1.3 radii behind it).
            let pie_dian = light && pie_then_dian(chord_of(basics, first), leaving_chord(basics, second));
            let drop = if light && !pie_dian { turns_down_again(g, basics, second) } else { None };
            if pie_dian {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "pie_dian_corner",
                        vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                        lazy_text!(
                            "B{} leans out to the left as it runs down into corner N{n} and B{} leaves it down to the right (turn {turn:.0}°); the ink reaches only {behind:.1} radii behind the corner, but a 撇 turning into a descending piece is a 撇点 (女), not two strokes meeting square",
                            first.basic, second.basic
                        ),
                    )
                    .at(at_px)
                    .angle(turn),
                );
            } else if let Some(drop) = drop {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "zhe_zhe_corner",
                        vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                        lazy_text!(
                            "B{} runs down into corner N{n} and B{} leaves it to the right (turn {turn:.0}°); the ink reaches only {behind:.1} radii behind the corner, but B{} turns down again at its far end (a piece drops {:.0} px from it): a 竖折折's first corner",
                            first.basic, second.basic, second.basic, drop * scale
                        ),
                    )
                    .at(at_px)
                    .angle(turn),
                );
            } else if light {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "no_join_square_corner",
                        vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                        lazy_text!(
                            "B{} runs down into corner N{n} and B{} leaves it to the right (turn {turn:.0}°), but the ink reaches only {behind:.1} radii behind the corner (a 竖折's corner is heavier): two strokes meeting square",
                            first.basic, second.basic
                        ),
                    )
                    .at(at_px)
                    .angle(turn),
                );
                continue;
            }
        }
        // The two pieces' whole chords in writing direction (into the joint, then out of it), for
        // the rules below that read whole pieces.
        let ci = chord_of(basics, first);
        let co = leaving_chord(basics, second);
        // A 横撇's 横 runs free into its corner (又, 水, 夕; 夂's starts at the 撇 before it). In
        // 女 the 撇点 crosses the 横 and then the 撇 below the corner where they meet: a 横 that
        // was crossed before it turns into a 撇 at a corner closing a cycle is two strokes.
        if !hook
            && g.nodes[n].kind == NodeKind::Corner
            && flat_then_pie(ci, co)
            && g.on_cycle(n, &bridge)
            && crosses_junction(g, &basics[first.basic])
        {
            log.push(
                Decision::new(
                    Stage::Connect,
                    "no_join_crossed_heng_pie",
                    vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                    lazy_text!(
                        "B{} runs flat into corner N{n} after another stroke crossed it, and B{} leaves it down-left (turn {turn:.0}°) on a closed loop: a 横撇's 横 runs free, so a 横 and a 撇 (女), two strokes",
                        first.basic, second.basic
                    ),
                )
                .at(at_px)
                .angle(turn),
            );
            continue;
        }
        // A 撇 that ends on a frame's top-left corner, where a 竖 leaves straight down and a 横
        // to the right (鸟's short 撇 over its 横折钩 and 竖折折钩, 白's, 鬼's), is a stroke of
        // its own: it turns into neither (the tracer kept it from the 竖,
        // `trace::PIE_ON_CORNER_MIN_TURN_DEG`; a 撇折 turns at a corner of its own). The 撇 and
        // the piece leaving downwards are read as whole pieces (their chords: the 撇 is short
        // and its joint runs steeper, and 儿's 竖撇 leaving 充's 撇折 leaves straight down only at
        // the joint); the 横 by its joint's direction.
        if !hook
            && g.nodes[n].kind == NodeKind::Junction
            && flat_right(out)
            && pie_onto_frame_corner(
                chord_of(basics, first),
                out,
                ends_at(basics, n)
                    .into_iter()
                    .filter(|r| *r != first && *r != second)
                    .map(|r| leaving_chord(basics, r)),
            )
        {
            log.push(
                Decision::new(
                    Stage::Connect,
                    "no_join_pie_on_frame_corner",
                    vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                    lazy_text!(
                        "B{} runs down-left (a 撇) into junction N{n}, where another piece leaves straight down, and B{} leaves it flat to the right (turn {turn:.0}°): a 撇 ending on a frame's top-left corner (鸟, 白), two strokes",
                        first.basic, second.basic
                    ),
                )
                .at(at_px)
                .angle(turn),
            );
            continue;
        }
        // No compound stroke turns from a 撇 straight down: 了's and 子's 横撇 ends where the
        // 竖钩 starts (their skeletons bend there), two strokes.
        if !hook && turn > PIE_THEN_DOWN_MIN_TURN_DEG && pie_then_down(into, out) {
            log.push(
                Decision::new(
                    Stage::Connect,
                    "no_join_pie_then_down",
                    vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                    lazy_text!(
                        "B{} runs down-left (a 撇) into N{n} and B{} leaves it straight down (turn {turn:.0}°): no stroke turns so, two strokes",
                        first.basic, second.basic
                    ),
                )
                .at(at_px)
                .angle(turn),
            );
            continue;
        }
        // Nor from a 撇 into a piece running down-right steeper than about 20° (whole pieces,
        // their chords): 衤's 横撇 and its last 点, 豕, 的, 旅; 女's 撇点 turns flatter.
        if !hook {
            // ... and the 撇-then-down turn read from the chords too, at any turn (疗 喈: the
            // joint's directions bend towards each other there).
            if pie_then_steep_right(ci, co) || pie_then_down(ci, co) {
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "no_join_pie_then_na",
                        vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                        lazy_text!(
                            "B{} is a 撇 into N{n} and B{} runs on down-right steeply or straight down (turn {turn:.0}°): no stroke turns so, two strokes",
                            first.basic, second.basic
                        ),
                    )
                    .at(at_px)
                    .angle(turn),
                );
                continue;
            }
        }
        // Nor from a 提 into a 点 hanging down-right from its tip, ending free (虫, 公's 厶):
        // the 提 rises into the joint, no 横 does. A 点 short enough to read as a hook is no
        // exception: no stroke hooks off a 提 (虫 in 瞩 蜴 蜘).
        if is_free_tip(g, &basics[second.basic], !second.last) && ti_then_dot(into, ci, co) {
            log.push(
                Decision::new(
                    Stage::Connect,
                    "no_join_ti_then_dot",
                    vec![format!("B{}", first.basic), format!("B{}", second.basic)],
                    lazy_text!(
                        "B{} rises to the right into N{n} (a 提) and B{} hangs from its tip down-right to a free end (turn {turn:.0}°): a 提 and a 点 (虫), two strokes",
                        first.basic, second.basic
                    ),
                )
                .at(at_px)
                .angle(turn),
            );
            continue;
        }
        // A 竖提 (钅, 讠) turns from straight down sharply up to the right, often past the
        // largest turn: allowed up to TI_MAX_TURN_DEG.
        let ti = turn <= TI_MAX_TURN_DEG && down_then_rise(into, out);
        // ... or read from the whole pieces, the 提 ending free: the skeleton of a sharp 竖提
        // bends left into the corner (氏 in 昏 羝, 钅 in 铰), the joint's directions do not show
        // the 竖 running straight down.
        let ti_chords = !ti
            && !hook
            && turn > cfg.join_max_turn_deg
            && turn <= TI_MAX_TURN_DEG
            && down_then_rise(ci, co)
            && is_free_tip(g, &basics[second.basic], !second.last);
        let ok = turn <= cfg.join_max_turn_deg || hook || ti || ti_chords;
        if !ok {
            log.push(
                Decision::new(
                    Stage::Connect,
                    "no_join_turn",
                    vec![format!("B{}", a.basic), format!("B{}", b.basic)],
                    {
                        let max_turn = cfg.join_max_turn_deg;
                        lazy_text!(
                            "B{} and B{} meet at N{n} but turn {turn:.0}° (> {max_turn:.0}°) and neither is short: kept apart",
                            a.basic, b.basic
                        )
                    },
                )
                .at(at_px)
                .angle(turn),
            );
            continue;
        }
        let (ra, rb) = (find(&mut parent, a.basic), find(&mut parent, b.basic));
        if ra == rb {
            continue;
        }
        parent[ra] = rb;
        link[a.basic][a.last as usize] = Some((b, turn));
        link[b.basic][b.last as usize] = Some((a, turn));
        let what = if hook && back_by_chords && !shu_gou {
            let s = if la < lb { a.basic } else { b.basic };
            format!(
                "B{s} turns only {turn:.0}° from the other at the joint, where the skeleton rounds the corner, but {chord_turn:.0}° as whole pieces, and ends free at {:.2} of the other's length: a hook turning back (竖弯钩), joined",
                la.min(lb) / la.max(lb)
            )
        } else if hook && shu_gou {
            let (s, l) = if la < lb { (a.basic, b.basic) } else { (b.basic, a.basic) };
            format!(
                "B{s} leaves the foot of B{l}, which runs straight down, to the left and rising, and ends free; it is {:.2} of B{l}'s length (up to {SHU_GOU_RATIO}): a 竖钩's hook, joined",
                la.min(lb) / la.max(lb)
            )
        } else if hook {
            let s = if la < lb { a.basic } else { b.basic };
            format!(
                "B{s} is {:.2} of the median length and touches the other: joined as a hook",
                la.min(lb) / median
            )
        } else if let Some(t) = ti_start {
            format!(
                "B{t} rises steeply from the 竖's foot, much thicker there than at its tip: a 提 starting there, joined as 竖提"
            )
        } else if ti_chords {
            format!(
                "B{} runs straight down into the joint as a whole and B{} rises from it to the right to a free end (up to {TI_MAX_TURN_DEG:.0}°): a 竖提 whose skeleton bends into the corner, joined",
                first.basic, second.basic
            )
        } else if shu_zhe_runs_out {
            format!(
                "B{} runs down into a corner that closes a loop, but B{} leaves it flat to the right through a stroke crossing or standing on it to a free end: a frame's bottom stops at its right side, so a turn from down to the right whose 横 runs out (凹, 母), joined",
                first.basic, second.basic
            )
        } else if head {
            let s = if la < lb { a.basic } else { b.basic };
            format!(
                "B{s} is short but runs into the joint its own way while the other leaves it: joined as the stroke's head, not a hook"
            )
        } else if turn >= 30.0 {
            "join as 折".to_string()
        } else {
            "join as one smooth stroke".to_string()
        };
        log.push(
            Decision::new(
                Stage::Connect,
                if hook && shu_gou {
                    "join_shu_gou_hook"
                } else if hook && back_by_chords {
                    "hook_back_by_the_chords"
                } else if hook {
                    "join_hook"
                } else if ti_chords {
                    "shu_ti_by_the_chords"
                } else if shu_zhe_runs_out {
                    "shu_zhe_runs_out"
                } else {
                    "join_turn"
                },
                vec![format!("B{}", a.basic), format!("B{}", b.basic)],
                {
                    let node = if g.nodes[n].kind == NodeKind::Junction { "junction" } else { "corner" };
                    let within = g.nodes[n].radius * scale;
                    lazy_text!(
                        "{} of B{} meets the {} of B{} at {node} N{n} within {within:.1} px, turn {turn:.0}°: {what}",
                        if a.last { "end" } else { "start" },
                        a.basic,
                        if b.last { "end" } else { "start" },
                        b.basic,
                    )
                },
            )
            .at(at_px)
            .distance(g.nodes[n].radius * scale)
            .angle(turn),
        );
    }
    // Walk the chains.
    let mut used = knob;
    let mut strokes = Vec::new();
    let order: Vec<usize> = (0..basics.len())
        .filter(|&i| link[i][0].is_none() || link[i][1].is_none())
        .chain(0..basics.len())
        .collect();
    for s in order {
        if used[s] {
            continue;
        }
        // Start from the free end.
        let mut chain: Vec<BasicRef> = Vec::new();
        let mut turns: Vec<f64> = Vec::new();
        let mut cur = s;
        let mut reversed = link[s][0].is_some() && link[s][1].is_none();
        loop {
            used[cur] = true;
            chain.push(BasicRef { basic: cur, reversed });
            // Leaving through the end opposite to where we came in.
            let exit_last = !reversed;
            match link[cur][exit_last as usize] {
                Some((next, turn)) if !used[next.basic] => {
                    turns.push(turn);
                    reversed = next.last; // entering at its last pixel: walk it backwards
                    cur = next.basic;
                }
                _ => break,
            }
        }
        strokes.push(orient(g, chain, turns, basics, hook_len, cfg.hook_ratio, strokes.len(), log));
    }
    strokes
}

/// The ends of basic strokes longer than one pixel that lie at graph node `n`, in stroke order.
fn ends_at(basics: &[BasicStroke], n: usize) -> Vec<EndRef> {
    basics
        .iter()
        .flat_map(|b| {
            [false, true]
                .into_iter()
                .filter(move |&l| end_node(b, l) == n && b.pixels.len() > 1)
                .map(move |l| EndRef { basic: b.id, last: l })
        })
        .collect()
}

fn px_scale(b: &BasicStroke) -> f64 {
    if b.points_px.len() >= 2 && b.pixels.len() >= 2 {
        let dp = dist(b.points_px[0], b.points_px[b.points_px.len() - 1]);
        let (p, q) = (b.pixels[0], b.pixels[b.pixels.len() - 1]);
        let dw = (((p[0] - q[0]).pow(2) + (p[1] - q[1]).pow(2)) as f64).sqrt();
        if dw > 0.0 {
            return dp / dw;
        }
    }
    1.0
}

/// How much wider one end of a flat diagonal must be to be its start (a 提 or a flat 撇 starts
/// with the brush pressed and tapers away). A rising 横's end knob is no thicker than about 1.5×
/// its start: a tilted glyph's 横 (paper turned anticlockwise) must not be read from the knob.
const THICK_END_RATIO: f64 = 1.6;

/// A steep "/" piece (steeper than 35°) is a 撇, written downwards, unless its foot is at least
/// this many times wider than its top: then it is a 提 pressed in at the foot and flicked up to
/// a thin tip (氵's third stroke rises at 60–75°, 2–3.5× wider at its foot; a 撇 tapers the
/// other way, thin at its foot).
const STEEP_TI_RATIO: f64 = 2.0;

/// Steepest piece the steep-提 rule reads, |dy| / |dx| (about 79°): steeper "/" pieces are a 竖
/// or a 撇's head, written downwards, whatever their widths.
const STEEP_TI_MAX_SLOPE: f64 = 5.0;

/// Shortest piece the steep-提 rule reads, px of the 256 px work image (chord length, about 40
/// px of a glyph rendered at 256 px with its margin): a short
/// 撇 or 点 can end in a blunt, thick foot (杀 慰 県), a 提 of 氵 spans a third of the glyph.
const STEEP_TI_MIN_LEN_PX: f64 = 45.0;

/// A nearly flat "/" piece (8.5–15°, below the thick-end band of [`piece_direction`]) is read
/// from its thick end when setting a stroke's direction if that end is this many times wider ...
/// (禾 爫 系 夭's flat 撇, pressed at the right and tapering to the left; a 横's end knob is at
/// most about 2× its start) ...
const FLAT_PIE_RATIO: f64 = 2.2;

/// ... and at least this much wider, work px (a width difference survives thinner ink, where the
/// ratio of two thin ends grows: −2 px direction 0.993 → 0.987 on the ratio alone).
const FLAT_PIE_MIN_DIFF_PX: f64 = 7.0;

/// Flattest piece read by [`FLAT_PIE_RATIO`], |dy| / |dx| (about 8.5°).
const FLAT_PIE_MIN_SLOPE: f64 = 0.15;

/// Which rule sets the direction of a single piece ([`piece_direction`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PieceRule {
    /// The paper's rule: top to bottom for a vertical-ish piece, left to right for a
    /// horizontal-ish one (and a steep "/" piece is a 撇, written downwards).
    TopDownLeftRight,
    /// A flat "/" diagonal starts at its thick end (a 提 or a flat 撇).
    FlatThickEnd,
    /// A nearly flat "/" piece much wider at its right end: a flat 撇, written from there
    /// ([`stroke_piece_direction`] only). Widths at the right and left ends, px.
    FlatPie {
        /// Width at the right (upper) end, px.
        right_px: f64,
        /// Width at the left (lower) end, px.
        left_px: f64,
    },
    /// A long steep "/" piece much wider at its foot: a 提, written upwards. Widths at the foot
    /// and at the top, px (mean of each end quarter).
    SteepTi {
        /// Width at the lower-left end, px.
        foot_px: f64,
        /// Width at the upper-right end, px.
        top_px: f64,
    },
}

/// Whether a single piece, run from `a` to `b` with widths `wa`, `wb`, goes the writing way.
pub fn forward_piece(a: [f64; 2], b: [f64; 2], wa: f64, wb: f64) -> bool {
    piece_direction(a, b, wa, wb).0
}

/// Whether a single piece, run from `a` to `b` (work image px, y down) with end widths `wa`, `wb`
/// (px), goes the writing way, and the rule that says so.
pub fn piece_direction(a: [f64; 2], b: [f64; 2], wa: f64, wb: f64) -> (bool, PieceRule) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    if dx * dy < 0.0 {
        // A "/" piece: steeper than 35° it is a 撇, written downwards ...
        if dy.abs() > 0.7 * dx.abs() {
            // ... unless it is long, not too steep and much wider at its foot: a 提.
            let (foot_px, top_px) = if dy < 0.0 { (wa, wb) } else { (wb, wa) };
            if dy.abs() < STEEP_TI_MAX_SLOPE * dx.abs()
                && dx.hypot(dy) >= STEEP_TI_MIN_LEN_PX
                && foot_px > STEEP_TI_RATIO * top_px
            {
                return (dy < 0.0, PieceRule::SteepTi { foot_px, top_px });
            }
            return (dy > 0.0, PieceRule::TopDownLeftRight);
        }
        // Flatter: 提 (rising, starts bottom-left) or a flat 撇 (starts top-right): both
        // start at the thick end; if the width does not tell, left to right.
        if dy.abs() > 0.27 * dx.abs() {
            if wa > THICK_END_RATIO * wb {
                return (true, PieceRule::FlatThickEnd);
            }
            if wb > THICK_END_RATIO * wa {
                return (false, PieceRule::FlatThickEnd);
            }
        }
        return (dx > 0.0, PieceRule::TopDownLeftRight);
    }
    (if dx.abs() > dy.abs() { dx > 0.0 } else { dy > 0.0 }, PieceRule::TopDownLeftRight)
}

/// [`piece_direction`] as a stroke's direction reads it: a nearly flat "/" piece much wider at
/// its right end starts there (a flat 撇; a flat piece wider at its left end is read left to
/// right anyway). Points and widths in work px, as for [`piece_direction`]. Not used
/// for the joins: read into them it cost count_exact 0.758 → 0.747, as pieces written against
/// their new direction were kept apart.
pub fn stroke_piece_direction(a: [f64; 2], b: [f64; 2], wa: f64, wb: f64) -> (bool, PieceRule) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let band = dx * dy < 0.0 && dy.abs() <= 0.27 * dx.abs() && dy.abs() > FLAT_PIE_MIN_SLOPE * dx.abs();
    if band && (wa - wb).abs() >= FLAT_PIE_MIN_DIFF_PX {
        let (right_px, left_px) = if dx > 0.0 { (wb, wa) } else { (wa, wb) };
        if right_px > FLAT_PIE_RATIO * left_px {
            return (dx < 0.0, PieceRule::FlatPie { right_px, left_px });
        }
    }
    piece_direction(a, b, wa, wb)
}

/// The points and widths of basic stroke `b`, reversed if `reversed` (the pieces' own order in
/// a stroke). The hot paths ([`piece_rule`], `orient`) read them in place; this copy is the
/// reference their tests compare with.
#[cfg(test)]
fn piece_points(b: &BasicStroke, reversed: bool) -> (Vec<[f64; 2]>, Vec<f64>) {
    let mut p = b.points_px.clone();
    let mut w = b.width_px.clone();
    if reversed {
        p.reverse();
        w.reverse();
    }
    (p, w)
}

/// The points and widths (input image px) of the pieces of `chain` joined in order, each piece
/// read reversed where its reference says so (`piece_points`, read in place), a point that
/// repeats the previous one (a shared joint pixel) kept once.
fn chain_points(basics: &[BasicStroke], chain: &[BasicRef]) -> (Vec<[f64; 2]>, Vec<f64>) {
    // At most every point of every piece: room for them all at once.
    let n: usize =
        chain.iter().map(|r| basics[r.basic].points_px.len().min(basics[r.basic].width_px.len())).sum();
    let mut pts: Vec<[f64; 2]> = Vec::with_capacity(n);
    let mut wid: Vec<f64> = Vec::with_capacity(n);
    for r in chain {
        let b = &basics[r.basic];
        let (np, nw) = (b.points_px.len(), b.width_px.len());
        for i in 0..np.min(nw) {
            let (q, v) = if r.reversed {
                (b.points_px[np - 1 - i], b.width_px[nw - 1 - i])
            } else {
                (b.points_px[i], b.width_px[i])
            };
            if pts.last().is_some_and(|&l| dist(l, q) < 1e-9) {
                continue;
            }
            pts.push(q);
            wid.push(v);
        }
    }
    (pts, wid)
}

/// [`piece_direction`] (or, `for_stroke`, [`stroke_piece_direction`]) of basic stroke `b` run
/// reversed if `reversed`, measured in work px (its points and widths are input image px, and
/// the rules' lengths are work px), its two end widths each read `pad` work px wider
/// ([`usual_pen_pad`]); None for a piece of fewer than two points.
fn piece_rule(b: &BasicStroke, reversed: bool, for_stroke: bool, pad: f64) -> Option<(bool, PieceRule)> {
    // The ends and end widths of `piece_points(b, reversed)`, read without copying them.
    let p = &b.points_px;
    let (&first, &last) = (p.first()?, p.last()?);
    let (first, last) = if reversed { (last, first) } else { (first, last) };
    if p.len() < 2 {
        return None;
    }
    let k = 1.0 / px_scale(b);
    let (a, z) = ([first[0] * k, first[1] * k], [last[0] * k, last[1] * k]);
    let w = &b.width_px;
    let (wa, wz) = if reversed {
        (mean_width_reversed(w, true) * k, mean_width_reversed(w, false) * k)
    } else {
        (mean_width(w, true) * k, mean_width(w, false) * k)
    };
    let (wa, wz) = (wa + pad, wz + pad);
    Some(if for_stroke { stroke_piece_direction(a, z, wa, wz) } else { piece_direction(a, z, wa, wz) })
}

/// [`piece_direction`] of basic stroke `b` as traced, read by its shape alone (both end widths
/// taken equal): top to bottom, left to right, a steep "/" piece downwards.
fn piece_rule_plain(b: &BasicStroke) -> Option<bool> {
    let p = &b.points_px;
    let (&first, &last) = (p.first()?, p.last()?);
    if p.len() < 2 {
        return None;
    }
    Some(piece_direction(first, last, 1.0, 1.0).0)
}

/// How steeply the second piece of a 折's corner must leave it downwards to take a flat
/// piece read from its thick end at the corner as the 横 running into it
/// (`corner_knob_direction`): |dy| / |dx| of its chord (0.5: about 27° below the horizontal).
const CORNER_KNOB_MIN_DOWN: f64 = 0.5;

/// Steepest flat piece (|dy| / |dx| of its chord, about 20°) that a 折's corner re-reads as a
/// 横 running into it (`corner_knob_direction`): a 横 rises less, a 提 or a flat 撇 (which
/// does start at its thick end) more.
pub const CORNER_KNOB_MAX_SLOPE: f64 = 0.36;

/// Longest flat piece, work px (of the 256 px work image), that a 折's corner re-reads as a 横
/// running into it off thick ink (`corner_knob_direction`): the knob's press spans a few radii,
/// so the end quarter of a longer piece measures the stroke's own shape, not the corner's (the
/// re-read pieces of the unseen characters' gains as drawn and 1 or 2 px thinner are 22–76 work px
/// long; the losses as drawn 燭 蠹 119 and 126 work px). Thick ink, where the whole corner bulges,
/// has no such limit (session 21's rule).
const CORNER_KNOB_MAX_LEN_PX: f64 = 100.0;

/// A short name of a [`PieceRule`] for the decision log.
fn rule_name(r: PieceRule) -> &'static str {
    match r {
        PieceRule::TopDownLeftRight => "top to bottom, left to right",
        PieceRule::FlatThickEnd => "a flat diagonal from its thick end",
        PieceRule::FlatPie { .. } => "a flat 撇 from its thick right end",
        PieceRule::SteepTi { .. } => "a steep 提 from its thick foot",
    }
}

/// What a piece's end widths (full widths, work px) gain when read as the usual pen would have
/// drawn them: twice the graph's [`SkeletonGraph::width_deficit`] (0 where the line ends are
/// as wide as the usual pen's or wider; a clean glyph with thin ends gets a small pad too, about
/// 0.7 px per side on a quarter of the unseen characters). The end-width ratios of [`piece_direction`] ([`THICK_END_RATIO`],
/// [`STEEP_TI_RATIO`], [`FLAT_PIE_RATIO`]) grow as the ink thins while the brush's shape does
/// not: 2 px thinner, a 口's rising top (吱 咭) read from its corner as a flat diagonal's thick
/// end (its end widths 10.5 and 5.9 px, ratio 1.77, against 14.0 and 8.5 px as drawn) and its
/// 横折 was kept apart as written against its direction (`thin_pen_widths`). Read by the joins
/// only: read into a stroke's own direction too, it turned one of 採's strokes as drawn (its
/// ends are thin, the glyph is not) and changed no count.
fn usual_pen_pad(g: &SkeletonGraph) -> f64 {
    2.0 * g.width_deficit.max(0.0)
}

fn mean_width(w: &[f64], head: bool) -> f64 {
    let n = w.len();
    if n == 0 {
        return 0.0;
    }
    let k = (n / 4).max(1);
    let s: &[f64] = if head { &w[..k] } else { &w[n - k..] };
    s.iter().sum::<f64>() / s.len() as f64
}

/// [`mean_width`] of `w` reversed, summed in the reversed order (the same value to the bit).
fn mean_width_reversed(w: &[f64], head: bool) -> f64 {
    let n = w.len();
    if n == 0 {
        return 0.0;
    }
    let k = (n / 4).max(1);
    let s: &[f64] = if head { &w[n - k..] } else { &w[..k] };
    s.iter().rev().sum::<f64>() / s.len() as f64
}

/// Chooses the writing direction of a chain and builds the stroke.
#[allow(clippy::too_many_arguments)]
fn orient(
    g: &SkeletonGraph,
    mut chain: Vec<BasicRef>,
    mut turns: Vec<f64>,
    basics: &[BasicStroke],
    hook_len: f64,
    hook_ratio: f64,
    sid: usize,
    log: &mut Vec<Decision>,
) -> Stroke {
    // A short piece turning sharply off its neighbour at a chain end looks like a hook ...
    let hook_shape = |r: &BasicRef, nb: &BasicRef, turn: Option<&f64>| {
        let (l, ln) = (basics[r.basic].length, basics[nb.basic].length);
        let t = turn.copied().unwrap_or(0.0);
        t > ORIENT_HOOK_MIN_TURN_DEG && (l < hook_len || l < hook_ratio * ln)
    };
    // ... but a hook is its stroke's tip: the piece's outer end (its last traced pixel if
    // `outer_last`) is a line end. A short first piece that starts at a junction is the stroke's
    // start (丂, 亏, 弓: the 竖折折钩 leaves the 横 with a short rising piece).
    let n = chain.len();
    let ends = if n >= 2 {
        [
            (&chain[n - 1], &chain[n - 2], turns.last(), !chain[n - 1].reversed),
            (&chain[0], &chain[1], turns.first(), chain[0].reversed),
        ]
        .map(|(r, nb, t, outer_last)| {
            let shape = hook_shape(r, nb, t);
            let free = is_free_tip(g, &basics[r.basic], outer_last);
            if shape && !free {
                log.push(Decision::new(
                    Stage::Direction,
                    "no_hook_not_tip",
                    vec![format!("B{}", r.basic), format!("B{}", nb.basic)],
                    format!(
                        "S{sid}: B{} is short and turns sharply off B{}, but its outer end is a junction or corner, not a free tip: not a hook, the stroke's direction follows its pieces",
                        r.basic, nb.basic
                    ),
                ));
            }
            shape && free
        })
    } else {
        [false, false]
    };
    let [hook_last, hook_first] = ends;
    let names = chain.iter().map(|r| format!("B{}", r.basic)).collect::<Vec<_>>();
    let (flip, rule, why) = if hook_last != hook_first {
        (
            hook_first,
            "hook_last",
            format!("the hook B{} goes last", if hook_first { chain[0].basic } else { chain[n - 1].basic }),
        )
    } else {
        let mut score = 0.0;
        // A steep 提 read from its foot or a flat 撇 from its right end (named in the sentence if
        // the stroke ends up its way).
        let mut named: Vec<(usize, PieceRule, f64)> = Vec::new();
        for r in &chain {
            let b = &basics[r.basic];
            let Some((fw, rule)) = piece_rule(b, r.reversed, true, 0.0) else {
                continue;
            };
            let vote = if fw { b.length.max(1.0) } else { -b.length.max(1.0) };
            if matches!(rule, PieceRule::SteepTi { .. } | PieceRule::FlatPie { .. }) {
                named.push((r.basic, rule, vote));
            }
            score += vote;
        }
        // The sentence names such a piece only if its vote decided the direction.
        let decided = named.into_iter().find(|&(_, _, vote)| (score < 0.0) != (score - vote < 0.0));
        let (rule, why) = match decided {
            Some((basic, PieceRule::SteepTi { foot_px, top_px }, _)) => (
                "steep_ti_thick_foot",
                format!(
                    "B{basic} rises steeply to the right and is {:.1}× wider at its foot than at its top ({foot_px:.1} against {top_px:.1} px): a 提, written upwards from its foot",
                    foot_px / top_px.max(1e-9)
                ),
            ),
            Some((basic, PieceRule::FlatPie { right_px, left_px }, _)) => (
                "flat_pie_thick_end",
                format!(
                    "B{basic} falls gently to the left and is {:.1}× wider at its right end ({right_px:.1} against {left_px:.1} px): a flat 撇, written from its right end",
                    right_px / left_px.max(1e-9)
                ),
            ),
            _ => (
                "top_down_left_right",
                "pieces run top-to-bottom / left-to-right (a flat diagonal from its thick end)".to_string(),
            ),
        };
        (score < 0.0, rule, why)
    };
    if flip {
        chain.reverse();
        for r in &mut chain {
            r.reversed = !r.reversed;
        }
        turns.reverse();
    }
    let (pts, wid) = chain_points(basics, &chain);
    let (points_px, width_px) = if pts.len() >= 2 { resample_step(&pts, &wid, 1.0) } else { (pts, wid) };
    let len: f64 = chain.iter().map(|r| basics[r.basic].length).sum();
    let kind = if chain.len() == 1 {
        if len < hook_len { "dot" } else { "line" }
    } else {
        // After the flip a hook, if either end had one, is the last piece.
        let hook = hook_last || hook_first;
        let bend = turns.iter().any(|&t| t >= 30.0);
        match (bend, hook) {
            (_, true) if chain.len() > 2 => "折钩",
            (_, true) => "钩",
            (true, false) => "折",
            (false, false) => "line",
        }
    };
    log.push(Decision::new(Stage::Direction, rule, names, {
        let (pieces, start) = (chain.clone(), points_px.first().copied().unwrap_or([0.0; 2]));
        lazy_text!(
            "S{sid} ({kind}, {}): {why}; starts at ({:.0}, {:.0})",
            pieces
                .iter()
                .map(|r| format!("B{}{}", r.basic, if r.reversed { "↺" } else { "" }))
                .collect::<Vec<_>>()
                .join("+"),
            start[0],
            start[1]
        )
    }));
    Stroke { points_px, width_px, basic: chain, kind: kind.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pie_ends_on_a_frame_corner_where_a_shu_leaves_straight_down() {
        // 鸭's 鸟 (image px, y down): the 撇's chord runs (-37, 47) into the junction, the 横
        // leaves (12, -3) and the 竖's chord leaves (0, 110) straight down: the 撇 ends there.
        let (into, heng) = ([-37.0, 47.0], [12.0, -3.0]);
        assert!(pie_onto_frame_corner(into, heng, [[0.0, 110.0]].into_iter()));
        // 充's 撇折: the piece leaving down is 儿's 竖撇, whose chord leans well out to the left.
        assert!(!pie_onto_frame_corner(into, heng, [[-50.0, 90.0]].into_iter()));
        // No piece leaving down, or the second piece rising steeply (a 提): no frame corner.
        assert!(!pie_onto_frame_corner(into, heng, std::iter::empty()));
        assert!(!pie_onto_frame_corner(into, [12.0, -9.0], [[0.0, 110.0]].into_iter()));
        // A 竖 arriving (no 撇) is left to the other rules.
        assert!(!pie_onto_frame_corner([-3.0, 50.0], heng, [[0.0, 110.0]].into_iter()));
    }

    #[test]
    fn a_pie_into_a_piece_descending_to_the_right_is_a_pie_dian() {
        // Chords in writing direction (image px, y down): 女's 撇 runs (-30, 115) into the
        // corner; its 点 leaves (40, 12), 17° down to the right: a 撇点.
        let pie = [-30.0, 115.0];
        assert!(pie_then_dian(pie, [40.0, 12.0]));
        // A piece leaving flat or rising (a 横 meeting a 撇's foot square) is not.
        assert!(!pie_then_dian(pie, [40.0, 4.0]) && !pie_then_dian(pie, [40.0, -6.0]));
        // Nor one leaving to the left, or after an upright side (a box's corner).
        assert!(!pie_then_dian(pie, [-40.0, 12.0]) && !pie_then_dian([0.0, 115.0], [40.0, 12.0]));
        // After a 撇 27° or more off vertical, a piece steeper than about 20° is kept apart by
        // `no_join_pie_then_na` (衤's 横撇 and 点) and not read as a 撇点 either.
        assert!(!pie_then_dian([-70.0, 100.0], [40.0, 20.0]));
        assert!(pie_then_dian([-70.0, 100.0], [40.0, 12.0]));
    }

    #[test]
    fn a_box_side_stands_upright_or_leans_in_a_pie_leans_out() {
        // Chords as written downwards (image px, y down), from 姜 at +1 px: 女's 撇 runs
        // (-30, 115), 14.6° out to the left; a box's side stands upright (隹) or leans in (騖).
        assert!(leans_out([-30.0, 115.0]), "女's 撇");
        assert!(!leans_out([0.0, 80.0]), "an upright side");
        assert!(!leans_out([6.0, 80.0]), "a side leaning in");
        // The limit is FRAME_SHU_ZHE_MIN_LEAN of the chord's length (about 5.7°).
        assert!(!leans_out([-0.09, 0.996]) && leans_out([-0.11, 0.994]));
    }

    /// `piece_rule` as it was: on the reversed copy of the piece.
    fn piece_rule_on_copy(b: &BasicStroke, reversed: bool, for_stroke: bool) -> Option<(bool, PieceRule)> {
        let (p, w) = piece_points(b, reversed);
        let (&first, &last) = (p.first()?, p.last()?);
        if p.len() < 2 {
            return None;
        }
        let k = 1.0 / px_scale(b);
        let (a, z) = ([first[0] * k, first[1] * k], [last[0] * k, last[1] * k]);
        let (wa, wz) = (mean_width(&w, true) * k, mean_width(&w, false) * k);
        Some(if for_stroke { stroke_piece_direction(a, z, wa, wz) } else { piece_direction(a, z, wa, wz) })
    }

    /// A basic stroke of `n` pixels (a random 8-connected walk from `start`, work px) with
    /// random widths, its points and widths in input image px at `scale` image px per work px.
    fn random_piece(rng: &mut fastrand::Rng, n: usize, start: [i32; 2], scale: f64) -> BasicStroke {
        let [mut x, mut y] = start;
        let mut pixels = Vec::new();
        for _ in 0..n {
            pixels.push([x, y]);
            x += rng.i32(-1..=1);
            y += rng.i32(-1..=1);
        }
        BasicStroke {
            id: 0,
            points_px: pixels.iter().map(|p| [p[0] as f64 * scale, p[1] as f64 * scale]).collect(),
            width_px: (0..n).map(|_| (1.0 + 12.0 * rng.f64()) * scale).collect(),
            d_history: vec![[0, 0]; n],
            start_node: 0,
            end_node: 1,
            stop: crate::strokes::trace::StopReason::EndPoint,
            start_edge: 0,
            end_edge: 0,
            start_partner: None,
            end_partner: None,
            length: crate::strokes::graph::chain_length(&pixels),
            pixels,
        }
    }

    #[test]
    fn chain_points_read_in_place_match_the_reversed_copies() {
        let mut rng = fastrand::Rng::with_seed(5);
        let mut joints = 0;
        for _ in 0..300 {
            // Pieces that meet end to end (the joint pixel shared, as the tracer leaves them),
            // of random lengths (one-pixel dots too) and random reading directions.
            let scale = 0.5 + rng.f64();
            let mut basics: Vec<BasicStroke> = Vec::new();
            let mut chain: Vec<BasicRef> = Vec::new();
            let mut at = [rng.i32(0..200), rng.i32(0..200)];
            for i in 0..rng.usize(1..5) {
                let n = rng.usize(1..25);
                let mut b = random_piece(&mut rng, n, at, scale);
                at = b.pixels[b.pixels.len() - 1];
                let reversed = rng.bool();
                if reversed {
                    // Stored the other way round, so that the chain reads it backwards.
                    b.points_px.reverse();
                    b.width_px.reverse();
                }
                if rng.u8(0..8) == 0 {
                    b.width_px.pop(); // a width list one short: both read up to the shorter
                }
                basics.push(b);
                chain.push(BasicRef { basic: i, reversed });
                joints += i.min(1);
            }
            let (mut want_p, mut want_w): (Vec<[f64; 2]>, Vec<f64>) = (Vec::new(), Vec::new());
            for r in &chain {
                let (p, w) = piece_points(&basics[r.basic], r.reversed);
                for (q, v) in p.into_iter().zip(w) {
                    if want_p.last().is_some_and(|&l| dist(l, q) < 1e-9) {
                        continue;
                    }
                    want_p.push(q);
                    want_w.push(v);
                }
            }
            let (got_p, got_w) = chain_points(&basics, &chain);
            assert_eq!(got_p, want_p);
            assert_eq!(
                got_w.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                want_w.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
        }
        assert!(joints > 200, "the test must see joints ({joints})");
    }

    #[test]
    fn thin_ink_reads_its_end_widths_as_the_usual_pen() {
        // 吱's 口 top 2 px thinner, traced from its corner (work px): a flat diagonal whose
        // corner end is 1.77x its start reads from that end; with the ends 1.33 px short of the
        // usual pen on each side, both read 2.67 px wider and it runs left to right.
        let g = SkeletonGraph { width_deficit: 4.0 / 3.0, ..Default::default() };
        let pad = usual_pen_pad(&g);
        assert!((pad - 8.0 / 3.0).abs() < 1e-12);
        let (corner, start) = ([76.7, 86.3], [39.1, 97.2]);
        assert_eq!(piece_direction(corner, start, 10.45, 5.91), (true, PieceRule::FlatThickEnd));
        assert_eq!(
            piece_direction(corner, start, 10.45 + pad, 5.91 + pad),
            (false, PieceRule::TopDownLeftRight)
        );
        // The usual or a thicker pen: no pad.
        assert_eq!(usual_pen_pad(&SkeletonGraph::default()), 0.0);
        assert_eq!(usual_pen_pad(&SkeletonGraph { width_deficit: -1.0, ..Default::default() }), 0.0);
    }

    #[test]
    fn reversed_mean_widths_and_piece_rules_match_the_reversed_copy() {
        let mut rng = fastrand::Rng::with_seed(3);
        for n in 0..60 {
            let w: Vec<f64> = (0..n).map(|_| 0.5 + 9.0 * rng.f64()).collect();
            let r: Vec<f64> = w.iter().rev().copied().collect();
            for head in [true, false] {
                assert_eq!(mean_width_reversed(&w, head).to_bits(), mean_width(&r, head).to_bits());
            }
        }
        // Pieces of random shapes and widths (a dot of one pixel too), every way round.
        for k in 0..400 {
            let (start, scale) = ([rng.i32(0..200), rng.i32(0..200)], 0.5 + rng.f64());
            let b = random_piece(&mut rng, 1 + k % 30, start, scale);
            for (reversed, for_stroke) in [(false, false), (true, false), (false, true), (true, true)] {
                assert_eq!(
                    piece_rule(&b, reversed, for_stroke, 0.0),
                    piece_rule_on_copy(&b, reversed, for_stroke)
                );
            }
        }
    }

    #[test]
    fn no_hook_rises_straight_up_off_a_flat_piece() {
        // 山: the 竖折's 横 runs right, the right 竖 read from the joint runs up.
        assert!(flat_then_up([100.0, 5.0], [2.0, -40.0]));
        // A 斜钩 runs down-right into its hook: allowed.
        assert!(!flat_then_up([80.0, 120.0], [2.0, -40.0]));
        // A 横钩 turns down-left: allowed.
        assert!(!flat_then_up([100.0, 5.0], [-20.0, 20.0]));
        // Running left, or a hook up and to the side, is not this turn.
        assert!(!flat_then_up([-100.0, 5.0], [2.0, -40.0]));
        assert!(!flat_then_up([100.0, 5.0], [30.0, -40.0]));
    }

    #[test]
    fn a_hook_turns_back_at_the_joint_or_as_whole_pieces() {
        // 碗's 竖弯钩: 49° at the rounded joint, about 139° between the chords.
        assert!(turns_back(49.0, 139.0));
        assert!(turns_back(60.0, 40.0));
        // A piece running on nearly straight both ways is no hook.
        assert!(!turns_back(30.0, 35.0));
        assert!(!turns_back(HOOK_BACK_MIN_TURN_DEG, HOOK_BACK_MIN_TURN_DEG));
    }

    #[test]
    fn ink_run_stops_at_the_background() {
        // A 5 × 3 map with ink in columns 0..=2.
        let w = 5;
        let dist: Vec<f32> = (0..15).map(|i| if i % w <= 2 { 1.0 } else { 0.0 }).collect();
        assert_eq!(ink_run(&dist, w, [0.0, 1.0], [1.0, 0.0]), 2.5);
        assert_eq!(ink_run(&dist, w, [2.0, 1.0], [-1.0, 0.0]), 2.5);
        // Leaving the map ends the run; a zero direction runs nowhere.
        assert_eq!(ink_run(&dist, w, [1.0, 1.0], [0.0, 1.0]), 1.5);
        assert_eq!(ink_run(&dist, w, [1.0, 1.0], [0.0, 0.0]), 0.0);
    }

    #[test]
    fn shu_zhe_turns_down_then_right() {
        assert!(down_then_right([3.0, 40.0], [50.0, -4.0]));
        // A 横折 (right, then down) or a 竖 into a 撇 is not this turn.
        assert!(!down_then_right([50.0, 0.0], [0.0, 40.0]));
        assert!(!down_then_right([3.0, 40.0], [-30.0, 30.0]));
    }

    #[test]
    fn a_pie_does_not_turn_into_a_steep_down_right_piece() {
        // 衤: the 横撇's 撇 runs down-left, the last 点 down-right at 45°.
        assert!(pie_then_steep_right([-20.0, 16.0], [14.0, 14.0]));
        // 女's 撇点: the second half runs right, flatter than 20°.
        assert!(!pie_then_steep_right([-30.0, 40.0], [60.0, 15.0]));
        // A steep 撇 (within 27° of vertical) is not a 撇 here.
        assert!(!pie_then_steep_right([-10.0, 40.0], [14.0, 14.0]));
    }

    #[test]
    fn shu_gou_turns_down_then_rises_left() {
        // 了's 竖钩: straight down, then the hook leaves the foot to the left, rising about 18°.
        assert!(down_then_rise_left([-2.0, 50.0], [-30.0, -10.0]));
        // A flat piece to the left (口's bottom 横 read from the right 竖's foot) does not rise.
        assert!(!down_then_rise_left([-2.0, 50.0], [-30.0, 1.0]));
        // Nor is a steep rise (a piece running back up, over 45°) or a slanting first piece.
        assert!(!down_then_rise_left([-2.0, 50.0], [-10.0, -30.0]));
        assert!(!down_then_rise_left([-30.0, 50.0], [-30.0, -10.0]));
        // A 竖提 rises to the right.
        assert!(!down_then_rise_left([-2.0, 50.0], [30.0, -10.0]));
    }

    #[test]
    fn a_heng_turns_into_a_pie() {
        // 女's 横 (or a 横撇's) runs right, the 撇 leaves the corner down-left.
        assert!(flat_then_pie([90.0, -12.0], [-58.0, 81.0]));
        // A 横折's 竖 leaning a little left is no 撇.
        assert!(!flat_then_pie([90.0, -12.0], [-10.0, 90.0]));
        // A steep first piece is no 横; a piece down-right is no 撇.
        assert!(!flat_then_pie([20.0, 60.0], [-58.0, 81.0]));
        assert!(!flat_then_pie([90.0, -12.0], [58.0, 81.0]));
    }

    #[test]
    fn a_ti_does_not_turn_into_the_dot_at_its_tip() {
        // 虫: the 提 rises into the joint (about 35° there), the 点 leaves it down-right.
        assert!(ti_then_dot([81.0, -58.0], [96.0, -28.0], [49.0, 87.0]));
        // A 横折's 横 runs into its shoulder flat (a little up: about 11°): one stroke.
        assert!(!ti_then_dot([96.0, -20.0], [98.0, -19.0], [56.0, 82.0]));
        // The piece after a 提 running straight down (within about 11°) is no 点.
        assert!(!ti_then_dot([81.0, -58.0], [96.0, -28.0], [10.0, 99.0]));
        // A piece falling into the joint is no 提.
        assert!(!ti_then_dot([81.0, 58.0], [96.0, 28.0], [49.0, 87.0]));
        // Nor one that only rises at the joint while its whole chord falls (a 横's end bent up).
        assert!(!ti_then_dot([81.0, -58.0], [96.0, 28.0], [49.0, 87.0]));
    }

    #[test]
    fn ti_halves_rise_right_and_thin_towards_the_tip() {
        let (tip, start) = ([6.0; 8], [12.0; 8]);
        // 扌's 提: the upper-right half runs down-left into the crossing, the lower-left half's
        // chord runs up-right into it; the start is twice as thick as the tip.
        assert!(ti_halves([-84.0, 54.0], &tip, [85.0, -52.0], &start));
        // Thin at the start: two strokes (a stroke ending and another starting).
        assert!(!ti_halves([-84.0, 54.0], &start, [85.0, -52.0], &tip));
        // A vertical (stacked 土's 竖) or a down-right diagonal (捺) is no 提.
        assert!(!ti_halves([0.0, 90.0], &tip, [0.0, -90.0], &start));
        assert!(!ti_halves([84.0, 54.0], &tip, [-85.0, -52.0], &start));
    }

    #[test]
    fn pie_halves_lean_and_bend_left() {
        let bend = |ca: [f64; 2], cb: [f64; 2]| angle_between(ca, [-cb[0], -cb[1]]);
        // 奩's 大: the upper half runs down into the crossing leaning a little left, the lower
        // half leaves it down-left to the 撇's tail (its chord points back up-right).
        let (upper, lower) = ([-15.0, 87.0], [165.0, -180.0]);
        assert!(pie_halves(upper, lower, bend(upper, lower)));
        assert!(pie_halves(lower, upper, bend(lower, upper)));
        // 溘: 土's 竖 runs straight down (or leaning right) into the 横, 厶's 撇 starts under it.
        for upper in [[0.0, 160.0], [8.0, 160.0]] {
            assert!(!pie_halves(upper, [40.0, -60.0], bend(upper, [40.0, -60.0])));
        }
        // Bending right (a 撇 does not straighten towards vertical), or a 捺 leaving it.
        let (upper, lower) = ([-60.0, 80.0], [10.0, -90.0]);
        assert!(!pie_halves(upper, lower, bend(upper, lower)));
        assert!(!pie_halves([-15.0, 87.0], [-120.0, -120.0], bend([-15.0, 87.0], [-120.0, -120.0])));
        // In line (a straight 撇 the pairing would have paired) or turning too far.
        let (upper, lower) = ([-50.0, 87.0], [100.0, -174.0]);
        assert!(!pie_halves(upper, lower, bend(upper, lower)));
        let (upper, lower) = ([-5.0, 87.0], [180.0, -20.0]);
        assert!(!pie_halves(upper, lower, bend(upper, lower)));
    }

    #[test]
    fn an_entry_knob_at_the_junction_keeps_the_pie_halves_apart() {
        let trace = |rule: &str, n: &str| {
            let node = n.to_string();
            Decision::new(Stage::Trace, rule, vec![n.to_string()], lazy_text!("junction {node}"))
        };
        // 辫 at +1 px: the pairing kept the two pieces apart at N42 by the lower one's entry knob.
        let log = vec![
            trace("entry_knob", "N42"),
            trace("entry_bend", "N7"),
            trace("taper_touch", "N9"),
            trace("knob_bend", "N11"),
        ];
        assert!(kept_apart_at(&log, 42));
        assert!(kept_apart_at(&log, 7));
        // A weaker bend with a slightly wider start (土 over 龰 1 px thicker) is an entry knob too.
        assert!(kept_apart_at(&log, 11));
        // A stroke's end touching there (thick ink): not one 撇 through it either.
        assert!(kept_apart_at(&log, 9));
        // Another junction's knob, or another rule at this one, does not count.
        assert!(!kept_apart_at(&log, 4));
        assert!(!kept_apart_at(&[trace("knob_on_shared_branch", "N42")], 42));
    }

    #[test]
    fn a_frame_side_foot_then_a_pie() {
        // 日 over 儿 (境): the side runs straight down, the 撇 leaves 39° off vertical, the
        // bottom runs flat to the right.
        assert!(side_foot_then_pie([2.0, 46.0], [-73.0, 59.0], [50.0, 1.0]));
        // 門's left 竖 runs on straight down past its 日's bottom: no 撇.
        assert!(!side_foot_then_pie([2.0, 46.0], [-5.0, 90.0], [50.0, 1.0]));
        // A side leaning well off vertical, or a third branch that is no flat bottom.
        assert!(!side_foot_then_pie([-30.0, 46.0], [-73.0, 59.0], [50.0, 1.0]));
        assert!(!side_foot_then_pie([2.0, 46.0], [-73.0, 59.0], [30.0, 40.0]));
        assert!(!side_foot_then_pie([2.0, 46.0], [-73.0, 59.0], [-50.0, 1.0]));
    }

    #[test]
    fn a_pie_takes_no_hook_back_to_the_left() {
        // A 撇 about 28° off vertical, the short piece leaving its foot left and rising 20°.
        assert!(pie_then_back_left([-47.0, 87.0], [-94.0, -34.0]));
        // 刀's 横折钩 leans about 20°: its hook stays.
        assert!(!pie_then_back_left([-34.0, 94.0], [-92.0, -38.0]));
        // A hook rising steeply (over 45°) is not read by this rule.
        assert!(!pie_then_back_left([-47.0, 87.0], [-22.0, -97.0]));
    }

    #[test]
    fn a_flat_piece_does_not_turn_back_up_left_into_a_hook() {
        // 厶: the 撇折's rising end runs right, the dot read from it runs back up-left.
        assert!(flat_then_back_up([60.0, -10.0], [-10.0, -16.0]));
        // A 横钩 turns down-left: allowed.
        assert!(!flat_then_back_up([100.0, 5.0], [-20.0, 20.0]));
        // A 竖钩's hook after a vertical piece is not this turn.
        assert!(!flat_then_back_up([2.0, 100.0], [-20.0, -5.0]));
    }

    #[test]
    fn a_ti_does_not_turn_back_up_left_into_a_hook() {
        // 糸's second 提 rises about 30° and the 点 at its tip leaves it back up-left.
        assert!(rise_then_back_up([60.0, -35.0], [-6.0, -12.0]));
        // Steeper than TI_BACK_MAX_RISE_DEG: not read as a 提 here.
        assert!(!rise_then_back_up([20.0, -60.0], [-6.0, -12.0]));
        // A 横折钩's 竖 runs down into its hook: not this turn.
        assert!(!rise_then_back_up([5.0, 100.0], [-20.0, -10.0]));
        // A 提 running on up-right: no turn back.
        assert!(!rise_then_back_up([60.0, -35.0], [6.0, -12.0]));
    }
}
