//! Basic-stroke tracing, paper §III-A. From an unvisited end point (top-left first) the tracer
//! walks the skeleton pixel by pixel, updating the direction vector D = (v, h) by Table I for
//! every step (v > 0 down, h > 0 right; Table I adds the unit step to D, so the update is
//! computed as D += (dy, dx) by [`step_update`], tested equal to [`table_i`] of the neighbour
//! for all eight). Where the skeleton branches it searches the neighbouring
//! branches in the order of their alignment with D (Fig. 6: aligned first, never backwards) and
//! takes the best one within [`ALIGN_MAX_DEG`] (at a corner also of the direction just before
//! it, [`arrival_dir`]), consuming its pixels; so a trace crosses an
//! intersection straight on. At a junction the branches are first paired by the local geometry
//! ([`junction_pairs`]: the straightest pair first), and only the branch paired with the one the
//! trace arrived on is a legal continuation; so a stroke does not run on into another that merely
//! starts at its side. It stops when no unconsumed, paired and aligned continuation is found.
//! Pixels are work px; the output points are mapped to input image px.

use serde::{Deserialize, Serialize};

use super::connect::{CORNER_KNOB_MAX_SLOPE, PIE_THEN_DOWN_MIN_TURN_DEG, flat_right, pie_then_down};
use super::decision::{Decision, Stage};
use super::graph::{NodeKind, SkeletonGraph, angle_between, chain_length};
use crate::glyph::Similarity;
use crate::lazy_text;

/// Largest angle between D and a branch for the trace to continue into it, degrees. Fig. 6
/// never searches backwards; beyond 45° a branch is another basic stroke.
pub const ALIGN_MAX_DEG: f64 = 45.0;

/// Table I: the update of D = (v, h) for the neighbour P_x found (x = 1..8: P1 above P0, then
/// clockwise). Returns (Δv, Δh).
pub const fn table_i(x: usize) -> (i32, i32) {
    match x {
        1 => (-1, 0),
        2 => (-1, 1),
        3 => (0, 1),
        4 => (1, 1),
        5 => (1, 0),
        6 => (1, -1),
        7 => (0, -1),
        8 => (-1, -1),
        _ => (0, 0),
    }
}

/// Which neighbour P_x (1..8) a unit step (dx, dy) reaches (y down); 0 if not a unit step. The
/// reference [`step_update`] is tested against (`table_i(neighbour_index(dx, dy))`).
pub const fn neighbour_index(dx: i32, dy: i32) -> usize {
    match (dx, dy) {
        (0, -1) => 1,
        (1, -1) => 2,
        (1, 0) => 3,
        (1, 1) => 4,
        (0, 1) => 5,
        (-1, 1) => 6,
        (-1, 0) => 7,
        (-1, -1) => 8,
        _ => 0,
    }
}

/// Table I's update of D for a step (dx, dy) (y down): `table_i(neighbour_index(dx, dy))`
/// without the two lookups. A unit step changes v by dy and h by dx; any other step (none, or
/// longer than one pixel) changes nothing.
pub const fn step_update(dx: i32, dy: i32) -> (i32, i32) {
    if dx.unsigned_abs() <= 1 && dy.unsigned_abs() <= 1 { (dy, dx) } else { (0, 0) }
}

/// Fig. 6 as we read it: the neighbours P_x to search for direction vector D, most aligned first,
/// only those strictly less than 90° from D (never backwards). D = (0, 0) searches all eight.
pub fn search_order(d: (i32, i32)) -> Vec<usize> {
    let (v, h) = d;
    let mut xs: Vec<(usize, f64)> = (1..=8)
        .filter_map(|x| {
            let (dv, dh) = table_i(x);
            if v == 0 && h == 0 {
                return Some((x, 0.0));
            }
            let dot = (dv * v + dh * h) as f64;
            if dot <= 0.0 {
                return None;
            }
            let cos = dot / (((dv * dv + dh * dh) as f64).sqrt() * ((v * v + h * h) as f64).sqrt());
            Some((x, -cos))
        })
        .collect();
    xs.sort_by(|a, b| a.1.total_cmp(&b.1));
    xs.into_iter().map(|(x, _)| x).collect()
}

/// Largest deviation from straight on (degrees) for two branches of a junction to be paired:
/// beyond it neither is the other's continuation, as for the trace's D ([`ALIGN_MAX_DEG`]).
pub const PAIR_MAX_DEG: f64 = ALIGN_MAX_DEG;

/// ... but at a junction of three branches on thick ink ([`SkeletonGraph::thick_ink`]) two
/// branches pair up to this deviation from straight on (degrees): the thicker pen widens the
/// junction's blob where a stroke ends on another, and the through stroke's skeleton bends
/// further towards the ending one inside it, so its two halves leave the blob farther from
/// straight on. Chosen on the unseen +1 px tuning split (bench index not 4 mod 5; 5665
/// characters right at 45°, 5653 at 40°, 5669 at 50°, 5670 at 55°, 5669 at 60°). The rules
/// that keep a pair apart ([`pie_then_down_pair`], the entry knob and bend) still read only up
/// to [`PAIR_MAX_DEG`]; the pair is logged in `junction_pairs` with the wider limit named.
pub const PAIR_MAX_THICK_TEE_DEG: f64 = 55.0;

/// The largest deviation from straight on (degrees) of a pair at a junction of `k` branches:
/// [`PAIR_MAX_THICK_TEE_DEG`] at three branches on thick ink, [`PAIR_MAX_DEG`] otherwise.
pub fn pair_max_deg(thick_ink: bool, k: usize) -> f64 {
    if thick_ink && k == 3 { PAIR_MAX_THICK_TEE_DEG } else { PAIR_MAX_DEG }
}

/// Direction of branch `e` leaving junction `n`, measured just outside the junction blob: from
/// the first pixel a node radius away from the centre to the pixel a stroke width further on
/// (work px). Inside the blob the thinned skeleton bends towards the other branches.
pub fn branch_dir(g: &SkeletonGraph, e: usize, n: usize) -> [f64; 2] {
    branch_ray(g, e, n).1
}

/// The pixels of edge `e` read from node `n` (as [`SkeletonGraph::oriented`] gives them), without
/// copying them: the branch measures read each pixel once or look up a few.
#[derive(Clone, Copy)]
struct Branch<'a> {
    px: &'a [[i32; 2]],
    /// Whether the edge starts at the node (read forwards).
    fwd: bool,
}

impl<'a> Branch<'a> {
    fn of(g: &'a SkeletonGraph, e: usize, n: usize) -> Self {
        let ed = &g.edges[e];
        Branch { px: &ed.pixels, fwd: ed.a == n }
    }

    fn len(&self) -> usize {
        self.px.len()
    }

    /// The `k`-th pixel from the node.
    fn at(&self, k: usize) -> [i32; 2] {
        if self.fwd { self.px[k] } else { self.px[self.px.len() - 1 - k] }
    }

    /// The pixel farthest from the node (the first one for a single pixel; panics on none, as
    /// indexing the oriented copy did).
    fn last(&self) -> [i32; 2] {
        self.at(self.px.len().saturating_sub(1))
    }

    fn iter(self) -> impl Iterator<Item = [i32; 2]> + Clone + 'a {
        (0..self.px.len()).map(move |k| self.at(k))
    }
}

/// Where branch `e` leaves junction `n` (its first pixel outside the junction, work px) and its
/// direction there (see [`branch_dir`]).
pub fn branch_ray(g: &SkeletonGraph, e: usize, n: usize) -> ([f64; 2], [f64; 2]) {
    let p = Branch::of(g, e, n);
    let c = g.nodes[n].centre;
    let r0 = g.nodes[n].radius.max(1.0);
    let span = (2.0 * g.median_radius).max(4.0);
    let d = |q: [i32; 2]| px_distance(q, c);
    let last = p.last();
    let a = p.iter().find(|&q| d(q) >= r0).unwrap_or(last);
    let b = p.iter().find(|&q| d(q) >= r0 + span).unwrap_or(last);
    let v = [(b[0] - a[0]) as f64, (b[1] - a[1]) as f64];
    let dir = if v[0] == 0.0 && v[1] == 0.0 { [last[0] as f64 - c[0], last[1] as f64 - c[1]] } else { v };
    ([a[0] as f64, a[1] as f64], dir)
}

/// Two branches of a junction whose lines pass farther apart than this many median stroke
/// radii (their mean offset, at the junction's edge) are not one stroke running straight
/// through, however parallel: two strokes meeting a third from either side (蚩: 山's middle
/// 竖 and 虫's 竖 at the long 横).
pub const PAIR_MAX_OFFSET_RADII: f64 = 1.5;

/// ... but never less than this, work px (thin strokes' small radii).
pub const PAIR_MIN_OFFSET_PX: f64 = 8.0;

/// Lateral offset of two branches leaving a junction at `a` and `b` with directions `da`,
/// `db` (work px): the mean distance of each start from the other's line.
pub fn branch_offset(a: [f64; 2], da: [f64; 2], b: [f64; 2], db: [f64; 2]) -> f64 {
    let v = [b[0] - a[0], b[1] - a[1]];
    let perp = |d: [f64; 2]| {
        let l = d[0].hypot(d[1]).max(1e-9);
        (v[0] * d[1] - v[1] * d[0]).abs() / l
    };
    0.5 * (perp(da) + perp(db))
}

/// Two branches whose near rays pass farther apart than the offset limit
/// ([`PAIR_MAX_OFFSET_RADII`]) still pair when their far lines ([`branch_far_dir`]) deviate at
/// most this much from straight on (degrees) and pass within the limit: inside a wide junction
/// (merged from a crossing and the fork of a 撇 below it, 木 in 杉 柯 株) the skeleton of the
/// 竖's lower half swings towards the 撇 just outside the blob, so its near ray leans and its
/// line misses the upper half's by more than the limit, though the 竖 runs straight on further
/// out. Two strokes meeting a third from either side (蚩) stay apart: their far lines are as
/// far apart as their near ones. Such a pair is not read for an entry knob (see [`pairing`]).
pub const FAR_INLINE_MAX_DEV_DEG: f64 = 10.0;

/// ... and the junction has at least this many branches: a crossing merged with the fork of a
/// 撇 (and a 点 or 捺) just below it. At four, starts that far apart are two strokes side by
/// side.
pub const FAR_INLINE_MIN_BRANCHES: usize = 5;

/// ... and the first far line runs within this of vertical (degrees): the rule is about 竖
/// (豕's last 撇 and its long one meet the 弯钩 from either side nearly in line, but apart).
pub const FAR_INLINE_MAX_TILT_DEG: f64 = 30.0;

/// The deviation from straight on (degrees) of two branches leaving a junction at `a` and `b`
/// (their near points, work px) whose near rays pass too far apart, if they run in line
/// further out (see [`FAR_INLINE_MAX_DEV_DEG`]): `fa`, `fb` their far lines' directions (work
/// px, y down). In line means: `fa` within [`FAR_INLINE_MAX_TILT_DEG`] of vertical (the first
/// branch in the junction's order; the other's tilt differs by at most the deviation), the two
/// within [`FAR_INLINE_MAX_DEV_DEG`] of straight on, and the lines through the near points
/// along the far directions within `max_offset` (work px) of each other ([`branch_offset`]).
pub fn far_in_line(a: [f64; 2], b: [f64; 2], fa: [f64; 2], fb: [f64; 2], max_offset: f64) -> Option<f64> {
    // A zero direction (a far line not measured) has no tilt or deviation to read.
    if fa[0].hypot(fa[1]) == 0.0 || fb[0].hypot(fb[1]) == 0.0 {
        return None;
    }
    let tilt = tilt_deg(fa);
    let dev = angle_between(fa, [-fb[0], -fb[1]]);
    (tilt <= FAR_INLINE_MAX_TILT_DEG
        && dev <= FAR_INLINE_MAX_DEV_DEG
        && branch_offset(a, fa, b, fb) <= max_offset)
        .then_some(dev)
}

/// A stroke ending on a 横 from above and another starting under it, nearly in line (圭 in 挂,
/// 洼, 蚩: the upper 土's 竖 and the lower one's), are told from one 竖 crossing the 横 by the
/// lower one's entry knob (a Kai 竖 starts pressed in, wider than it runs on): its half width
/// just outside the junction exceeds the upper branch's by at least this, work px. A difference
/// (not a ratio) does not change when all strokes get thicker or thinner.
pub const ENTRY_MIN_WIDER_PX: f64 = 1.25;

/// ... and the two bend at least this much from straight on (degrees): a 竖 that crosses runs
/// on straighter (the knob pulls the skeleton's start sideways).
pub const ENTRY_MIN_DEV_DEG: f64 = 12.0;

/// ... or at least this much (degrees) on thick ink ([`SkeletonGraph::thick_ink`]) at a
/// junction of four branches, where a thicker pen, eroded back, rounds the knob off and the
/// lower stroke's skeleton swings less aside (哥, 趄: the lower 竖 under the 横 bends 7–8° at
/// +1 px where it bent 13–19° as drawn). Chosen from the 801's pairs at +1 and +2 px that meet
/// the knob's other limits on thick ink at such a junction, labelled by the reference stroke
/// under each branch: one stroke running through bends under 6° in 52 of 60 pairs (none from 6°
/// to 8°, 4 from 6° to 12°, which this limit now keeps apart), two strokes 6° or more in 57 of 62
/// (11 of them under the usual 12°).
pub const ENTRY_MIN_DEV_THICK_DEG: f64 = 6.0;

/// ... and they run within this of vertical (degrees): the rule is about 竖.
pub const ENTRY_MAX_TILT_DEG: f64 = 30.0;

/// ... and both branches are at least this long (work px): a shorter one is a stroke end's
/// serif, whose width says nothing.
pub const ENTRY_MIN_BRANCH_PX: f64 = 15.0;

/// Mean half width (work px) of branch `e` of junction `n` just outside it: over its pixels
/// from the node radius out to two median radii further (at least 4 px); None if it has none.
/// `dist`: half widths of the work image.
pub fn branch_near_width(g: &SkeletonGraph, dist: &[f32], e: usize, n: usize) -> Option<f64> {
    let c = g.nodes[n].centre;
    let r0 = g.nodes[n].radius.max(1.0);
    let span = (2.0 * g.median_radius).max(4.0);
    let w = g.work_width;
    let (mut sum, mut k) = (0.0, 0usize);
    for q in Branch::of(g, e, n).iter() {
        let d = ((q[0] as f64 - c[0]).powi(2) + (q[1] as f64 - c[1]).powi(2)).sqrt();
        if d >= r0 && d < r0 + span {
            let i = q[1] as usize * w + q[0] as usize;
            sum += dist.get(i).copied().unwrap_or(0.0) as f64;
            k += 1;
        }
    }
    (k > 0).then(|| sum / k as f64)
}

/// A branch whose half width where it leaves a junction is under this fraction of its widest
/// further out is a stroke's end touching the junction's stroke, not a stroke running on through
/// it (a thicker pen joins a tapering or rounded end to the stroke beside it: 豕's 撇 tips, 洼's
/// lower 竖 under the 横 it touches): such a branch pairs with no other (`taper_touch`).
/// Chosen from the pairings of the 801 at 0, +1 and +2 px, labelled by the reference stroke
/// under each branch, before the rule was run: the smaller ratio of a pair's two branches is
/// under 0.55 for 22 / 7 / 5 of about 5400 pairs of one stroke (0.4 / 0.13 / 0.09 %) and for 3 /
/// 12 / 22 of the 12 / 62 / 138 pairs of two strokes at a gap the thicker pen closed.
pub const TAPER_MAX_RATIO: f64 = 0.55;

/// On ink as drawn (not [`SkeletonGraph::thick_ink`]) the taper rule reads only a 撇's tail at a
/// junction of at least this many branches: 豕's short upper-right 撇 ends on the 弯钩 nearly in
/// line with the long 撇 that starts on the other side of it (家 豚 逐 琢 隊 遂 象), and the
/// tracer ran on from one into the other.
pub const PIE_TAIL_MIN_BRANCHES: usize = 4;

/// ... where the upper branch leaves the junction up to the right, between these angles above
/// the horizontal (degrees; 37–45° in those characters): the pair runs as a 撇. The upper
/// branch narrows into the junction ([`branch_taper`] under [`TAPER_MAX_RATIO`]: 0.37–0.52 for
/// those 撇s' tails), the lower one does not (a 撇's thick start, 1.0–1.1).
pub const PIE_TAIL_DEG: [f64; 2] = [25.0, 65.0];

/// Whether two branches leaving a junction `da`, `db` (near directions, work px, y down) with
/// taper ratios `taper(0)`, `taper(1)` ([`branch_taper`], read only once the upper branch's
/// angle qualifies, and the far one's only if the upper one tapers) are a 撇's tail ending there and another stroke
/// leaving on the far side (see [`PIE_TAIL_MIN_BRANCHES`]): the tail's index (0: `da`, 1: `db`)
/// and its ratio.
/// A far branch whose taper cannot be read (`None`) counts as not tapering. The pair is
/// recorded as a [`TaperTouch`] and logged as `taper_touch`, so the connection step treats the
/// junction as one where the pairing kept strokes apart (`kept_apart_at`, which also keeps it
/// from reading a 撇 crossing there).
pub fn pie_tail(
    da: [f64; 2],
    db: [f64; 2],
    mut taper: impl FnMut(usize) -> Option<f64>,
) -> Option<(usize, f64)> {
    let (up, du) = if da[1] < 0.0 { (0, da) } else { (1, db) };
    let rise = (-du[1]).atan2(du[0]).to_degrees();
    if !(PIE_TAIL_DEG[0]..=PIE_TAIL_DEG[1]).contains(&rise) {
        return None;
    }
    let tapers = |r: f64| r < TAPER_MAX_RATIO;
    let tu = taper(up).filter(|&r| tapers(r))?;
    (!taper(1 - up).is_some_and(tapers)).then_some((up, tu))
}

/// The rule reads a glyph only when its ink is at least this much (fraction of the work size:
/// 0.75 px per 256 px) wider on each side than the usual pen for its skeleton
/// ([`crate::glyph::pen::PenWidth::excess_px`]): with the usual pen a branch narrowing into a
/// junction is as the font drew it (馬's foot, 酉's corner; without the gate the clean 801 lost
/// 15 characters and won 13). The excess is 0.00 ± 0.42 px on the 801 as drawn (95th
/// percentile 0.74 px; 0.66 px on the 8773 unseen) and 1.04 ± 0.46 px at +1 px: 4.7 % of the
/// clean glyphs (3.2 % of the unseen) are over 0.75 px, 25 % of the +1 px glyphs and 1 % of the
/// +2 px ones under it. A first gate at 0.5 px, where the two distributions cross, set before
/// the rule was run, still cost 1–3 characters on every clean row (the 801, ±1°, 128 and 512
/// px, −8°, noise, UKai); 0.75 px, the clean 95th percentile, was then measured once.
pub const TAPER_MIN_EXCESS_FRAC: f64 = 0.75 / 256.0;

/// Where [`branch_taper`] reads the widths further out: at these multiples of the span (a
/// stroke width, two median half widths, at least 4 px) beyond the junction's radius.
const TAPER_FAR_SPANS: [f64; 4] = [0.5, 1.0, 1.5, 2.0];

/// The half width of branch `e` where it leaves junction `n` (its first pixel at the node's
/// radius from the centre) over the largest of the half widths further out
/// ([`TAPER_FAR_SPANS`]; each read at the first pixel that far from the centre, and only where
/// that distance is at least one median half width short of the branch's chain length and some
/// pixel reaches it, so that the read stays off the branch's far end); None with fewer than two
/// such reads, or if no pixel reaches the junction's radius. `dist`: half widths of the work
/// image.
pub fn branch_taper(g: &SkeletonGraph, dist: &[f32], e: usize, n: usize) -> Option<f64> {
    let p = Branch::of(g, e, n);
    if p.len() == 0 {
        return None;
    }
    let FarWindow { centre: c, r0, span, .. } = FarWindow::of(g, e, n, false);
    let len = chain_length(p.px);
    let w = g.work_width;
    let d = |q: [i32; 2]| px_distance(q, c);
    let pick = |rr: f64| p.iter().find(|&q| d(q) >= rr);
    let at = |q: [i32; 2]| dist.get(q[1] as usize * w + q[0] as usize).copied().unwrap_or(0.0) as f64;
    let (mut widest, mut reads) = (0.0f64, 0usize);
    for f in TAPER_FAR_SPANS {
        let rr = r0 + f * span;
        // A curved branch may never get that far from the centre: no read then (its last
        // pixel would be the next node's blob).
        if rr < len - g.median_radius
            && let Some(q) = pick(rr)
        {
            widest = widest.max(at(q));
            reads += 1;
        }
    }
    let leave = pick(r0)?;
    (reads >= 2 && widest > 0.0).then(|| at(leave) / widest)
}

/// How much wider (work px) the lower of two branches is than the upper one, if they are a
/// stroke ending at a junction and another starting there with an entry knob: `da` is the
/// first branch's direction leaving the junction (work px, y down), `wa`, `wb` the two near
/// half widths ([`branch_near_width`]), `dev` their deviation from straight on and `min_dev`
/// the least deviation that counts (degrees: [`ENTRY_MIN_DEV_DEG`], or
/// [`ENTRY_MIN_DEV_THICK_DEG`] on thick ink at a junction of four branches). See
/// [`ENTRY_MIN_WIDER_PX`], [`ENTRY_MAX_TILT_DEG`]; the caller checks the branch lengths.
pub fn entry_knob(da: [f64; 2], wa: f64, wb: f64, dev: f64, min_dev: f64) -> Option<f64> {
    let tilt = tilt_deg(da);
    if dev < min_dev || tilt > ENTRY_MAX_TILT_DEG {
        return None;
    }
    let (down, up) = if da[1] > 0.0 { (wa, wb) } else { (wb, wa) };
    (down - up >= ENTRY_MIN_WIDER_PX).then_some(down - up)
}

/// Whether the lower branch of an entry knob is the lower stroke's own: its far line
/// ([`branch_far_dir`], `lower_far`) exists, i.e. it runs on past the near window by at least
/// three pixels before its next node. A shorter branch is ink two strokes share up to the next
/// junction (石's 撇 crossing 口's top-left corner, 硐 礤 磁: 口's 竖 leaves the 撇 just below
/// it), so its width is theirs together, not a 竖's pressed-in entry.
pub fn knob_branch_reaches(lower_far: Option<[f64; 2]>) -> bool {
    lower_far.is_some()
}

/// Two steep branches crossing a 横 (a junction of four branches) whose lines further out run
/// on in line, but where the lower one bends at least this much (degrees) from its own line
/// just outside the junction while the upper one runs straight in, are a stroke ending on the
/// 横 and another starting under it (洼's stacked 土: the lower 竖 starts a little aside and
/// its skeleton swings over to the upper one's foot): a 竖 that crosses bends, if at all, on
/// both sides or on its upper one.
pub const BEND_LOWER_MIN_DEG: f64 = 12.0;

/// ... the upper branch bends at most this much from its own line (degrees) ...
pub const BEND_UPPER_MAX_DEG: f64 = 5.0;

/// ... and the two lines further out deviate at most this much from straight on (degrees).
pub const BEND_FAR_MAX_DEG: f64 = 6.0;

/// A weaker entry bend still keeps a pair apart when the lower branch also starts a little
/// wider ([`KNOB_BEND_MIN_WIDER_PX`]): the pair and the lower branch's own bend need only this
/// much (degrees), the upper one's limit staying [`BEND_UPPER_MAX_DEG`] and the far lines'
/// tightened to [`KNOB_BEND_FAR_MAX_DEG`]. A thicker pen rounds the lower 竖's pressed start (土
/// over 龰 in 赴 赵 趕 趙, 圭 in 畦: 1 px thicker it bends 8.7–11.7° and is 0.6–1.2 px wider,
/// under both [`BEND_LOWER_MIN_DEG`] and [`ENTRY_MIN_WIDER_PX`]); a 竖 crossing a 横 that bends
/// as much below is not wider there (氟 錾: 8.1–8.7° and 0.2–0.5 px narrower). On any ink (it
/// also fires on a few glyphs as drawn: 趟 尗).
pub const KNOB_BEND_MIN_DEG: f64 = 8.0;

/// ... and the lower branch's near half width exceeds the upper one's by at least this (work
/// px; 0.4 of [`ENTRY_MIN_WIDER_PX`]; a wider one is [`entry_knob`]'s to judge) ...
pub const KNOB_BEND_MIN_WIDER_PX: f64 = 0.5;

/// ... and the two lines further out deviate at most this much from straight on (degrees; a
/// stroke stacked under another is written on its line): with the weaker near signs a crossing
/// whose far lines are a little out of line and bend on both sides (酞's 大 under its 横 1 px
/// thicker: far lines 4.6° apart, the upper branch bending 4.6° too) is not taken; the unseen
/// gains' far lines were 0–2.4° apart.
pub const KNOB_BEND_FAR_MAX_DEG: f64 = 3.0;

/// The stroke the two end and start on is a 横 too ([`knob_bend`]'s sign with
/// [`upper_from_junction`]): the junction's other two branches leave it no steeper than a 横
/// (`crossing`: their near directions, y down; [`CORNER_KNOB_MAX_SLOPE`], about 20°). Where
/// 扌's 提 crosses its 竖钩 (担 at 128 px: 21° and 32°) the 竖钩 bends towards its hook below.
pub fn heng_crossing(crossing: [[f64; 2]; 2]) -> bool {
    // A zero direction (no pixels to read) is not a 横: `d[0]` must not vanish.
    crossing.iter().all(|d| d[0] != 0.0 && d[1].abs() <= CORNER_KNOB_MAX_SLOPE * d[0].abs())
}

/// At a junction of four branches, a 横 crossing a 竖 ([`heng_through_shu`]): the two branches
/// of the pair leave no steeper than a 横 ([`CORNER_KNOB_MAX_SLOPE`], about 20°) and the other two
/// leave within this many degrees of vertical and run on into each other (straight within the
/// pairing's limit). Such a 横 runs on through the 竖 even where one arm narrows into the
/// junction on thick ink: a short arm's widest read further out is its own start (a 横's pressed
/// entry), not a stroke's end pressed against the 竖 (肀's 横折 across 庸's 竖 in 傭 墉 慵 at +2 px:
/// 54 % against the 55 % of [`TAPER_MAX_RATIO`]). Two strokes flat on each side of one 竖 and in
/// line with each other are rare; a 竖 ending on a 横 and another starting under it (洼) is the
/// steep pair, which this leaves to the taper rule.
pub const TAPER_CROSS_SHU_MAX_TILT_DEG: f64 = 30.0;

/// ... and the 横's two arms within this many degrees of straight on (a 横 bends little where it
/// crosses; the limit of `ti_through_crossing`'s 提 in line). A pair bending more is as likely
/// two strokes meeting the 竖 from each side (爿's 提 and the 横 beside it in 寤: 19°, tuning
/// split of the unseen 8773 at +2 px).
pub const TAPER_CROSS_HENG_MAX_DEG: f64 = 12.0;

/// Whether branches `i`, `j` of a junction (`rays`: each branch's near start and direction, work
/// px, y down) are a 横 crossing a 竖 ([`TAPER_CROSS_SHU_MAX_TILT_DEG`]); `max_dev`: the pairing's
/// limit off straight, degrees. Only at a junction of four branches.
pub fn heng_through_shu(rays: &[([f64; 2], [f64; 2])], i: usize, j: usize, max_dev: f64) -> bool {
    let (4, Some(ri), Some(rj)) = (rays.len(), rays.get(i), rays.get(j)) else { return false };
    let mut o = rays.iter().enumerate().filter(|&(x, _)| x != i && x != j).map(|(_, r)| r.1);
    let (Some(a), Some(b)) = (o.next(), o.next()) else { return false };
    // A zero direction reads as vertical to `tilt_deg`: it is no 竖.
    let steep = |v: [f64; 2]| v[1] != 0.0 && tilt_deg(v) <= TAPER_CROSS_SHU_MAX_TILT_DEG;
    heng_crossing([ri.1, rj.1])
        && steep(a)
        && steep(b)
        && a[1] * b[1] < 0.0
        && angle_between(a, [-b[0], -b[1]]) < max_dev
}

/// Whether the upper branch `e` of junction `n` comes from another junction ([`knob_bend`]'s
/// last sign): the stroke ending on the 横 from above ran down through another crossing or
/// joint first (土's 竖 through its upper 横 in 赴 畦, every unseen gain 1 px thicker). A free
/// end just above the junction is a 竖's own head over the 横 it crosses (扌's 竖钩 in 担 at
/// 128 px, whose upsampled width and bend pass the other limits).
pub fn upper_from_junction(g: &SkeletonGraph, e: usize, n: usize) -> bool {
    let edge = &g.edges[e];
    let m = if edge.a == n { edge.b } else { edge.a };
    g.nodes.get(m).is_some_and(|node| m != n && node.alive && node.kind == NodeKind::Junction)
}

/// Direction (work px) of branch `e` of junction `n` further out: from its first to its last
/// pixel between one stroke width beyond the junction's edge and four median radii further;
/// None if fewer than three pixels lie there.
pub fn branch_far_dir(g: &SkeletonGraph, e: usize, n: usize) -> Option<[f64; 2]> {
    far_dir(g, e, n, false)
}

/// The far line of branch `e` of junction `n` (see [`branch_far_dir`]); with `guard_other`,
/// without the pixels within the radius and a stroke width of the branch's other node when that
/// is a junction or a corner.
fn far_dir(g: &SkeletonGraph, e: usize, n: usize, guard_other: bool) -> Option<[f64; 2]> {
    let win = FarWindow::of(g, e, n, guard_other);
    // The first and last of the pixels in the window, and how many there are.
    let (mut first, mut last, mut count) = ([0, 0], [0, 0], 0usize);
    for q in Branch::of(g, e, n).iter() {
        if win.holds(q) {
            if count == 0 {
                first = q;
            }
            last = q;
            count += 1;
        }
    }
    if count < 3 {
        return None;
    }
    let (a, b) = (first, last);
    Some([(b[0] - a[0]) as f64, (b[1] - a[1]) as f64])
}

/// The window of a branch's far line (work image px): the pixels of branch `e` leaving junction
/// `n` between `from` and `to` px of the junction's centre, the junction's radius `r0` (at least
/// 1 px) plus a span of two median half widths (at least 4 px) and four median half widths more;
/// with a guard, only those at least `guard` px (the other node's radius plus the span) from the
/// branch's other node when that is a junction or a corner (`guard` 0 otherwise).
struct FarWindow {
    centre: [f64; 2],
    r0: f64,
    span: f64,
    from: f64,
    to: f64,
    other_centre: [f64; 2],
    guard: f64,
}

impl FarWindow {
    /// The window of branch `e` leaving node `n`, guarded from the other node with `guard_other`.
    fn of(g: &SkeletonGraph, e: usize, n: usize, guard_other: bool) -> Self {
        let r0 = g.nodes[n].radius.max(1.0);
        let span = (2.0 * g.median_radius).max(4.0);
        let other = &g.nodes[g.other(e, n)];
        let guard = if guard_other && matches!(other.kind, NodeKind::Junction | NodeKind::Corner) {
            other.radius.max(1.0) + span
        } else {
            0.0
        };
        FarWindow {
            centre: g.nodes[n].centre,
            r0,
            span,
            from: r0 + span,
            to: r0 + span + 4.0 * g.median_radius,
            other_centre: other.centre,
            guard,
        }
    }

    /// Whether pixel `q` (work image px) lies in the window, guard included.
    fn holds(&self, q: [i32; 2]) -> bool {
        let dq = px_distance(q, self.centre);
        dq >= self.from && dq < self.to && px_distance(q, self.other_centre) >= self.guard
    }
}

/// The distance (px) from pixel `q` to point `c`, both work image px.
fn px_distance(q: [i32; 2], c: [f64; 2]) -> f64 {
    ((q[0] as f64 - c[0]).powi(2) + (q[1] as f64 - c[1]).powi(2)).sqrt()
}

/// What [`pairing`] measures of branch `e` of junction `n`, in one pass over its pixels: its
/// [`branch_ray`], [`branch_near_width`], [`branch_far_dir`] and (with `outer`)
/// [`branch_outer_dir`], each the same to the bit as the function's own.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BranchMeasures {
    ray: ([f64; 2], [f64; 2]),
    near_width: Option<f64>,
    far: Option<[f64; 2]>,
    outer: Option<[f64; 2]>,
}

/// The measures of branch `e` leaving node `n` in one pass (see [`BranchMeasures`]).
fn branch_measures(g: &SkeletonGraph, dist: &[f32], e: usize, n: usize, outer: bool) -> BranchMeasures {
    let FarWindow { centre: c, r0, span, from, to, other_centre, guard } = FarWindow::of(g, e, n, outer);
    let w = g.work_width;
    let d = px_distance;
    let p = Branch::of(g, e, n);
    let (mut ra, mut rb): (Option<[i32; 2]>, Option<[i32; 2]>) = (None, None);
    let (mut sum, mut k) = (0.0, 0usize);
    // First and last pixel and count of the far window, without and with the guard.
    let mut far: ([i32; 2], [i32; 2], usize) = ([0, 0], [0, 0], 0);
    let mut out: ([i32; 2], [i32; 2], usize) = ([0, 0], [0, 0], 0);
    let take = |win: &mut ([i32; 2], [i32; 2], usize), q: [i32; 2]| {
        if win.2 == 0 {
            win.0 = q;
        }
        win.1 = q;
        win.2 += 1;
    };
    for q in p.iter() {
        let dq = d(q, c);
        if ra.is_none() && dq >= r0 {
            ra = Some(q);
        }
        if rb.is_none() && dq >= r0 + span {
            rb = Some(q);
        }
        if dq >= r0 && dq < r0 + span {
            let i = q[1] as usize * w + q[0] as usize;
            sum += dist.get(i).copied().unwrap_or(0.0) as f64;
            k += 1;
        }
        if dq >= from && dq < to {
            // The plain far line has no guard (a distance is never below 0 nor NaN: node centres are
            // finite).
            take(&mut far, q);
            if outer && (guard == 0.0 || d(q, other_centre) >= guard) {
                take(&mut out, q);
            }
        }
    }
    let last = p.last();
    let (a, b) = (ra.unwrap_or(last), rb.unwrap_or(last));
    let v = [(b[0] - a[0]) as f64, (b[1] - a[1]) as f64];
    let dir = if v[0] == 0.0 && v[1] == 0.0 { [last[0] as f64 - c[0], last[1] as f64 - c[1]] } else { v };
    let line = |win: ([i32; 2], [i32; 2], usize)| {
        (win.2 >= 3).then(|| [(win.1[0] - win.0[0]) as f64, (win.1[1] - win.0[1]) as f64])
    };
    BranchMeasures {
        ray: ([a[0] as f64, a[1] as f64], dir),
        near_width: (k > 0).then(|| sum / k as f64),
        far: line(far),
        outer: if outer { line(out) } else { None },
    }
}

/// At a junction of this many branches (two strokes crossing, or one crossing and two meeting
/// it) a pair's deviation from straight on is ranked by the straighter of its near lines
/// ([`branch_ray`]) and its outer lines ([`branch_outer_dir`]): the junction's blob bends the
/// skeleton's last pixels towards the other stroke (石's 撇 at 口's top-left corner leaves the
/// blob 23° from 口's 竖 and 25° from its own lower part, but further out its two parts run
/// 15° apart and the 竖 30° from it). Elsewhere (3 branches: a stroke ending on another; 5 and
/// more: several strokes in one blob, whose outer lines reach other strokes) the near lines
/// alone rank. Only the ranking changes: a pair is still possible only within
/// [`PAIR_MAX_DEG`] of its near lines.
pub const OUTER_PAIR_BRANCHES: usize = 4;

/// Direction (work px) of branch `e` of junction `n` further out, as [`branch_far_dir`] (from
/// one stroke width beyond the junction's edge to four median radii further), but without the
/// pixels within the radius and a stroke width of the branch's other node when that is a
/// junction or a corner (a short branch's far pixels bend into the next junction); None if
/// fewer than three pixels are left.
pub fn branch_outer_dir(g: &SkeletonGraph, e: usize, n: usize) -> Option<[f64; 2]> {
    far_dir(g, e, n, true)
}

/// How much the lower of two steep branches bends from its own line just outside the
/// junction (degrees), if they are a stroke ending on a 横 and another starting under it
/// ([`BEND_LOWER_MIN_DEG`]): `da`, `db` the near directions leaving the junction, `fa`, `fb`
/// the far ones ([`branch_far_dir`]), all work px with y down; `dev` the near deviation from
/// straight on (degrees). The caller checks the junction's four branches and their lengths.
pub fn entry_bend(da: [f64; 2], db: [f64; 2], fa: [f64; 2], fb: [f64; 2], dev: f64) -> Option<f64> {
    bend_over(da, db, fa, fb, dev, ENTRY_MIN_DEV_DEG, BEND_LOWER_MIN_DEG, BEND_FAR_MAX_DEG)
}

/// The lower branch's bend (degrees) if the pair deviates at least `min_dev`, the lower
/// branch bends at least `min_lower` and the far lines at most `max_far` from straight on, while
/// the upper one stays within [`BEND_UPPER_MAX_DEG`] (other arguments as [`entry_bend`]).
#[allow(clippy::too_many_arguments)]
fn bend_over(
    da: [f64; 2],
    db: [f64; 2],
    fa: [f64; 2],
    fb: [f64; 2],
    dev: f64,
    min_dev: f64,
    min_lower: f64,
    max_far: f64,
) -> Option<f64> {
    let tilt = tilt_deg(da);
    if dev < min_dev || tilt > ENTRY_MAX_TILT_DEG || angle_between(fa, [-fb[0], -fb[1]]) > max_far {
        return None;
    }
    let (ka, kb) = (angle_between(da, fa), angle_between(db, fb));
    let (lower, upper) = if da[1] > 0.0 { (ka, kb) } else { (kb, ka) };
    (lower >= min_lower && upper <= BEND_UPPER_MAX_DEG).then_some(lower)
}

/// The lower branch's bend (degrees) if two steep branches are a stroke ending on a 横 and
/// another starting under it by a weaker bend and a slightly wider start together
/// ([`KNOB_BEND_MIN_DEG`], [`KNOB_BEND_MIN_WIDER_PX`]): arguments as [`entry_bend`], `wa`, `wb`
/// the two near half widths ([`branch_near_width`], work px).
pub fn knob_bend(
    da: [f64; 2],
    db: [f64; 2],
    fa: [f64; 2],
    fb: [f64; 2],
    dev: f64,
    wa: f64,
    wb: f64,
) -> Option<f64> {
    let (down, up) = if da[1] > 0.0 { (wa, wb) } else { (wb, wa) };
    if !(KNOB_BEND_MIN_WIDER_PX..ENTRY_MIN_WIDER_PX).contains(&(down - up)) {
        return None;
    }
    bend_over(da, db, fa, fb, dev, KNOB_BEND_MIN_DEG, KNOB_BEND_MIN_DEG, KNOB_BEND_FAR_MAX_DEG)
}

/// A pair of branches [`junction_pairs`] kept apart by [`entry_knob`]: junction, the upper
/// and the lower branch's edges, their deviation from straight on (degrees) and how much wider
/// the lower one is (work px).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntryKnob {
    /// Junction node.
    pub node: usize,
    /// Edge of the branch above (a stroke ends there).
    pub upper: usize,
    /// Edge of the branch below (a stroke starts there).
    pub lower: usize,
    /// Deviation from straight on, degrees.
    pub dev_deg: f64,
    /// Near half width of the lower branch minus the upper's, work px.
    pub wider_px: f64,
}

/// A pair of branches [`junction_pairs`] kept apart by [`entry_bend`]: junction, the upper and
/// the lower branch's edges, their deviation from straight on and the lower one's bend
/// (degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntryBend {
    /// Junction node.
    pub node: usize,
    /// Edge of the branch above (a stroke ends there).
    pub upper: usize,
    /// Edge of the branch below (a stroke starts there).
    pub lower: usize,
    /// Deviation from straight on, degrees.
    pub dev_deg: f64,
    /// The lower branch's bend from its own line further out, degrees.
    pub bend_deg: f64,
    /// Set when the bend is the weaker one of [`knob_bend`]: how much wider the lower branch
    /// starts, work px.
    pub wider_px: Option<f64>,
}

/// Whether two branches leaving a junction `da` and `db` (near directions, work px in the
/// upright frame, y down; [`branch_ray`]), `dev` degrees off straight on, are a 撇 arriving
/// from above (the upper branch leaves up to the right) and a 竖 leaving below, turning more
/// than the connection's [`PIE_THEN_DOWN_MIN_TURN_DEG`] (and less than [`PAIR_MAX_DEG`], past
/// which they are no pair anyway): a turn no compound stroke makes
/// ([`crate::strokes::connect::pie_then_down`]), so the pairing does not make it either: the 撇
/// runs on into the junction's other branches or ends there, and the 竖 starts (the 撇 on top
/// of 白 in 喈). Read on the near lines alone (a pair this rule refuses is not ranked by its
/// outer lines either); the connection reads the pieces' own directions and may still join
/// them as a 折 when those turn less.
pub fn pie_then_down_pair(da: [f64; 2], db: [f64; 2], dev: f64) -> bool {
    pie_then_down_pair_over(da, db, dev, PIE_THEN_DOWN_MIN_TURN_DEG)
}

/// [`pie_then_down_pair`] with its least turn `min_dev` (degrees) given: the usual
/// [`PIE_THEN_DOWN_MIN_TURN_DEG`], or [`PIE_ON_CORNER_MIN_TURN_DEG`] at a frame's top-left
/// corner (its third branch leaving flat to the right, `connect::flat_right`).
fn pie_then_down_pair_over(da: [f64; 2], db: [f64; 2], dev: f64, min_dev: f64) -> bool {
    let (up, down) = if da[1] < 0.0 { (da, db) } else { (db, da) };
    dev > min_dev && dev < PAIR_MAX_DEG && pie_then_down([-up[0], -up[1]], down)
}

/// How far direction `v` (work px, y down) tilts from the vertical, degrees (0 straight up or
/// down, 90 flat), whichever way it runs.
fn tilt_deg(v: [f64; 2]) -> f64 {
    v[0].abs().atan2(v[1].abs()).to_degrees()
}

/// At a junction of three branches whose third leaves to the right as a 横 (a frame's top-left
/// corner: 鸟's 横折钩 and 竖折折钩 start where its short 撇 ends, 白 and 鬼 likewise), a 撇
/// arriving from above and a 竖 leaving below are kept apart from this many degrees off
/// straight on: the 竖 starts at the corner with the 横, so a turn far under the usual
/// [`PIE_THEN_DOWN_MIN_TURN_DEG`] is already two strokes (鸟 on the right of 鸠 鸭 鹅, its 撇
/// 28° off the 竖). Only where the lower branch reaches past the near window
/// ([`knob_branch_reaches`]): a shorter one is ink the 撇 shares (石's 撇 over 口's corner).
pub const PIE_ON_CORNER_MIN_TURN_DEG: f64 = 20.0;

/// On thick ink ([`SkeletonGraph::thick_ink`]) the upper branch of an entry knob
/// ([`entry_knob`]) that starts at a node where another branch leaves up to the right between
/// this many degrees above the horizontal ...
pub const HEAD_PIE_MIN_DEG: f64 = 20.0;

/// ... and this many (a 撇 arriving from the upper right and ending there) is a stroke starting
/// under the 撇's end, not one ending on the junction below: 子's 竖钩 starts under its 横撇's
/// 撇 and crosses the 横 (好 孕 孟 籽), where the thicker pen presses the 竖钩 wider below the 横
/// than above it (1.25–1.4 work px at +2 px, bending 10–21°). The knob is not read there.
pub const HEAD_PIE_MAX_DEG: f64 = 70.0;

/// An entry knob [`junction_pairs`] did not read on thick ink ([`head_under_pie`]): junction,
/// the upper and lower branch's edges, the node where the upper one starts, the 撇's direction
/// there (degrees above the horizontal) and how much wider the lower branch is (work px).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadUnderPie {
    /// Junction node.
    pub node: usize,
    /// Edge of the branch above.
    pub upper: usize,
    /// Edge of the branch below.
    pub lower: usize,
    /// The upper branch's other node, where the 撇 ends.
    pub head: usize,
    /// The 撇's direction leaving that node, degrees above the horizontal.
    pub pie_deg: f64,
    /// Near half width of the lower branch minus the upper's, work px.
    pub wider_px: f64,
}

/// The upper branch `e` of an entry knob at junction `n`, if its other node is a junction or a
/// corner where another branch leaves up to the right within [`HEAD_PIE_MIN_DEG`] to
/// [`HEAD_PIE_MAX_DEG`] above the horizontal: that node and the 撇 branch's direction leaving
/// it, degrees above the horizontal (work px, y down).
pub fn head_under_pie(g: &SkeletonGraph, e: usize, n: usize) -> Option<(usize, f64)> {
    let edge = &g.edges[e];
    let m = if edge.a == n { edge.b } else { edge.a };
    let node = g.nodes.get(m)?;
    if m == n || !node.alive || !matches!(node.kind, NodeKind::Junction | NodeKind::Corner) {
        return None;
    }
    node.edges.iter().filter(|&&o| o != e && g.edges[o].alive && g.edges[o].a != g.edges[o].b).find_map(
        |&o| {
            let d = branch_dir(g, o, m);
            let up = (-d[1]).atan2(d[0]).to_degrees();
            (HEAD_PIE_MIN_DEG..=HEAD_PIE_MAX_DEG).contains(&up).then_some((m, up))
        },
    )
}

/// On thick ink ([`SkeletonGraph::thick_ink`]) a 撇 crossing a frame's top-left corner (石's 撇
/// over 口's corner, 砍 砧 碎) meets the frame's 竖 and 横 in one junction of this many branches:
/// the thicker pen merges the 撇's crossing of the 竖's top and its crossing of the 横's start.
/// The 撇's upper part then runs closer in line with the 竖 below than with its own lower part
/// (22° against 34° in 砍 at +2 px), and its lower part with the 横 (26°): both wrong pairs
/// ([`corner_crossing`]).
pub const CORNER_CROSS_BRANCHES: usize = 4;

/// The 撇's lower part at a crossed frame corner ([`corner_crossing`]) leaves the junction down
/// to the left at least this many degrees below the horizontal (a 横's left half runs flatter).
pub const CORNER_CROSS_PIE_MIN_DEG: f64 = 20.0;

/// Least deviation from straight on, degrees, of both wrong pairs at a crossed frame corner
/// ([`corner_crossing`]: the 撇's upper part and the 竖 below, its lower part and the 横): a 竖
/// crossing the corner runs straighter through it, and so does a 提 crossing a 竖 (扌). The
/// same 20° as [`PIE_ON_CORNER_MIN_TURN_DEG`] at the three-branch corner.
pub const CORNER_CROSS_MIN_DEV_DEG: f64 = 20.0;

/// A frame corner a 撇 crosses, found by [`corner_crossing`]: junction, and the edges of the
/// 撇's upper part, the frame's 竖, the 撇's lower part and the frame's 横.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerCrossing {
    /// Junction node.
    pub node: usize,
    /// Edges: the 撇's upper part, the 竖 below, the 撇's lower part, the 横 to the right.
    pub edges: [usize; 4],
    /// The same four as indices into the junction's branches.
    index: [usize; 4],
    /// Deviation from straight on of the 撇's upper part and the 竖, degrees.
    pub down_dev_deg: f64,
    /// Deviation from straight on of the 撇's lower part and the 横, degrees.
    pub flat_dev_deg: f64,
}

/// Whether the four branches `br` of junction `n` (near rays `rays`, far lines `far`; work px,
/// y down) are a 撇 crossing a frame's top-left corner ([`CORNER_CROSS_BRANCHES`]): one leaves
/// upwards (the 撇's upper part), one downwards within [`ENTRY_MAX_TILT_DEG`] of vertical and
/// reaching past the near window ([`knob_branch_reaches`]: the frame's 竖), one down to the
/// left at least [`CORNER_CROSS_PIE_MIN_DEG`] below the horizontal and further from vertical
/// (the 撇's lower part) and one flat to the right ([`flat_right`]: the frame's 横), and the
/// upper part turns into the 竖 by at least [`CORNER_CROSS_MIN_DEV_DEG`] (a 竖 crossing runs
/// straighter), and the lower part into the 横 likewise (a 提 crossing a 竖 runs straighter).
/// Then the 撇's parts are the pair, and the 竖 and the 横 start there: the caller keeps the
/// other two pairs apart.
pub fn corner_crossing(
    rays: &[([f64; 2], [f64; 2])],
    far: &[Option<[f64; 2]>],
    n: usize,
    br: &[usize],
) -> Option<CornerCrossing> {
    if rays.len() != CORNER_CROSS_BRANCHES {
        return None;
    }
    let d: Vec<[f64; 2]> = rays.iter().map(|r| r.1).collect();
    if d.iter().any(|v| !v[0].hypot(v[1]).is_normal()) {
        return None;
    }
    let below = |v: [f64; 2]| v[1].atan2(-v[0]).to_degrees();
    let one = |f: &dyn Fn(usize) -> bool| {
        let m: Vec<usize> = (0..d.len()).filter(|&x| f(x)).collect();
        (m.len() == 1).then(|| m[0])
    };
    let r = one(&|x| flat_right(d[x]))?;
    let dn = one(&|x| x != r && d[x][1] > 0.0 && tilt_deg(d[x]) <= ENTRY_MAX_TILT_DEG)?;
    let l = one(&|x| {
        x != r
            && x != dn
            && d[x][0] < 0.0
            && d[x][1] > 0.0
            && tilt_deg(d[x]) > ENTRY_MAX_TILT_DEG
            && below(d[x]) >= CORNER_CROSS_PIE_MIN_DEG
    })?;
    let u = (0..d.len()).find(|&x| x != r && x != dn && x != l)?;
    if d[u][1] >= 0.0 || !knob_branch_reaches(far[dn]) {
        return None;
    }
    let dev = |a: usize, b: usize| angle_between(d[a], [-d[b][0], -d[b][1]]);
    let (down_dev_deg, flat_dev_deg) = (dev(u, dn), dev(l, r));
    (down_dev_deg >= CORNER_CROSS_MIN_DEV_DEG && flat_dev_deg >= CORNER_CROSS_MIN_DEV_DEG).then_some(
        CornerCrossing {
            node: n,
            edges: [br[u], br[dn], br[l], br[r]],
            index: [u, dn, l, r],
            down_dev_deg,
            flat_dev_deg,
        },
    )
}

/// Two branches whose near rays pass too far apart but which may pair as their far lines run
/// in line ([`far_in_line`]): junction, the two edges, the near offset (work px) and the far
/// lines' deviation from straight on (degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FarInLine {
    /// Junction node.
    pub node: usize,
    /// The two branches' edges.
    pub edges: [usize; 2],
    /// Mean offset of the near rays' lines, work px.
    pub near_offset_px: f64,
    /// The far lines' deviation from straight on, degrees.
    pub far_dev_deg: f64,
}

/// A pair of branches [`junction_pairs`] kept apart as a 撇 arriving and a 竖 leaving (the test of
/// [`pie_then_down_pair`], from [`PIE_THEN_DOWN_MIN_TURN_DEG`] or at a frame's top-left corner
/// from [`PIE_ON_CORNER_MIN_TURN_DEG`]): junction, the
/// upper and the lower branch's edges and their deviation from straight on (degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PieThenDown {
    /// Junction node.
    pub node: usize,
    /// Edge of the branch above (the 撇).
    pub upper: usize,
    /// Edge of the branch below (the 竖).
    pub lower: usize,
    /// Deviation from straight on, degrees.
    pub dev_deg: f64,
    /// Whether only the frame corner's lower limit [`PIE_ON_CORNER_MIN_TURN_DEG`] kept it apart
    /// (its turn under the usual [`PIE_THEN_DOWN_MIN_TURN_DEG`]).
    pub on_corner: bool,
}

/// A pair of branches [`junction_pairs`] kept apart as a stroke's end touching
/// ([`TAPER_MAX_RATIO`]): junction, the two edges (the tapering one first), its width ratio and
/// the pair's deviation from straight on (degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaperTouch {
    /// Junction node.
    pub node: usize,
    /// The tapering branch's edge and the other's.
    pub edges: [usize; 2],
    /// The tapering branch's [`branch_taper`] ratio.
    pub ratio: f64,
    /// Deviation from straight on, degrees.
    pub dev_deg: f64,
}

/// A pair of branches that [`junction_pairs`] paired by their outer lines
/// ([`OUTER_PAIR_BRANCHES`]) and the near lines alone would not have: junction, the two edges
/// and their deviations from straight on near the junction and further out (degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OuterPair {
    /// Junction node.
    pub node: usize,
    /// The two branches' edges.
    pub edges: [usize; 2],
    /// Deviation from straight on of their near lines, degrees.
    pub near_deg: f64,
    /// Deviation from straight on of their outer lines, degrees.
    pub outer_deg: f64,
}

/// One branch of a junction: its edge and its partner's edge with the deviation from straight
/// on (degrees), if paired.
pub type BranchPair = (usize, Option<(usize, f64)>);

/// A turning stroke (竖提 as in 钅 饣 民, 撇折 as in 糸) thinned at a junction of three branches
/// leaves a foot: where it turns sharply, the skeleton runs on a little past the turn into the
/// ink of the corner and ends free there, and the turn's two pieces meet at a junction beside
/// it. The foot is that short free branch ([`corner_foot`]). This constant: the foot continues
/// the piece arriving from above within this many degrees of straight on.
pub const FOOT_MAX_IN_LINE_DEG: f64 = 30.0;

/// A foot ([`corner_foot`]) lies within this many degrees of straight on from the piece leaving
/// to the right: it points out of the corner between the two pieces.
pub const FOOT_MAX_SIDE_DEG: f64 = 60.0;

/// The turn at a foot ([`corner_foot`]) is sharp: the arriving and leaving pieces deviate from
/// straight on by at least this many degrees (they leave the junction less than 70° apart, a
/// 竖提's turn; a 竖 with a 横 starting at its side turns about 90°).
pub const FOOT_MIN_TURN_DEG: f64 = 110.0;

/// The piece arriving at a foot's junction ([`corner_foot`]) runs down: it leaves the junction
/// within this many degrees of straight up (image y flipped).
pub const FOOT_ARRIVAL_MAX_TILT_DEG: f64 = 60.0;

/// Lowest direction of the piece leaving a foot's junction to the right ([`corner_foot`]),
/// degrees above the horizontal (negative: below it; image y flipped).
pub const FOOT_LEAVE_MIN_DEG: f64 = -30.0;

/// Highest direction of the piece leaving a foot's junction to the right ([`corner_foot`]),
/// degrees above the horizontal (image y flipped): a turn written down and then to the right.
pub const FOOT_LEAVE_MAX_DEG: f64 = 60.0;

/// A foot ([`corner_foot`]) is at most this many junction radii long (the corner's ink reaches
/// about 1 / sin(35°) ≈ 1.7 radii past the turn for the sharpest, plus the brush's press;
/// measured 1.8–2.5 on the 801 glyphs).
pub const FOOT_MAX_LENGTH_RADII: f64 = 2.6;

/// A foot ([`corner_foot`]) is at least as wide as the glyph's strokes: its mean half width is
/// at least this many median half widths (the corner's ink, where a stroke's own end tapers;
/// measured 1.05–1.55 for the feet, 0.45–0.82 for the tapering ends that otherwise look alike).
pub const FOOT_MIN_WIDTH_RADII: f64 = 1.0;

/// Degrees by which two branches leaving one junction (directions, y down) deviate from
/// running straight on into each other.
fn off_straight_deg(a: [f64; 2], b: [f64; 2]) -> f64 {
    angle_between(a, [-b[0], -b[1]])
}

/// The two other branches of a foot's junction ([`corner_foot`], [`corner_knob_foot`]) as
/// (arriving piece, leaving piece, their indices 0 for `du` or 1 for `dv`): the arriving one is
/// the one the foot `dt` continues more nearly straight. None if any branch has no direction
/// (`angle_between` would read 0° to every other).
fn foot_pieces(dt: [f64; 2], du: [f64; 2], dv: [f64; 2]) -> Option<([f64; 2], [f64; 2], usize, usize)> {
    if [dt, du, dv].iter().any(|d| !d[0].hypot(d[1]).is_normal()) {
        return None;
    }
    Some(if off_straight_deg(dt, du) <= off_straight_deg(dt, dv) { (du, dv, 0, 1) } else { (dv, du, 1, 0) })
}

/// Whether a branch of a three-branch junction is the foot of a turning stroke: `dt` is its
/// direction leaving the junction, `du` and `dv` the other two branches' (all work px, y
/// down), `len` its length and `width` its mean half width (work px), `node_radius` the
/// junction's radius and `median_radius` the glyph's median half width (work px); the caller
/// checks that it ends free. Returns the edges' roles as (arriving piece, leaving piece)
/// indices 0 (`du`) or 1 (`dv`), if it is one. See [`FOOT_MAX_IN_LINE_DEG`] and the limits
/// after it.
pub fn corner_foot(
    dt: [f64; 2],
    du: [f64; 2],
    dv: [f64; 2],
    len: f64,
    width: f64,
    node_radius: f64,
    median_radius: f64,
) -> Option<(usize, usize)> {
    if len > FOOT_MAX_LENGTH_RADII * node_radius || width < FOOT_MIN_WIDTH_RADII * median_radius {
        return None;
    }
    let (up, side, ui, vi) = foot_pieces(dt, du, dv)?;
    let leave = -side[1].atan2(side[0]).to_degrees();
    let ok = off_straight_deg(dt, up) <= FOOT_MAX_IN_LINE_DEG
        && off_straight_deg(dt, side) <= FOOT_MAX_SIDE_DEG
        && off_straight_deg(up, side) >= FOOT_MIN_TURN_DEG
        && angle_between(up, [0.0, -1.0]) <= FOOT_ARRIVAL_MAX_TILT_DEG
        && (FOOT_LEAVE_MIN_DEG..=FOOT_LEAVE_MAX_DEG).contains(&leave);
    ok.then_some((ui, vi))
}

/// A 横撇's pressed corner, on ink a little thicker (之 乏 at +1 px), leaves a foot too: the
/// 横 runs on into a knob right of the corner and the 撇 leaves down-left beside it, so the 横
/// paired straight through into the knob and the 撇 was a stroke of its own. Read on any ink
/// (the limits below keep it off thin ink's corners). This constant: the piece arriving from
/// the left leaves the junction within this many degrees of straight left, measured from the
/// horizontal ([`corner_knob_foot`]; `tilt_deg` measures from the vertical).
pub const KNOB_FOOT_ARRIVAL_MAX_TILT_DEG: f64 = 30.0;

/// A 横撇's corner knob ([`corner_knob_foot`]) is at most this many junction radii long: the
/// pressed corner reaches a little further past the turn than a 竖提's foot (之 at +1 px: 2.6).
pub const KNOB_FOOT_MAX_LENGTH_RADII: f64 = 3.0;

/// A 横撇's corner knob ([`corner_knob_foot`]) is at least this many junction radii long: a
/// shorter free branch is a stroke's end trimmed round, not the corner's press.
pub const KNOB_FOOT_MIN_LENGTH_RADII: f64 = 1.0;

/// The turn at a 横撇's corner knob ([`corner_knob_foot`]) is sharper than a 竖提's: the 横 and
/// the 撇 deviate from straight on by at least this many degrees (之 乏 144–158°; a 横 ending
/// where a 撇 starts below it, 女 in 妍, about 110–120°).
pub const KNOB_FOOT_MIN_TURN_DEG: f64 = 130.0;

/// Whether a branch of a three-branch junction is the knob of a 横撇's pressed corner: the
/// width and directions of [`corner_foot`] (in line with the arriving piece, pointing out of
/// the corner), its own length limits ([`KNOB_FOOT_MIN_LENGTH_RADII`] to
/// [`KNOB_FOOT_MAX_LENGTH_RADII`]) and a sharper turn ([`KNOB_FOOT_MIN_TURN_DEG`]); the
/// arriving piece comes from the left ([`KNOB_FOOT_ARRIVAL_MAX_TILT_DEG`]) and the leaving one
/// runs down (y down: `dy > 0`).
/// Arguments and result as [`corner_foot`].
pub fn corner_knob_foot(
    dt: [f64; 2],
    du: [f64; 2],
    dv: [f64; 2],
    len: f64,
    width: f64,
    node_radius: f64,
    median_radius: f64,
) -> Option<(usize, usize)> {
    if !(KNOB_FOOT_MIN_LENGTH_RADII * node_radius..=KNOB_FOOT_MAX_LENGTH_RADII * node_radius).contains(&len)
        || width < FOOT_MIN_WIDTH_RADII * median_radius
    {
        return None;
    }
    let (up, side, ui, vi) = foot_pieces(dt, du, dv)?;
    let ok = off_straight_deg(dt, up) <= FOOT_MAX_IN_LINE_DEG
        && off_straight_deg(dt, side) <= FOOT_MAX_SIDE_DEG
        && off_straight_deg(up, side) >= KNOB_FOOT_MIN_TURN_DEG
        && angle_between(up, [-1.0, 0.0]) <= KNOB_FOOT_ARRIVAL_MAX_TILT_DEG
        && side[1] > 0.0;
    ok.then_some((ui, vi))
}

/// The foot of a turning stroke that [`pairing`] left out of every pair ([`corner_foot`], or a
/// 横撇's corner knob: [`corner_knob_foot`]): the tracer leaves its pixels out, so that the turn's two pieces end at the junction and the
/// joining can make one stroke of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerFoot {
    /// Junction node.
    pub node: usize,
    /// The foot's edge (it ends free).
    pub foot: usize,
    /// Edge of the piece arriving from above.
    pub arrive: usize,
    /// Edge of the piece leaving to the right.
    pub leave: usize,
    /// The foot's length, work px.
    pub length_px: f64,
    /// The turn's two pieces' deviation from straight on, degrees.
    pub turn_deg: f64,
    /// Whether it is a 横撇's corner knob ([`corner_knob_foot`]: the piece
    /// arrives from the left and the other leaves down), not a foot below a stroke arriving
    /// from above.
    pub knob: bool,
}

/// The pairing of the branches at every junction: `pairs[n]` lists, for each edge at junction
/// `n` (loops left out), its partner — the branch that continues it straight through — and the
/// deviation from straight on, degrees. The straightest pair is taken first, then the
/// straightest of the remaining branches, and so on: a branch continues into another only when
/// neither has a straighter partner; the unpaired branches end or start a stroke there (有: the
/// 撇 runs on through 月's corner, and 月's left side and top start there). Two branches whose
/// lines pass more than [`PAIR_MAX_OFFSET_RADII`] apart are never paired, nor a steep pair
/// whose lower branch starts with an entry knob ([`entry_knob`]; `dist`: half widths of the
/// work image), nor, on thick ink ([`SkeletonGraph::thick_ink`]), a branch narrowing into the
/// junction with any other ([`TAPER_MAX_RATIO`]; on ink as drawn only a 撇's tail, with the
/// branch on its far side: [`pie_tail`]). Non-junction nodes have an empty list.
pub fn junction_pairs(g: &SkeletonGraph, dist: &[f32]) -> Vec<Vec<BranchPair>> {
    pairing(g, dist).pairs
}

/// What [`pairing`] found: the pairs of every junction and the decisions behind them.
#[derive(Debug, Clone, Default)]
pub struct Pairing {
    /// [`junction_pairs`].
    pub pairs: Vec<Vec<BranchPair>>,
    /// Pairs kept apart by an entry knob.
    pub knobs: Vec<EntryKnob>,
    /// Pairs an entry knob would have kept apart, but whose lower branch ends within the near
    /// window's reach ([`knob_branch_reaches`]): paired as any other.
    pub shared: Vec<EntryKnob>,
    /// Pairs kept apart by an entry bend.
    pub bends: Vec<EntryBend>,
    /// Pairs made by the outer lines.
    pub outers: Vec<OuterPair>,
    /// Branches left unpaired as the foot of a turning stroke.
    pub feet: Vec<CornerFoot>,
    /// Pairs kept apart as a 撇 arriving and a 竖 leaving ([`pie_then_down_pair`]).
    pub pie_downs: Vec<PieThenDown>,
    /// Pairs kept apart as a stroke's end touching ([`TAPER_MAX_RATIO`]).
    pub tapers: Vec<TaperTouch>,
    /// Pairs the taper rule would have kept apart, paired as a 横 crossing a 竖
    /// ([`heng_through_shu`]).
    pub heng_crossings: Vec<TaperTouch>,
    /// Pairs whose near rays pass too far apart, allowed as their far lines run in line.
    pub far_lines: Vec<FarInLine>,
    /// Frame corners a 撇 crosses on thick ink ([`corner_crossing`]).
    pub crossings: Vec<CornerCrossing>,
    /// Entry knobs not read on thick ink: the upper branch starts under a 撇's end
    /// ([`head_under_pie`]).
    pub pie_heads: Vec<HeadUnderPie>,
}

/// [`junction_pairs`], the pairs it kept apart by an entry knob or an entry bend, those it made
/// by the outer lines, and the feet of turning strokes it left out. A pair that only
/// [`far_in_line`] lets pair (near rays out of line, far lines in line) is not read for an entry
/// knob ([`entry_knob`]): its near rays and widths are the wide junction's, not a 竖's start (杉
/// 柏 株 沐 as drawn: the lower half reads 1.3 px wider and bends 15° there, so the 竖 was cut at
/// the crossing and its upper half joined to the 撇 as a 折). Measured: count unchanged on every
/// row; strokes matched better in about 35 characters over the unseen rows (unseen 杉 棵 糈, 1 px
/// thinner 14 characters), worse in one (懋 at +1 px).
pub fn pairing(g: &SkeletonGraph, dist: &[f32]) -> Pairing {
    let mut out = vec![Vec::new(); g.nodes.len()];
    let mut knobs = Vec::new();
    let mut shared = Vec::new();
    let mut bends = Vec::new();
    let mut outers = Vec::new();
    let mut feet = Vec::new();
    let mut pie_downs = Vec::new();
    let mut tapers = Vec::new();
    let mut heng_crossings = Vec::new();
    let mut far_lines = Vec::new();
    let mut crossings = Vec::new();
    let mut pie_heads = Vec::new();
    for (n, node) in g.nodes.iter().enumerate() {
        if !node.alive || node.kind != NodeKind::Junction {
            continue;
        }
        let br: Vec<usize> = node
            .edges
            .iter()
            .copied()
            .filter(|&e| g.edges[e].alive && g.edges[e].a != g.edges[e].b)
            .collect();
        let k = br.len();
        // The near rays and widths, the far lines (the entry bend's, at 4-branch junctions, and
        // the entry knob's reach) and the outer lines, in one pass over each branch.
        let m: Vec<BranchMeasures> =
            br.iter().map(|&e| branch_measures(g, dist, e, n, k == OUTER_PAIR_BRANCHES)).collect();
        let rays: Vec<([f64; 2], [f64; 2])> = m.iter().map(|b| b.ray).collect();
        let widths: Vec<Option<f64>> = m.iter().map(|b| b.near_width).collect();
        let long: Vec<bool> = br.iter().map(|&e| long_branch(&g.edges[e].pixels)).collect();
        let far: Vec<Option<[f64; 2]>> = m.iter().map(|b| b.far).collect();
        let outer: Vec<Option<[f64; 2]>> = m.iter().map(|b| b.outer).collect();
        let max_offset = (PAIR_MAX_OFFSET_RADII * g.median_radius).max(PAIR_MIN_OFFSET_PX);
        let max_dev = pair_max_deg(g.thick_ink, k);
        let knob_min_dev = if g.thick_ink && k == 4 { ENTRY_MIN_DEV_THICK_DEG } else { ENTRY_MIN_DEV_DEG };
        let taper: Vec<Option<f64>> = br
            .iter()
            .map(|&e| {
                if g.thick_ink { branch_taper(g, dist, e, n).filter(|&r| r < TAPER_MAX_RATIO) } else { None }
            })
            .collect();
        // On ink as drawn, only a 撇's tail at a junction of several strokes (`pie_tail`).
        // The branches' tapers as `pie_tail` asks for them (each read once).
        let read_tails = !g.thick_ink && k >= PIE_TAIL_MIN_BRANCHES;
        let mut tail: Vec<Option<Option<f64>>> = vec![None; k];
        let mut dev = vec![vec![f64::INFINITY; k]; k];
        // The deviation the pairs are ranked by (the near one, or the outer one if straighter).
        let mut rank = vec![vec![f64::INFINITY; k]; k];
        let mut outer_dev = vec![vec![f64::INFINITY; k]; k];
        // Pairs with a tapering branch (branch indices into `br`, not edges, until kept).
        let mut held: Vec<TaperTouch> = Vec::new();
        // Each unordered pair once (i < j); its deviation is stored both ways.
        for i in 0..k {
            for j in i + 1..k {
                let ((a, da), (b, db)) = (rays[i], rays[j]);
                let near_offset = branch_offset(a, da, b, db);
                // Far in line: the near rays and widths are the wide crossing's, not a knob's.
                let wide = near_offset > max_offset;
                if wide {
                    let in_line = match (far[i], far[j]) {
                        (Some(fa), Some(fb)) if k >= FAR_INLINE_MIN_BRANCHES => {
                            far_in_line(a, b, fa, fb, max_offset)
                        }
                        _ => None,
                    };
                    let Some(far_dev_deg) = in_line else { continue };
                    far_lines.push(FarInLine {
                        node: n,
                        edges: [br[i], br[j]],
                        near_offset_px: near_offset,
                        far_dev_deg,
                    });
                }
                let d = angle_between(da, [-db[0], -db[1]]);
                let (upper, lower) = if da[1] > 0.0 { (br[j], br[i]) } else { (br[i], br[j]) };
                let knob = match (widths[i], widths[j]) {
                    (Some(wa), Some(wb)) if !wide && long[i] && long[j] && d < PAIR_MAX_DEG => {
                        entry_knob(da, wa, wb, d, knob_min_dev)
                    }
                    _ => None,
                };
                // The lower branch's width is its own only if it reaches past the near window.
                let lower_far = if da[1] > 0.0 { far[i] } else { far[j] };
                // A frame's top-left corner for the pair: three branches, the third leaving flat
                // to the right, and the lower of the two reaching past the near window (a shorter
                // one is ink two strokes share: 石's 撇 over 口's corner).
                let corner = k == 3 && flat_right(rays[3 - i - j].1) && knob_branch_reaches(lower_far);
                let knob = match knob {
                    Some(wider_px) if !knob_branch_reaches(lower_far) => {
                        shared.push(EntryKnob { node: n, upper, lower, dev_deg: d, wider_px });
                        None
                    }
                    Some(wider_px) if g.thick_ink => match head_under_pie(g, upper, n) {
                        Some((head, pie_deg)) => {
                            pie_heads.push(HeadUnderPie { node: n, upper, lower, head, pie_deg, wider_px });
                            None
                        }
                        None => Some(wider_px),
                    },
                    other => other,
                };
                let bend = match (far[i], far[j]) {
                    (Some(fa), Some(fb))
                        if knob.is_none() && k == 4 && long[i] && long[j] && d < PAIR_MAX_DEG =>
                    {
                        match entry_bend(da, db, fa, fb, d) {
                            Some(b) => Some((b, None)),
                            None => match (widths[i], widths[j]) {
                                (Some(wa), Some(wb))
                                    if upper_from_junction(g, upper, n)
                                        && heng_crossing({
                                            let mut o =
                                                (0..k).filter(|&x| x != i && x != j).map(|x| rays[x].1);
                                            [o.next().unwrap_or([0.0, 1.0]), o.next().unwrap_or([0.0, 1.0])]
                                        }) =>
                                {
                                    knob_bend(da, db, fa, fb, d, wa, wb)
                                        .map(|b| (b, Some(if da[1] > 0.0 { wa - wb } else { wb - wa })))
                                }
                                _ => None,
                            },
                        }
                    }
                    _ => None,
                };
                match (knob, bend) {
                    (Some(wider_px), _) => {
                        knobs.push(EntryKnob { node: n, upper, lower, dev_deg: d, wider_px })
                    }
                    (None, Some((bend_deg, wider_px))) => {
                        bends.push(EntryBend { node: n, upper, lower, dev_deg: d, bend_deg, wider_px })
                    }
                    (None, None)
                        if pie_then_down_pair_over(
                            da,
                            db,
                            d,
                            if corner { PIE_ON_CORNER_MIN_TURN_DEG } else { PIE_THEN_DOWN_MIN_TURN_DEG },
                        ) =>
                    {
                        pie_downs.push(PieThenDown {
                            node: n,
                            upper,
                            lower,
                            dev_deg: d,
                            on_corner: corner && !pie_then_down_pair(da, db, d),
                        })
                    }
                    (None, None) => {
                        dev[i][j] = d;
                        dev[j][i] = d;
                        let o = match (outer[i], outer[j]) {
                            (Some(oa), Some(ob)) => angle_between(oa, [-ob[0], -ob[1]]),
                            _ => f64::INFINITY,
                        };
                        outer_dev[i][j] = o;
                        outer_dev[j][i] = o;
                        rank[i][j] = d.min(o);
                        rank[j][i] = d.min(o);
                        let tapered = tapered_pair(&taper, i, j).filter(|_| d < max_dev);
                        if let Some((t, o, ratio)) = tapered
                            && d < TAPER_CROSS_HENG_MAX_DEG
                            && heng_through_shu(&rays, i, j, max_dev)
                        {
                            heng_crossings.push(TaperTouch {
                                node: n,
                                edges: [br[t], br[o]],
                                ratio,
                                dev_deg: d,
                            });
                        } else if let Some((t, o, ratio)) = tapered {
                            held.push(TaperTouch { node: n, edges: [t, o], ratio, dev_deg: d });
                        } else if read_tails
                            && d < max_dev
                            && let Some((up, ratio)) = pie_tail(da, db, |x| {
                                let b = [i, j][x];
                                *tail[b].get_or_insert_with(|| branch_taper(g, dist, br[b], n))
                            })
                        {
                            let (t, o) = if up == 0 { (i, j) } else { (j, i) };
                            held.push(TaperTouch { node: n, edges: [t, o], ratio, dev_deg: d });
                        }
                    }
                }
            }
        }
        // The foot of a turning stroke pairs with neither piece.
        if k == 3
            && let Some((t, f)) = find_foot(g, dist, n, &br, &rays)
        {
            dev[t].fill(f64::INFINITY);
            for row in dev.iter_mut() {
                row[t] = f64::INFINITY;
            }
            feet.push(f);
        }
        if !held.is_empty() {
            (dev, rank) = without_tapered(&dev, &rank, &held);
            tapers.extend(held.iter().map(|h| TaperTouch { edges: [br[h.edges[0]], br[h.edges[1]]], ..*h }));
        }
        if g.thick_ink
            && k == CORNER_CROSS_BRANCHES
            && let Some(c) = corner_crossing(&rays, &far, n, &br)
            && dev[c.index[0]][c.index[2]] < max_dev
        {
            for (a, b) in [(c.index[0], c.index[1]), (c.index[2], c.index[3])] {
                for m in [&mut dev, &mut rank] {
                    m[a][b] = f64::INFINITY;
                    m[b][a] = f64::INFINITY;
                }
            }
            crossings.push(c);
        }
        let mate = straightest_pairs(&dev, &rank, max_dev);
        if k == OUTER_PAIR_BRANCHES {
            let near_mate = straightest_pairs(&dev, &dev, max_dev);
            for i in 0..k {
                if let Some(j) = mate[i]
                    && i < j
                    && near_mate[i] != Some(j)
                    && outer_dev[i][j] < dev[i][j]
                {
                    let (near_deg, outer_deg) = (dev[i][j], outer_dev[i][j]);
                    outers.push(OuterPair { node: n, edges: [br[i], br[j]], near_deg, outer_deg });
                }
            }
        }
        out[n] = (0..k).map(|i| (br[i], mate[i].map(|j| (br[j], dev[i][j])))).collect();
    }
    Pairing {
        pairs: out,
        knobs,
        shared,
        bends,
        outers,
        feet,
        pie_downs,
        tapers,
        heng_crossings,
        far_lines,
        crossings,
        pie_heads,
    }
}

/// The deviations `dev` and ranks `rank` of a junction's pairs with the `held` pairs (a tapering
/// branch and another, by branch index) made impossible.
fn without_tapered(
    dev: &[Vec<f64>],
    rank: &[Vec<f64>],
    held: &[TaperTouch],
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let (mut dev_t, mut rank_t) = (dev.to_vec(), rank.to_vec());
    for h in held {
        let [a, b] = h.edges;
        for m in [&mut dev_t, &mut rank_t] {
            m[a][b] = f64::INFINITY;
            m[b][a] = f64::INFINITY;
        }
    }
    (dev_t, rank_t)
}

/// The tapering branch of pair `i`, `j` (the narrower one if both taper), the other and its
/// ratio; None if neither tapers (`taper`: each branch's ratio under [`TAPER_MAX_RATIO`]).
fn tapered_pair(taper: &[Option<f64>], i: usize, j: usize) -> Option<(usize, usize, f64)> {
    match (taper[i], taper[j]) {
        (Some(a), Some(b)) if b < a => Some((j, i, b)),
        (Some(a), _) => Some((i, j, a)),
        (None, Some(b)) => Some((j, i, b)),
        (None, None) => None,
    }
}

/// Whether a branch's pixel chain is at least [`ENTRY_MIN_BRANCH_PX`] long ([`chain_length`]),
/// its length summed only when its pixel count leaves it open: every step is 1 or √2 px (and a
/// float sum of such steps is never below their count, nor above 1.5 times it).
fn long_branch(px: &[[i32; 2]]) -> bool {
    let steps = px.len().saturating_sub(1) as f64;
    if steps >= ENTRY_MIN_BRANCH_PX {
        return true;
    }
    if 1.5 * steps < ENTRY_MIN_BRANCH_PX {
        return false;
    }
    chain_length(px) >= ENTRY_MIN_BRANCH_PX
}

/// The foot of a turning stroke among the three branches `br` of junction `n` (`rays`: their
/// [`branch_ray`]s), if one ends free and passes [`corner_foot`] (or else [`corner_knob_foot`]):
/// its index in `br` and what was found.
fn find_foot(
    g: &SkeletonGraph,
    dist: &[f32],
    n: usize,
    br: &[usize],
    rays: &[([f64; 2], [f64; 2])],
) -> Option<(usize, CornerFoot)> {
    let w = g.work_width;
    for t in 0..br.len() {
        let e = br[t];
        if g.nodes[g.other(e, n)].kind != NodeKind::End {
            continue;
        }
        let px = &g.edges[e].pixels;
        let width = px
            .iter()
            .map(|q| dist.get(q[1] as usize * w + q[0] as usize).copied().unwrap_or(0.0) as f64)
            .sum::<f64>()
            / px.len().max(1) as f64;
        let len = chain_length(px);
        let (u, v) = match t {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        let (r, mr) = (g.nodes[n].radius, g.median_radius);
        let mut knob = false;
        let Some((a, l)) = corner_foot(rays[t].1, rays[u].1, rays[v].1, len, width, r, mr).or_else(|| {
            knob = true;
            corner_knob_foot(rays[t].1, rays[u].1, rays[v].1, len, width, r, mr)
        }) else {
            continue;
        };
        let (arrive, leave) = ([u, v][a], [u, v][l]);
        let (da, dl) = (rays[arrive].1, rays[leave].1);
        let turn_deg = angle_between(da, [-dl[0], -dl[1]]);
        let foot = CornerFoot {
            node: n,
            foot: e,
            arrive: br[arrive],
            leave: br[leave],
            length_px: len,
            turn_deg,
            knob,
        };
        return Some((t, foot));
    }
    None
}

/// The pairing: the straightest pair of branches first (by `rank[i][j]`), then the straightest
/// of the rest, and so on, each with `dev[i][j]` below `max_dev` ([`pair_max_deg`]); all are
/// deviations from straight on, degrees.
fn straightest_pairs(dev: &[Vec<f64>], rank: &[Vec<f64>], max_dev: f64) -> Vec<Option<usize>> {
    let k = dev.len();
    let mut pairs: Vec<(f64, usize, usize)> =
        (0..k).flat_map(|i| (i + 1..k).map(move |j| (i, j))).map(|(i, j)| (rank[i][j], i, j)).collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut mate = vec![None; k];
    for (_, i, j) in pairs {
        if dev[i][j] < max_dev && mate[i].is_none() && mate[j].is_none() {
            mate[i] = Some(j);
            mate[j] = Some(i);
        }
    }
    mate
}

/// Two junctions on one stroke closer than this many of its widths (two median half widths:
/// the full width, thickening included) can be the two halves of one crossing: thinning splits
/// a slanted stroke crossing another (扌's 提 through its 竖) into two T-junctions along the
/// crossed stroke, the farther apart the thicker the ink (the graph merges only those closer
/// than the core width, so at +1 px 扌's crossings stay split).
pub const SPLIT_CROSSING_WIDTHS: f64 = 1.5;

/// Largest deviation from straight on (degrees) of the two halves of a split crossing: stricter
/// than [`PAIR_MAX_DEG`], as the two halves meet the crossed stroke at two places (鲦, 鲞: a
/// stroke ending on a 横 and the next starting under it 35–40° further on are two).
pub const SPLIT_MAX_DEG: f64 = 20.0;

/// The split crossing's gap limit ([`SPLIT_CROSSING_WIDTHS`]) grows as 1 / sin of the angle
/// between the crossing stroke and the crossed one: a stroke `w` wide crossing at θ covers
/// `w / sin θ` of the crossed stroke, so a 撇 crossing a 横 at 35–45° (耂 in 孝 者 都) is split
/// into two junctions farther apart than at a right angle. The growth stops at this angle,
/// degrees (below it the limit stays that of this angle: 1 / sin 35° ≈ 1.74).
pub const SPLIT_CROSSING_MIN_ANGLE_DEG: f64 = 35.0;

/// The gap limit of a split crossing, work px: [`SPLIT_CROSSING_WIDTHS`] stroke widths (two
/// median radii), over sin of the crossing angle between the arriving branch `d` and the
/// crossed stroke's chord `via` ([`SPLIT_CROSSING_MIN_ANGLE_DEG`]).
fn split_gap_limit(median_radius: f64, d: [f64; 2], via: [f64; 2]) -> f64 {
    let base = SPLIT_CROSSING_WIDTHS * 2.0 * median_radius;
    let (ld, lv) = (d[0].hypot(d[1]), via[0].hypot(via[1]));
    if ld < 1e-9 || lv < 1e-9 {
        return base;
    }
    let sin = ((d[0] * via[1] - d[1] * via[0]) / (ld * lv)).abs();
    base / sin.max(SPLIT_CROSSING_MIN_ANGLE_DEG.to_radians().sin())
}

/// A crossing that thinning split into two junctions `from` and `to` joined by the edge `via`
/// of the crossed stroke: the unpaired branch `arrive` at `from` and the unpaired branch
/// `leave` at `to` run on straight through each other, so a trace arriving on one continues
/// on the other (the edge `via` stays the crossed stroke's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitCrossing {
    /// Junction the trace arrives at.
    pub from: usize,
    /// Edge it arrives on (unpaired at `from`).
    pub arrive: usize,
    /// Edge between the two junctions (paired through at both: the crossed stroke).
    pub via: usize,
    /// Junction the trace leaves from.
    pub to: usize,
    /// Edge it leaves on (unpaired at `to`).
    pub leave: usize,
    /// Deviation of the two branches from straight on, degrees.
    pub dev_deg: f64,
    /// Length of `via`, work px (with the corner's second edge, if any).
    pub gap_px: f64,
    /// The corner between the two junctions when the crossed strokes turn there (`via` runs
    /// from `from` to it; a second edge on to `to`): a 撇 cutting a frame's top-left corner
    /// (者's 日 under 耂: thinning leaves no skeleton of the 撇 across the corner's inside); the
    /// trace runs straight from one junction to the other.
    pub corner: Option<usize>,
}

/// Lists a split crossing from both sides: `ends` holds, for each junction, the junction, its
/// unpaired branch and the crossed edge leaving it towards the other junction.
fn push_both(
    out: &mut Vec<SplitCrossing>,
    ends: [(usize, usize, usize); 2],
    dev_deg: f64,
    gap_px: f64,
    corner: Option<usize>,
) {
    for (i, j) in [(0, 1), (1, 0)] {
        let ((from, arrive, via), (to, leave, _)) = (ends[i], ends[j]);
        out.push(SplitCrossing { from, arrive, via, to, leave, dev_deg, gap_px, corner });
    }
}

/// The split crossings of the graph ([`SplitCrossing`]), each listed from both sides: for an
/// edge `via` between two junctions, shorter than [`SPLIT_CROSSING_WIDTHS`] stroke widths and
/// paired straight through at both ends, with exactly one unpaired branch at each end: those
/// two branches when they deviate less than [`SPLIT_MAX_DEG`] from straight on and their lines
/// pass within the pairing's offset limit ([`PAIR_MAX_OFFSET_RADII`]). Round a corner node the
/// two edges' length is held to the same limit, grown by [`SPLIT_CROSSING_MIN_ANGLE_DEG`] from
/// the crossing angle to the chord between the junctions (a 撇 running down along a frame's 竖
/// past its top-left corner, 石 in 碎 1 px thicker, covers more of the frame than one crossing it
/// square).
pub fn split_crossings(
    g: &SkeletonGraph,
    pairs: &[Vec<BranchPair>],
    tapers: &[TaperTouch],
) -> Vec<SplitCrossing> {
    let limit = split_gap_limit(g.median_radius, [1.0, 0.0], [0.0, 1.0]);
    let widest = limit / SPLIT_CROSSING_MIN_ANGLE_DEG.to_radians().sin();
    let max_offset = (PAIR_MAX_OFFSET_RADII * g.median_radius).max(PAIR_MIN_OFFSET_PX);
    let partner = |n: usize, e: usize| pairs.get(n)?.iter().find(|p| p.0 == e).map(|p| p.1.map(|m| m.0));
    let unpaired = |n: usize| -> Vec<usize> {
        pairs.get(n).map_or(Vec::new(), |ps| ps.iter().filter(|p| p.1.is_none()).map(|p| p.0).collect())
    };
    // The one unpaired branch at each of two junctions, neither narrowing into its junction (a
    // stroke's end touching there, `taper_touch`: it runs on into no other branch, across a
    // split crossing neither): the two branches, their near directions, their deviation from
    // straight on (degrees) and whether they run on in line within the pairing's limits.
    let through = |a: usize, b: usize| {
        let (&[ea], &[eb]) = (unpaired(a).as_slice(), unpaired(b).as_slice()) else { return None };
        let tapering = |n: usize, e: usize| tapers.iter().any(|t| t.node == n && t.edges[0] == e);
        if ea == eb || tapering(a, ea) || tapering(b, eb) {
            return None;
        }
        let ((pa, da), (pb, db)) = (branch_ray(g, ea, a), branch_ray(g, eb, b));
        let dev_deg = angle_between(da, [-db[0], -db[1]]);
        let in_line = dev_deg < SPLIT_MAX_DEG && branch_offset(pa, da, pb, db) <= max_offset;
        Some((ea, eb, [da, db], dev_deg, in_line))
    };
    let mut out = Vec::new();
    for (via, ed) in g.edges.iter().enumerate() {
        let (a, b) = (ed.a, ed.b);
        if !g.links_two_junctions(via) || ed.pixels.len().saturating_sub(1) as f64 >= widest {
            continue;
        }
        let gap = chain_length(&ed.pixels);
        if gap >= widest
            || !matches!(partner(a, via), Some(Some(_)))
            || !matches!(partner(b, via), Some(Some(_)))
        {
            continue;
        }
        // One stroke ends at each: a junction with two strokes ending on it is another shape.
        let Some((ea, eb, [da, db], dev_deg, in_line)) = through(a, b) else { continue };
        let (ca, cb) = (g.nodes[a].centre, g.nodes[b].centre);
        let chord = [cb[0] - ca[0], cb[1] - ca[1]];
        let gap_limit = split_gap_limit(g.median_radius, [da[0] - db[0], da[1] - db[1]], chord);
        if gap < gap_limit && in_line {
            push_both(&mut out, [(a, ea, via), (b, eb, via)], dev_deg, gap, None);
        }
    }
    // Across a corner: two junctions joined by the two sides of a corner node (a 撇 cutting the
    // top-left corner of 日 under 耂 arrives on its 横 and leaves from its 竖 a few px below).
    for (k, nd) in g.nodes.iter().enumerate() {
        if nd.kind != NodeKind::Corner {
            continue;
        }
        let mut alive = nd.edges.iter().copied().filter(|&e| g.edges[e].alive);
        let (Some(e1), Some(e2), None) = (alive.next(), alive.next(), alive.next()) else { continue };
        let other = |e: usize| {
            let ed = &g.edges[e];
            (ed.a != ed.b).then_some(if ed.a == k { ed.b } else { ed.a })
        };
        let (Some(a), Some(b)) = (other(e1), other(e2)) else { continue };
        if a == b || g.nodes[a].kind != NodeKind::Junction || g.nodes[b].kind != NodeKind::Junction {
            continue;
        }
        let gap = chain_length(&g.edges[e1].pixels) + chain_length(&g.edges[e2].pixels);
        if gap >= widest
            || !matches!(partner(a, e1), Some(Some(_)))
            || !matches!(partner(b, e2), Some(Some(_)))
        {
            continue;
        }
        let Some((ea, eb, [da, db], dev_deg, in_line)) = through(a, b) else { continue };
        let (ca, cb) = (g.nodes[a].centre, g.nodes[b].centre);
        let chord = [cb[0] - ca[0], cb[1] - ca[1]];
        // The limit grows as the crossing flattens, as along a straight edge: a 撇 running down
        // along the frame's 竖 (石's 撇 over 口's corner, 碎 1 px thicker) covers more of it.
        let gap_limit = split_gap_limit(g.median_radius, [da[0] - db[0], da[1] - db[1]], chord);
        if gap < gap_limit && in_line {
            push_both(&mut out, [(a, ea, e1), (b, eb, e2)], dev_deg, gap, Some(k));
        }
    }
    out
}

/// Why a trace ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum StopReason {
    /// Reached a line end.
    EndPoint,
    /// At a junction or corner, no unconsumed branch within the alignment limit of D.
    NoAlignedBranch {
        /// Angle of the best unconsumed branch to D, degrees (None: all consumed).
        best_angle_deg: Option<f64>,
    },
    /// At a corner, the branch best aligned with D (within the limit) turns sharply from the
    /// direction just before the corner: the skeleton turns there, and the joining decides.
    CornerTurn {
        /// Angle of that branch to D, degrees.
        d_angle_deg: f64,
        /// Its angle to the direction just before the corner, degrees.
        local_angle_deg: f64,
    },
    /// A lone pixel.
    Isolated,
    /// At a junction, the branch it arrived on is paired with no other branch
    /// ([`junction_pairs`]): the stroke ends there, the other branches are other strokes.
    Unpaired,
}

/// A basic stroke: a nearly straight piece traced with one direction vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BasicStroke {
    /// Index in the extraction's basic strokes (`B<id>` in the log).
    pub id: usize,
    /// Traced skeleton pixels in tracing order, work px.
    pub pixels: Vec<[i32; 2]>,
    /// The same points in input image px.
    pub points_px: Vec<[f64; 2]>,
    /// Stroke width at each pixel, input image px.
    pub width_px: Vec<f64>,
    /// D = (v, h) after each step (one entry per pixel; the first is (0, 0)).
    pub d_history: Vec<[i32; 2]>,
    /// Graph node where the trace started.
    pub start_node: usize,
    /// Graph node where it ended.
    pub end_node: usize,
    /// Why it ended.
    pub stop: StopReason,
    /// Graph edge it started on (`usize::MAX` for a lone pixel).
    #[serde(skip)]
    pub start_edge: usize,
    /// Graph edge it ended on (`usize::MAX` for a lone pixel).
    #[serde(skip)]
    pub end_edge: usize,
    /// The edge the junction pairing ([`junction_pairs`]) gave `start_edge` as partner at
    /// `start_node` (None: unpaired, or not a junction).
    #[serde(skip)]
    pub start_partner: Option<usize>,
    /// The same for `end_edge` at `end_node`.
    #[serde(skip)]
    pub end_partner: Option<usize>,
    /// Length, work px.
    pub length: f64,
}

/// Traces all basic strokes of the graph; every alive edge ends up in exactly one, but the feet
/// of turning strokes ([`CornerFoot`]), which are left out.
pub fn trace(g: &SkeletonGraph, dist: &[f32], t: &Similarity, log: &mut Vec<Decision>) -> Vec<BasicStroke> {
    let w = infer_width(g, dist);
    let Pairing {
        pairs,
        knobs,
        shared,
        bends,
        outers,
        feet,
        pie_downs,
        tapers,
        heng_crossings,
        far_lines,
        crossings,
        pie_heads,
    } = pairing(g, dist);
    log_crossings(g, &crossings, t, log);
    log_pie_heads(g, &pie_heads, t, log);
    log_far_lines(g, &far_lines, t, log);
    log_knobs(g, &knobs, t, log);
    log_tapers(g, &tapers, t, log);
    log_heng_crossings(g, &heng_crossings, t, log);
    log_pie_downs(g, &pie_downs, t, log);
    log_shared_knobs(g, &shared, t, log);
    log_bends(g, &bends, t, log);
    log_outer_pairs(g, &outers, t, log);
    log_feet(g, &feet, t, log);
    log_pairs(g, &pairs, t, log);
    let splits = split_crossings(g, &pairs, &tapers);
    let mut consumed = vec![false; g.edges.len()];
    // A turning stroke's foot is no stroke: its pixels are left out.
    for f in &feet {
        consumed[f.foot] = true;
    }
    let mut out: Vec<BasicStroke> = Vec::new();
    // End points, top-left first (raster order: top row first, then left).
    let mut ends: Vec<usize> = (0..g.nodes.len())
        .filter(|&n| g.nodes[n].alive && matches!(g.nodes[n].kind, NodeKind::End | NodeKind::Isolated))
        .collect();
    ends.sort_by_key(|&n| {
        let p = g.nodes[n].pixels[0];
        (p[1], p[0])
    });
    for &n in &ends {
        if g.nodes[n].kind == NodeKind::Isolated {
            let p = g.nodes[n].pixels[0];
            let id = out.len();
            out.push(finish(
                id,
                vec![p],
                vec![[0, 0]],
                (n, usize::MAX),
                (n, usize::MAX),
                StopReason::Isolated,
                dist,
                w,
                t,
            ));
            log.push(Decision::new(
                Stage::Trace,
                "isolated",
                vec![format!("B{id}")],
                lazy_text!("B{id}: a lone pixel, a dot"),
            ));
            continue;
        }
        let Some(&e) = g.nodes[n].edges.iter().find(|&&e| !consumed[e]) else { continue };
        let b = trace_one(g, &pairs, &splits, n, e, &mut consumed, out.len(), dist, w, t, log);
        out.push(b);
    }
    // Whatever is left (edges between junctions, rings): start at the top-left free edge end.
    loop {
        let mut best: Option<(usize, usize, (i32, i32))> = None;
        for (e, ed) in g.edges.iter().enumerate() {
            if !ed.alive || consumed[e] {
                continue;
            }
            for (n, p) in [(ed.a, ed.pixels[0]), (ed.b, *ed.pixels.last().unwrap_or(&ed.pixels[0]))] {
                let key = (p[1], p[0]);
                if best.is_none_or(|b| key < b.2) {
                    best = Some((e, n, key));
                }
            }
        }
        let Some((e, n, _)) = best else { break };
        let b = trace_one(g, &pairs, &splits, n, e, &mut consumed, out.len(), dist, w, t, log);
        out.push(b);
    }
    let partner = |n: usize, e: usize| pairs.get(n)?.iter().find(|p| p.0 == e)?.1.map(|m| m.0);
    for b in &mut out {
        b.start_partner = partner(b.start_node, b.start_edge);
        b.end_partner = partner(b.end_node, b.end_edge);
    }
    out
}

fn infer_width(g: &SkeletonGraph, _dist: &[f32]) -> usize {
    // Width of the work image is needed to index `dist`; the graph keeps no image, so the caller's
    // distance buffer length and the node pixels bound it. The skeleton width is stored per node.
    g.width_hint()
}

impl SkeletonGraph {
    /// Row length of the work image the graph was built from (px).
    pub fn width_hint(&self) -> usize {
        self.work_width
    }
}

/// Direction of edge `e` leaving node `n`: from the node centre to the edge pixel about a stroke
/// width away (work px).
fn leave_dir(g: &SkeletonGraph, e: usize, n: usize) -> [f64; 2] {
    let p = Branch::of(g, e, n);
    let reach = (2.0 * g.median_radius).max(4.0);
    let c = g.nodes[n].centre;
    let mut acc = 0.0;
    let mut target = p.last();
    for k in 1..p.len() {
        let (a, b) = (p.at(k - 1), p.at(k));
        acc += super::graph::step_length(a, b);
        if acc >= reach {
            target = b;
            break;
        }
    }
    [target[0] as f64 - c[0], target[1] as f64 - c[1]]
}

/// Direction in which a trace arrives at its last pixel (work px): over about a stroke width
/// (two median radii, at least 4 px) of its last pixels.
pub fn arrival_dir(g: &SkeletonGraph, pixels: &[[i32; 2]]) -> [f64; 2] {
    let n = pixels.len();
    if n < 2 {
        return [0.0, 0.0];
    }
    let k = ((2.0 * g.median_radius).max(4.0).round() as usize).min(n - 1);
    let (p1, p0) = (pixels[n - 1], pixels[n - 1 - k]);
    [(p1[0] - p0[0]) as f64, (p1[1] - p0[1]) as f64]
}

/// A tracing decision about junction `node` of `g`: its rule, the node as its subject, placed at
/// the node's centre (`t` maps work px to the output frame).
fn junction_decision(
    g: &SkeletonGraph,
    node: usize,
    t: &Similarity,
    rule: &str,
    text: crate::strokes::decision::Text,
) -> Decision {
    let c = g.nodes[node].centre;
    Decision::new(Stage::Trace, rule, vec![format!("N{node}")], text).at(t.apply([c[0] + 0.5, c[1] + 0.5]))
}

/// Records every pair of branches kept apart by an entry knob.
fn log_knobs(g: &SkeletonGraph, knobs: &[EntryKnob], t: &Similarity, log: &mut Vec<Decision>) {
    for k in knobs {
        let (node, wider_px, dev_deg) = (k.node, k.wider_px * t.scale, k.dev_deg);
        // Under the usual limit only on thick ink at a junction of four branches.
        let thick = if dev_deg < ENTRY_MIN_DEV_DEG {
            format!(
                ", more than the {ENTRY_MIN_DEV_THICK_DEG:.0}° a thick pen's rounded knob leaves at a crossing"
            )
        } else {
            String::new()
        };
        log.push(
            junction_decision(
                g,
                k.node,
                t,
                "entry_knob",
                lazy_text!(
                    "junction N{}: the branch below is {:.1} px wider than the one above and they bend {:.0}°{} (a stroke ends on it and another starts under it with its entry knob): not paired",
                    node,
                    wider_px,
                    dev_deg,
                    thick
                ),
            )
            .angle(k.dev_deg)
            .distance(k.wider_px * t.scale),
        );
    }
}

/// Records every pair whose near rays pass too far apart but whose far lines run in line (it may
/// pair; the pairing's own record says whether it did).
fn log_far_lines(g: &SkeletonGraph, far_lines: &[FarInLine], t: &Similarity, log: &mut Vec<Decision>) {
    for f in far_lines {
        let (node, off, far_deg) = (f.node, f.near_offset_px * t.scale, f.far_dev_deg);
        log.push(
            junction_decision(
                g,
                f.node,
                t,
                "far_in_line",
                lazy_text!(
                    "junction N{}: two branches leave it {:.1} px out of line, but further out they run on in line ({:.0}° off straight): one 竖 through a wide crossing (木), its lower half swung towards the 撇 beside it (its width and bend there are the crossing's, not an entry knob): may pair",
                    node,
                    off,
                    far_deg
                ),
            )
            .angle(f.far_dev_deg)
            .distance(f.near_offset_px * t.scale),
        );
    }
}

/// Records every pair an entry knob would have kept apart but whose lower branch is shared ink.
fn log_shared_knobs(g: &SkeletonGraph, shared: &[EntryKnob], t: &Similarity, log: &mut Vec<Decision>) {
    for k in shared {
        let (node, wider_px) = (k.node, k.wider_px * t.scale);
        log.push(
            junction_decision(
                g,
                k.node,
                t,
                "knob_on_shared_branch",
                lazy_text!(
                    "junction N{}: the branch below is {:.1} px wider than the one above, but it ends at the next junction within a stroke width or two: that width is two strokes' ink sharing the branch (石's 撇 over 口's corner), not an entry knob: paired as usual",
                    node,
                    wider_px
                ),
            )
            .angle(k.dev_deg)
            .distance(k.wider_px * t.scale),
        );
    }
}

/// Records every pair of branches kept apart by an entry bend.
fn log_bends(g: &SkeletonGraph, bends: &[EntryBend], t: &Similarity, log: &mut Vec<Decision>) {
    for b in bends {
        if let Some(wider) = b.wider_px {
            let (node, bend_deg, wider_px) = (b.node, b.bend_deg, wider * t.scale);
            let min_wider_px = KNOB_BEND_MIN_WIDER_PX * t.scale;
            log.push(
                junction_decision(
                    g,
                    b.node,
                    t,
                    "knob_bend",
                    lazy_text!(
                        "junction N{}: the branches above and below run on in line further out, but the lower one swings {:.0}° aside just under the crossing stroke (at least {KNOB_BEND_MIN_DEG:.0}°) and starts {:.1} px wider (at least {:.1} px): a rounded entry knob (a stroke ends on it and another starts under it): not paired",
                        node,
                        bend_deg,
                        wider_px,
                        min_wider_px
                    ),
                )
                .angle(b.bend_deg)
                .distance(wider_px),
            );
            continue;
        }
        log.push(
            junction_decision(
                g,
                b.node,
                t,
                "entry_bend",
                {
                    let (node, bend_deg) = (b.node, b.bend_deg);
                    lazy_text!(
                        "junction N{}: the branches above and below run on in line further out, but the lower one swings {:.0}° aside just under the crossing stroke while the upper one runs straight in (a stroke ends on it and another starts under it): not paired",
                        node, bend_deg
                    )
                },
            )
            .angle(b.bend_deg),
        );
    }
}

/// Records every entry knob not read on thick ink as the upper branch starts under a 撇's end.
fn log_pie_heads(g: &SkeletonGraph, heads: &[HeadUnderPie], t: &Similarity, log: &mut Vec<Decision>) {
    for h in heads {
        let (node, head, pie, wider, u, l) =
            (h.node, h.head, h.pie_deg, h.wider_px * t.scale, h.upper, h.lower);
        log.push(
            junction_decision(
                g,
                h.node,
                t,
                "knob_head_under_pie",
                lazy_text!(
                    "junction N{node} (thick ink): the branch below E{l} is {wider:.1} px wider than the one above E{u}, but E{u} starts at N{head} where a 撇 arrives from the upper right ({pie:.0}° above the horizontal): a stroke starting under the 撇's end (子's 竖钩 under its 横撇), not one ending here; no entry knob, paired as any other"
                ),
            )
            .angle(h.pie_deg),
        );
    }
}

/// Records every frame corner a 撇 crosses on thick ink.
fn log_crossings(g: &SkeletonGraph, crossings: &[CornerCrossing], t: &Similarity, log: &mut Vec<Decision>) {
    for c in crossings {
        let (node, down, flat) = (c.node, c.down_dev_deg, c.flat_dev_deg);
        let [u, d, l, r] = c.edges;
        log.push(
            junction_decision(
                g,
                c.node,
                t,
                "corner_crossing",
                lazy_text!(
                    "junction N{node} (thick ink): a 撇 crosses a frame's top-left corner: its upper part E{u} and lower part E{l} are one stroke, the 竖 E{d} below ({down:.0}° off straight from E{u}) and the 横 E{r} to the right ({flat:.0}° off straight from E{l}) start there"
                ),
            )
            .angle(c.down_dev_deg),
        );
    }
}

/// Records every pair kept apart as a 撇 arriving and a 竖 leaving.
fn log_pie_downs(g: &SkeletonGraph, pie_downs: &[PieThenDown], t: &Similarity, log: &mut Vec<Decision>) {
    for p in pie_downs {
        let (node, dev) = (p.node, p.dev_deg);
        log.push(
            junction_decision(
                g,
                p.node,
                t,
                "pie_then_down_pair",
                if p.on_corner {
                    lazy_text!(
                        "junction N{node}: the branch above arrives as a 撇 and the one below leaves downwards as a 竖, {dev:.0}° off straight (at least {PIE_ON_CORNER_MIN_TURN_DEG:.0}° where a 横 leaves the junction to the right: a frame's top-left corner, 鸟): no stroke turns from a 撇 into a 竖, so they are not paired"
                    )
                } else {
                    lazy_text!(
                        "junction N{node}: the branch above arrives as a 撇 and the one below leaves downwards as a 竖, {dev:.0}° off straight: no stroke turns from a 撇 into a 竖, so they are not paired"
                    )
                },
            )
            .angle(p.dev_deg),
        );
    }
}

/// Records every pair of branches the taper rule would have kept apart that runs on as a 横
/// crossing a 竖 ([`heng_through_shu`]).
fn log_heng_crossings(g: &SkeletonGraph, pairs: &[TaperTouch], t: &Similarity, log: &mut Vec<Decision>) {
    for p in pairs {
        let (node, dev, pct, [e, o]) = (p.node, p.dev_deg, 100.0 * p.ratio, p.edges);
        log.push(
            junction_decision(
                g,
                p.node,
                t,
                "taper_heng_crossing",
                lazy_text!(
                    "junction N{node}: branch E{e} is only {pct:.0} % as wide where it leaves the junction as further out, but it and E{o} run flat, {dev:.0}° off straight, across a steep pair running through: a 横 crossing a 竖, not a stroke's end touching, so they may pair"
                ),
            )
            .angle(p.dev_deg),
        );
    }
}

/// Records every pair of branches kept apart as a stroke's end touching.
fn log_tapers(g: &SkeletonGraph, tapers: &[TaperTouch], t: &Similarity, log: &mut Vec<Decision>) {
    for p in tapers {
        let (node, dev, pct, [e, o]) = (p.node, p.dev_deg, 100.0 * p.ratio, p.edges);
        log.push(
            junction_decision(
                g,
                p.node,
                t,
                "taper_touch",
                lazy_text!(
                    "junction N{node}: branch E{e} is only {pct:.0} % as wide where it leaves the junction as further out, a stroke's end that touches the stroke there rather than one running through: not paired with E{o}, {dev:.0}° off straight"
                ),
            )
            .angle(p.dev_deg),
        );
    }
}

/// Records every foot of a turning stroke left out of the tracing.
fn log_feet(g: &SkeletonGraph, feet: &[CornerFoot], t: &Similarity, log: &mut Vec<Decision>) {
    for f in feet {
        let (node, len, turn) = (f.node, f.length_px * t.scale, f.turn_deg);
        let text = if f.knob {
            lazy_text!(
                "junction N{node}: the {len:.1} px branch that ends free there runs on from the stroke arriving from the left into the ink of a sharp turn ({turn:.0}° off straight) to the stroke leaving down, and is as wide as the strokes: a 横撇's pressed corner (之), not a stroke; left out, so that the two pieces end at the junction and can be joined"
            )
        } else {
            lazy_text!(
                "junction N{node}: the {len:.1} px branch that ends free there runs on from the stroke arriving from above into the ink of a sharp turn ({turn:.0}° off straight) to the stroke leaving to the right, and is as wide as the strokes: the turn's foot (竖提, 撇折), not a stroke; left out, so that the two pieces end at the junction and can be joined"
            )
        };
        let rule = if f.knob { "corner_knob_foot" } else { "corner_foot" };
        log.push(
            junction_decision(g, f.node, t, rule, text).angle(f.turn_deg).distance(f.length_px * t.scale),
        );
    }
}

/// Records every pair made by the outer lines.
fn log_outer_pairs(g: &SkeletonGraph, outers: &[OuterPair], t: &Similarity, log: &mut Vec<Decision>) {
    for o in outers {
        let d = |e: usize| {
            let v = branch_dir(g, e, o.node);
            -v[1].atan2(v[0]).to_degrees()
        };
        let (node, a, b, near_deg, outer_deg) =
            (o.node, d(o.edges[0]), d(o.edges[1]), o.near_deg, o.outer_deg);
        log.push(
            junction_decision(
                g,
                o.node,
                t,
                "outer_pairs",
                lazy_text!(
                    "junction N{}: the branches at {:.0}° and {:.0}° run {:.0}° off straight just outside it but {:.0}° further out, where the junction's blob no longer bends them: paired as one stroke by their outer lines",
                    node,
                    a,
                    b,
                    near_deg,
                    outer_deg
                ),
            )
            .angle(o.outer_deg),
        );
    }
}

/// Records the pairing of every junction with more than two branches.
fn log_pairs(g: &SkeletonGraph, pairs: &[Vec<BranchPair>], t: &Similarity, log: &mut Vec<Decision>) {
    for (n, ps) in pairs.iter().enumerate() {
        if ps.len() < 3 {
            continue;
        }
        let c = g.nodes[n].centre;
        // The branch directions (image angle, degrees) now; the sentence when it is read.
        let toward = |e: usize| {
            let d = branch_dir(g, e, n);
            -d[1].atan2(d[0]).to_degrees()
        };
        let mut said = Vec::new();
        let mut alone = Vec::new();
        for &(e, m) in ps {
            match m {
                Some((f, dev)) if e < f => said.push((toward(e), toward(f), dev)),
                Some(_) => {}
                None => alone.push(toward(e)),
            }
        }
        let text = lazy_text!(
            "junction N{n}: branches paired straight through: {}; {}",
            if said.is_empty() {
                "none".to_string()
            } else {
                said.iter()
                    .map(|(a, b, dev)| {
                        // Past the usual limit only at a tee of thick ink (`pair_thick_tee`).
                        let tee = if *dev >= PAIR_MAX_DEG {
                            format!(", past {PAIR_MAX_DEG:.0}°: a tee of thick ink pairs up to {PAIR_MAX_THICK_TEE_DEG:.0}°")
                        } else {
                            String::new()
                        };
                        format!("{a:.0}° with {b:.0}° ({dev:.0}° off straight{tee})")
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            },
            if alone.is_empty() {
                "every branch has a partner".to_string()
            } else {
                format!(
                    "unpaired (a stroke ends or starts here): {}",
                    alone.iter().map(|a| format!("{a:.0}°")).collect::<Vec<_>>().join(", ")
                )
            }
        );
        log.push(
            Decision::new(Stage::Trace, "junction_pairs", vec![format!("N{n}")], text)
                .at(t.apply([c[0] + 0.5, c[1] + 0.5])),
        );
    }
}

/// Appends [`super::graph::line_steps`]`(a, b)` to `out` (the same pixels, without a vector of its own).
fn push_line_steps(out: &mut Vec<[i32; 2]>, a: [i32; 2], b: [i32; 2]) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let n = dx.abs().max(dy.abs());
    out.extend((1..=n).map(|k| {
        [
            a[0] + (dx as f64 * k as f64 / n as f64).round() as i32,
            a[1] + (dy as f64 * k as f64 / n as f64).round() as i32,
        ]
    }));
}

#[allow(clippy::too_many_arguments)]
fn trace_one(
    g: &SkeletonGraph,
    pairs: &[Vec<BranchPair>],
    splits: &[SplitCrossing],
    start: usize,
    first_edge: usize,
    consumed: &mut [bool],
    id: usize,
    dist: &[f32],
    w: usize,
    t: &Similarity,
    log: &mut Vec<Decision>,
) -> BasicStroke {
    let mut pixels: Vec<[i32; 2]> = Vec::new();
    let mut hist: Vec<[i32; 2]> = Vec::new();
    let mut d = (0i32, 0i32);
    let mut node = start;
    let mut edge = first_edge;
    let mut crossings = 0;
    // The first junction and the crossed stroke's edge of a split crossing just passed (no
    // edge across a corner: straight on to the second junction).
    let mut via: Option<(usize, Option<usize>)> = None;
    // The pixels to step through next (one buffer for every edge of the trace).
    let mut steps: Vec<[i32; 2]> = Vec::new();
    let stop = loop {
        consumed[edge] = true;
        let p = Branch::of(g, edge, node);
        steps.clear();
        if let Some(&last) = pixels.last() {
            // Through the node: last pixel → node centre → first pixel of the branch.
            let c = g.nodes[node].centre;
            let ci = [c[0].round() as i32, c[1].round() as i32];
            if let Some((first, e)) = via.take() {
                // A split crossing: through the first junction's centre, along the crossed
                // stroke's edge (not consumed: it stays that stroke's) to the second one's.
                let c0 = g.nodes[first].centre;
                push_line_steps(&mut steps, last, [c0[0].round() as i32, c0[1].round() as i32]);
                if let Some(e) = e {
                    for q in Branch::of(g, e, first).iter() {
                        let from = *steps.last().unwrap_or(&last);
                        push_line_steps(&mut steps, from, q);
                    }
                }
                let from = *steps.last().unwrap_or(&last);
                push_line_steps(&mut steps, from, ci);
                let from = *steps.last().unwrap_or(&last);
                push_line_steps(&mut steps, from, p.at(0));
            } else if g.nodes[node].kind == NodeKind::Junction {
                push_line_steps(&mut steps, last, ci);
                let from = *steps.last().unwrap_or(&last);
                push_line_steps(&mut steps, from, p.at(0));
            } else {
                push_line_steps(&mut steps, last, p.at(0));
            }
            steps.extend(p.iter().skip(1));
        } else {
            pixels.push(p.at(0));
            hist.push([0, 0]);
            steps.extend(p.iter().skip(1));
        }
        // At most one pixel per step: room for them all at once.
        pixels.reserve(steps.len());
        hist.reserve(steps.len());
        for &q in &steps {
            let Some(&last) = pixels.last() else { break };
            if q == last {
                continue;
            }
            let (dv, dh) = step_update(q[0] - last[0], q[1] - last[1]);
            d = (d.0 + dv, d.1 + dh);
            pixels.push(q);
            hist.push([d.0, d.1]);
        }
        let far = g.other(edge, node);
        let kind = g.nodes[far].kind;
        if matches!(kind, NodeKind::End | NodeKind::Isolated) {
            node = far;
            break StopReason::EndPoint;
        }
        // Fig. 6 at the branch point: unconsumed branches, most aligned with D first.
        let dv = [d.1 as f64, d.0 as f64];
        // At a junction only the branch paired with the one it arrived on may continue it.
        let paired = pairs[far].iter().find(|p| p.0 == edge).map(|p| p.1.map(|m| m.0));
        if kind == NodeKind::Junction && g.edges[edge].a != g.edges[edge].b {
            match paired {
                Some(Some(m)) if !consumed[m] => {}
                Some(None)
                    if let Some(s) =
                        splits.iter().find(|s| s.from == far && s.arrive == edge && !consumed[s.leave]) =>
                {
                    crossings += 1;
                    let (to, gap, dev) = (s.to, s.gap_px * t.scale, s.dev_deg);
                    let c = g.nodes[far].centre;
                    if let Some(k) = s.corner {
                        log.push(
                            Decision::new(
                                Stage::Trace,
                                "split_crossing_corner",
                                vec![format!("B{id}"), format!("N{far}"), format!("N{to}"), format!("N{k}")],
                                lazy_text!(
                                    "B{id} reaches junction N{far}, where its branch pairs with none, but runs on {dev:.0}° off straight into the unpaired branch of junction N{to}, {gap:.1} px away round the corner N{k} of the strokes it crosses (a 撇 cutting a frame's corner, 者's 日): continues straight across the corner"
                                ),
                            )
                            .at(t.apply([c[0] + 0.5, c[1] + 0.5]))
                            .angle(s.dev_deg),
                        );
                    } else {
                        log.push(
                        Decision::new(
                            Stage::Trace,
                            "split_crossing",
                            vec![format!("B{id}"), format!("N{far}"), format!("N{to}")],
                            lazy_text!(
                                "B{id} reaches junction N{far}, where its branch pairs with none, but runs on {dev:.0}° off straight into the unpaired branch of junction N{to}, {gap:.1} px along the stroke it crosses (thinning split the crossing in two): continues through both"
                            ),
                        )
                        .at(t.apply([c[0] + 0.5, c[1] + 0.5]))
                        .angle(s.dev_deg),
                    );
                    }
                    via = Some((far, s.corner.is_none().then_some(s.via)));
                    node = to;
                    edge = s.leave;
                    continue;
                }
                _ => {
                    node = far;
                    break StopReason::Unpaired;
                }
            }
        }
        // At a corner the skeleton itself turns sharply (graph::CORNER_TURN_DEG): D, summed
        // over the whole trace, may still point near the next branch after a long curve (尸's 撇
        // traced up from its tip into the 横), so the branch must also be aligned with the
        // direction just before the corner ([`arrival_dir`]).
        let local = (kind == NodeKind::Corner).then(|| arrival_dir(g, &pixels));
        // (edge, the larger of its angles to D and to the local direction, its angle to D).
        let mut cands: Vec<(usize, f64, f64)> = g.nodes[far]
            .edges
            .iter()
            .filter(|&&e| !consumed[e] && g.edges[e].alive)
            .filter(|&&e| kind != NodeKind::Junction || paired.is_none_or(|m| m == Some(e)))
            .map(|&e| {
                let l = leave_dir(g, e, far);
                let a = angle_between(dv, l);
                (e, local.map_or(a, |v| a.max(angle_between(v, l))), a)
            })
            .collect();
        // The node's centre, input image px, where its decisions are placed.
        let cpx = t.apply([g.nodes[far].centre[0] + 0.5, g.nodes[far].centre[1] + 0.5]);
        let mut corner_stop = None;
        if let Some(&(_, both, a)) = cands.iter().min_by(|x, y| x.2.total_cmp(&y.2))
            && a < ALIGN_MAX_DEG
            && cands.iter().all(|c| c.1 >= ALIGN_MAX_DEG)
        {
            corner_stop = Some(StopReason::CornerTurn { d_angle_deg: a, local_angle_deg: both });
            log.push(
                Decision::new(
                    Stage::Trace,
                    "corner_turns",
                    vec![format!("B{id}"), format!("N{far}")],
                    lazy_text!(
                        "B{id} reaches corner N{far}: a branch lies {a:.0}° from D, but {both:.0}° from the direction just before the corner (the skeleton turns there): the trace stops, the joining decides"
                    ),
                )
                .at(cpx)
                .angle(both),
            );
        }
        cands.sort_by(|a, b| a.1.total_cmp(&b.1));
        node = far;
        if let Some(stop) = corner_stop {
            break stop;
        }
        match cands.first() {
            Some(&(e, both, a)) if both < ALIGN_MAX_DEG => {
                crossings += 1;
                log.push(
                    Decision::new(
                        Stage::Trace,
                        "cross_straight",
                        vec![format!("B{id}"), format!("N{far}")],
                        lazy_text!(
                            "B{id} reaches {} N{far} with D = ({}, {}); the branch {a:.0}° from D continues it straight on",
                            if kind == NodeKind::Junction { "junction" } else { "corner" },
                            d.0,
                            d.1
                        ),
                    )
                    .at(cpx)
                    .angle(a),
                );
                edge = e;
            }
            Some(_) => {
                break StopReason::NoAlignedBranch {
                    best_angle_deg: cands.iter().map(|c| c.2).min_by(f64::total_cmp),
                };
            }
            None => break StopReason::NoAlignedBranch { best_angle_deg: None },
        }
    };
    let b = finish(id, pixels, hist, (start, first_edge), (node, edge), stop, dist, w, t);
    let stop = b.stop.clone();
    let why = move || match &stop {
        StopReason::EndPoint => "reached a line end".to_string(),
        StopReason::NoAlignedBranch { best_angle_deg: Some(a) } => {
            format!("no branch within {ALIGN_MAX_DEG:.0}° of D (best {a:.0}°)")
        }
        StopReason::NoAlignedBranch { best_angle_deg: None } => "every branch was already traced".to_string(),
        StopReason::CornerTurn { d_angle_deg, local_angle_deg } => format!(
            "at a corner: the branch {d_angle_deg:.0}° from D turns {local_angle_deg:.0}° from the direction just before it"
        ),
        StopReason::Isolated => "lone pixel".to_string(),
        StopReason::Unpaired => {
            "at a junction where its branch pairs with no other (the others are other strokes)".to_string()
        }
    };
    let dl = b.d_history.last().copied().unwrap_or([0, 0]);
    let (n_px, p0) = (b.pixels.len(), b.pixels[0]);
    log.push(
        Decision::new(
            Stage::Trace,
            "basic_stroke",
            vec![format!("B{id}")],
            lazy_text!(
                "B{id}: {} px from ({}, {}), final D = ({}, {}), {crossings} crossing(s); stopped: {}",
                n_px,
                p0[0],
                p0[1],
                dl[0],
                dl[1],
                why()
            ),
        )
        .distance(b.length * t.scale),
    );
    b
}

#[allow(clippy::too_many_arguments)]
fn finish(
    id: usize,
    pixels: Vec<[i32; 2]>,
    d_history: Vec<[i32; 2]>,
    (start_node, start_edge): (usize, usize),
    (end_node, end_edge): (usize, usize),
    stop: StopReason,
    dist: &[f32],
    w: usize,
    t: &Similarity,
) -> BasicStroke {
    let points_px = pixels.iter().map(|p| t.apply([p[0] as f64 + 0.5, p[1] as f64 + 0.5])).collect();
    let width_px = pixels
        .iter()
        .map(|p| {
            let i = p[1] as usize * w + p[0] as usize;
            2.0 * dist.get(i).copied().unwrap_or(0.5).max(0.5) as f64 * t.scale
        })
        .collect();
    let length = chain_length(&pixels);
    BasicStroke {
        id,
        pixels,
        points_px,
        width_px,
        d_history,
        start_node,
        end_node,
        stop,
        start_edge,
        end_edge,
        start_partner: None,
        end_partner: None,
        length,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_gap_limit_grows_for_shallow_crossings() {
        // Radius 5: 15 px at a right angle, 15 / sin 40° for a 撇 crossing a 横 at 40°, and
        // no more than 15 / sin 35° however flat the crossing.
        let base = SPLIT_CROSSING_WIDTHS * 10.0;
        assert!((split_gap_limit(5.0, [0.0, 1.0], [1.0, 0.0]) - base).abs() < 1e-9);
        let r = 40f64.to_radians();
        let l = split_gap_limit(5.0, [r.cos(), r.sin()], [1.0, 0.0]);
        assert!((l - base / r.sin()).abs() < 1e-9, "{l}");
        let flat = split_gap_limit(5.0, [1.0, 0.05], [1.0, 0.0]);
        assert!((flat - base / SPLIT_CROSSING_MIN_ANGLE_DEG.to_radians().sin()).abs() < 1e-9);
    }

    #[test]
    fn a_branch_reads_the_oriented_pixels_in_place() {
        use crate::strokes::graph::Edge;
        let mut g = SkeletonGraph::default();
        let chain = vec![[0, 0], [1, 1], [2, 1], [3, 2], [3, 3]];
        g.edges.push(Edge { a: 0, b: 1, pixels: chain, alive: true });
        g.edges.push(Edge { a: 2, b: 2, pixels: vec![[5, 5], [6, 5], [5, 5]], alive: true });
        g.edges.push(Edge { a: 3, b: 4, pixels: vec![[7, 7]], alive: true });
        for (e, n) in [(0, 0), (0, 1), (1, 2), (2, 3), (2, 4)] {
            let (b, want) = (Branch::of(&g, e, n), g.oriented(e, n));
            assert_eq!(b.iter().collect::<Vec<_>>(), want);
            assert_eq!(b.len(), want.len());
            assert_eq!(b.last(), want[want.len() - 1]);
            assert!((0..want.len()).all(|k| b.at(k) == want[k]));
        }
    }

    /// Skeleton graphs of random strokes (work px) with their distance maps.
    fn random_graphs(count: usize) -> Vec<(SkeletonGraph, Vec<f32>)> {
        let cfg = crate::profile::ExtractionConfig::default();
        let mut rng = fastrand::Rng::with_seed(11);
        (0..count)
            .filter_map(|_| {
                let segs: Vec<(f64, f64, f64, f64, f64)> = (0..rng.usize(3..9))
                    .map(|_| {
                        let mut c = || 15.0 + 170.0 * rng.f64();
                        (c(), c(), c(), c(), 3.0 + 6.0 * rng.f64())
                    })
                    .collect();
                let img = image::DynamicImage::ImageLuma8(crate::strokes::tests::draw_gray(200, 200, &segs));
                let g = crate::glyph::prepare(&img, &cfg).ok()?;
                let graph = SkeletonGraph::build(&g.skeleton, &g.distance, &cfg, &mut Vec::new());
                Some((graph, g.distance))
            })
            .collect()
    }

    #[test]
    fn one_pass_branch_measures_match_the_separate_ones() {
        let mut junctions = 0;
        for (g, dist) in random_graphs(40) {
            for (n, node) in g.nodes.iter().enumerate() {
                if !node.alive || node.kind != NodeKind::Junction {
                    continue;
                }
                junctions += 1;
                for &e in node.edges.iter().filter(|&&e| g.edges[e].alive && g.edges[e].a != g.edges[e].b) {
                    for outer in [false, true] {
                        let want = BranchMeasures {
                            ray: branch_ray(&g, e, n),
                            near_width: branch_near_width(&g, &dist, e, n),
                            far: branch_far_dir(&g, e, n),
                            outer: if outer { branch_outer_dir(&g, e, n) } else { None },
                        };
                        assert_eq!(branch_measures(&g, &dist, e, n, outer), want);
                    }
                }
            }
            for ed in &g.edges {
                assert_eq!(long_branch(&ed.pixels), chain_length(&ed.pixels) >= ENTRY_MIN_BRANCH_PX);
            }
        }
        assert!(junctions > 50, "the test must see junctions ({junctions})");
    }

    /// `far_dir` as it was before its single pass: the window's pixels collected, then the line
    /// from the first to the last of them.
    fn far_dir_collected(g: &SkeletonGraph, e: usize, n: usize, guard_other: bool) -> Option<[f64; 2]> {
        let win = FarWindow::of(g, e, n, guard_other);
        let window: Vec<[i32; 2]> = g.oriented(e, n).into_iter().filter(|&q| win.holds(q)).collect();
        if window.len() < 3 {
            return None;
        }
        let (a, b) = (window[0], window[window.len() - 1]);
        Some([(b[0] - a[0]) as f64, (b[1] - a[1]) as f64])
    }

    #[test]
    fn the_far_line_in_one_pass_matches_the_collected_window() {
        let (mut branches, mut lines) = (0, 0);
        for (g, _) in random_graphs(40) {
            for (n, node) in g.nodes.iter().enumerate() {
                if !node.alive || node.kind != NodeKind::Junction {
                    continue;
                }
                for &e in node.edges.iter().filter(|&&e| g.edges[e].alive && g.edges[e].a != g.edges[e].b) {
                    for guard in [false, true] {
                        let want = far_dir_collected(&g, e, n, guard);
                        assert_eq!(far_dir(&g, e, n, guard), want);
                        branches += 1;
                        lines += usize::from(want.is_some());
                    }
                }
            }
        }
        assert!(lines > 50 && lines < branches, "both outcomes must be seen ({lines} of {branches})");
    }

    #[test]
    fn the_step_update_is_table_i_of_the_neighbour() {
        for dx in -3..=3 {
            for dy in -3..=3 {
                assert_eq!(step_update(dx, dy), table_i(neighbour_index(dx, dy)), "({dx}, {dy})");
            }
        }
        assert_eq!(step_update(i32::MIN, 0), (0, 0));
    }

    #[test]
    fn pushed_line_steps_are_the_line_steps() {
        let mut rng = fastrand::Rng::with_seed(7);
        let mut out = vec![[9, 9]];
        for _ in 0..2000 {
            let a = [rng.i32(-20..20), rng.i32(-20..20)];
            let b = [rng.i32(-20..20), rng.i32(-20..20)];
            out.truncate(1);
            push_line_steps(&mut out, a, b);
            assert_eq!(out[1..], super::super::graph::line_steps(a, b)[..]);
        }
    }

    /// A direction leaving a junction at `deg` (image angle: counter-clockwise from the right,
    /// y down in the vector).
    fn at(deg: f64) -> [f64; 2] {
        let r = deg.to_radians();
        [r.cos(), -r.sin()]
    }

    #[test]
    fn a_heng_pie_corner_knob_is_a_foot() {
        // 之 at +1 px, junction N6: the 横 arrives from the left (its branch leaves left), the
        // knob runs on right 36.3 px (2.6 node radii) and the 撇 leaves down-left.
        let (knob, heng, pie) = ([15.0, 2.0], [-15.0, 1.0], [-12.0, 10.0]);
        assert_eq!(corner_knob_foot(knob, heng, pie, 36.3, 11.5, 13.8, 7.5), Some((0, 1)));
        assert_eq!(corner_knob_foot(knob, pie, heng, 36.3, 11.5, 13.8, 7.5), Some((1, 0)));
        // A 竖提's foot reads none of it: too long, and the 横 does not arrive from above.
        assert_eq!(corner_foot(knob, heng, pie, 36.3, 11.5, 13.8, 7.5), None);
        // A tiny free branch (5.6 px; 辭's was 4.8) is a trimmed end, not the corner's press.
        assert_eq!(corner_knob_foot(knob, heng, pie, 5.6, 11.5, 13.8, 7.5), None);
        // A 横 ending where a 撇 starts below it turns less (女 in 妍: about 112°).
        let at = |deg: f64| [deg.to_radians().cos(), -deg.to_radians().sin()];
        assert_eq!(corner_knob_foot(at(0.0), at(180.0), at(-112.0), 20.0, 8.0, 10.0, 6.5), None);
        assert_eq!(corner_knob_foot(at(0.0), at(180.0), at(-140.0), 20.0, 8.0, 10.0, 6.5), Some((0, 1)));
        // The leaving piece must run down: a knob with a stroke leaving up-left is no corner.
        assert_eq!(corner_knob_foot(at(0.0), at(180.0), at(140.0), 20.0, 8.0, 10.0, 6.5), None);
    }

    #[test]
    fn corner_foot_is_a_wide_short_branch_past_a_sharp_down_then_right_turn() {
        // 饨's 饣: the 竖 leaves the junction up (86°), the 提 up to the right (36°), and the
        // foot runs on down (-100°) 21 px, 8.9 px half wide (junction radius 11.2, median 6.5).
        let (t, u, v) = (at(-100.0), at(86.0), at(36.0));
        assert_eq!(corner_foot(t, u, v, 21.3, 8.9, 11.2, 6.5), Some((0, 1)));
        // The branches in another order: the roles follow the geometry.
        assert_eq!(corner_foot(t, v, u, 21.3, 8.9, 11.2, 6.5), Some((1, 0)));
        // 糸's 撇折 (係): arriving down-left (51°), leaving flat to the right (4°).
        assert_eq!(corner_foot(at(-135.0), at(51.0), at(4.0), 18.5, 7.0, 8.8, 6.5), Some((0, 1)));
        // A stroke's tapering end, not the corner's ink: a stroke of its own.
        assert_eq!(corner_foot(t, u, v, 21.3, 0.8 * 6.5, 11.2, 6.5), None);
        // Longer than the corner's ink reaches.
        assert_eq!(corner_foot(t, u, v, 2.7 * 11.2, 8.9, 11.2, 6.5), None);
        // A 竖 running on down past a 横 that starts at its side (阳: 82° and 7°, 105° off
        // straight): no sharp turn.
        assert_eq!(corner_foot(at(-90.0), at(82.0), at(7.0), 18.0, 6.5, 10.0, 6.5), None);
        // 人's apex (餄): the 撇 leaves down to the left, the 捺 down to the right, the head
        // runs up: no stroke arrives running down there.
        assert_eq!(corner_foot(at(84.0), at(-112.0), at(-48.0), 30.0, 9.5, 10.3, 6.5), None);
        // The mirror image (a turn down then to the left) is no 竖提.
        assert_eq!(corner_foot(at(-80.0), at(94.0), at(144.0), 21.3, 8.9, 11.2, 6.5), None);
        // Each angle limit alone (every other one met): a turn of 100° (< 110°) ...
        assert_eq!(corner_foot(at(-90.0), at(115.0), at(35.0), 21.3, 8.9, 11.2, 6.5), None);
        // ... a piece arriving 70° off straight down (> 60°) ...
        assert_eq!(corner_foot(at(-160.0), at(20.0), at(-20.0), 21.3, 8.9, 11.2, 6.5), None);
        // ... and one leaving 32° below the horizontal (< −30°); at 28° below it is a foot.
        assert_eq!(corner_foot(at(190.0), at(35.0), at(-32.0), 21.3, 8.9, 11.2, 6.5), None);
        assert_eq!(corner_foot(at(190.0), at(35.0), at(-28.0), 21.3, 8.9, 11.2, 6.5), Some((0, 1)));
        // A branch of no length has no direction: no foot.
        assert_eq!(corner_foot([0.0, 0.0], u, v, 21.3, 8.9, 11.2, 6.5), None);
    }

    #[test]
    fn entry_bend_needs_the_lower_branch_to_swing_aside_alone() {
        // 洼's 圭: the upper 竖 runs straight into the middle 横 (near and far lines agree), the
        // lower one leaves it 22° aside and then runs on in line with the upper one.
        let (up, up_far) = ([0.0, -1.0], [0.0, -1.0]);
        let (down, down_far) = ([-0.4, 1.0], [0.035, 1.0]);
        let dev = angle_between(up, [-down[0], -down[1]]);
        let bend = entry_bend(up, down, up_far, down_far, dev).unwrap();
        assert!((bend - 23.8).abs() < 0.5, "{bend}");
        // The same seen from the lower branch.
        assert!(entry_bend(down, up, down_far, up_far, dev).is_some());
        // The bend on the upper side: one 竖 crossing, its skeleton pulled inside the 横.
        let up_bent = [0.4, -1.0];
        let dev_up = angle_between(up_bent, [0.0, -1.0]);
        assert_eq!(entry_bend(up_bent, [0.0, 1.0], up_far, [0.0, 1.0], dev_up), None);
        // The far lines are not in line: two strokes meeting at an angle, left to the pairing.
        assert_eq!(entry_bend(up, down, up_far, [-0.4, 1.0], dev), None);
        // Too straight near the junction, or not steep: no rule.
        assert_eq!(entry_bend(up, [-0.1, 1.0], up_far, down_far, 5.7), None);
        assert_eq!(entry_bend([1.0, -0.2], [-1.0, 0.6], [1.0, -0.2], [-1.0, 0.2], dev), None);
    }

    #[test]
    fn knob_bend_needs_a_weaker_bend_and_a_slightly_wider_start_together() {
        // 赴 1 px thicker: the lower 竖 leaves 土's bottom 横 about 11° aside (under the entry
        // bend's 12°) and 0.7 px wider (under the entry knob's 1.25 px); the far lines in line.
        let (up, up_far) = ([0.0, -1.0], [0.0, -1.0]);
        let (down, down_far) = ([-0.2, 1.0], [0.0, 1.0]);
        let dev = angle_between(up, [-down[0], -down[1]]);
        assert!(dev < ENTRY_MIN_DEV_DEG && dev > KNOB_BEND_MIN_DEG, "{dev}");
        assert_eq!(entry_bend(up, down, up_far, down_far, dev), None);
        let bend = knob_bend(up, down, up_far, down_far, dev, 4.0, 4.7).unwrap();
        assert!((bend - 11.3).abs() < 0.5, "{bend}");
        // The same seen from the lower branch (its width first).
        assert!(knob_bend(down, up, down_far, up_far, dev, 4.7, 4.0).is_some());
        // Not wider below, or the upper one wider: a crossing that bends (氟).
        assert_eq!(knob_bend(up, down, up_far, down_far, dev, 4.0, 4.3), None);
        assert_eq!(knob_bend(up, down, up_far, down_far, dev, 4.7, 4.0), None);
        // Wider by a full knob: the entry knob's to judge.
        assert_eq!(knob_bend(up, down, up_far, down_far, dev, 4.0, 5.5), None);
        // Far lines a little out of line (酞: 4.6°): not taken on the weaker signs.
        let up_aside = [0.08, -1.0];
        assert!(entry_bend(up, [-0.25, 1.0], up_aside, down_far, 14.0).is_some());
        assert_eq!(knob_bend(up, down, up_aside, down_far, dev, 4.0, 4.7), None);
        // The upper branch bends as well: one 竖 crossing.
        assert_eq!(knob_bend([0.1, -1.0], down, up_far, down_far, dev, 4.0, 4.7), None);
        // Too straight near the junction.
        assert_eq!(knob_bend(up, [-0.1, 1.0], up_far, down_far, 5.7, 4.0, 4.7), None);
    }

    #[test]
    fn heng_through_shu_takes_a_flat_pair_across_a_steep_one() {
        let ray = |d: [f64; 2]| ([0.0, 0.0], d);
        // 肀's 横 (branches 0, 2) across 庸's 竖 (branches 1, 3).
        let rays = [ray([-1.0, 0.07]), ray([0.0, -1.0]), ray([1.0, -0.07]), ray([0.05, 1.0])];
        assert!(heng_through_shu(&rays, 0, 2, 45.0));
        // The 竖 as the pair: the other two are flat, not steep (洼's stacked 竖 stay the taper
        // rule's).
        assert!(!heng_through_shu(&rays, 1, 3, 45.0));
        // The steep two both leave upwards: no 竖 running through.
        let up = [ray([-1.0, 0.0]), ray([0.3, -1.0]), ray([1.0, 0.0]), ray([-0.3, -1.0])];
        assert!(!heng_through_shu(&up, 0, 2, 45.0));
        // Three branches: no crossing.
        assert!(!heng_through_shu(&rays[..3], 0, 2, 45.0));
    }

    #[test]
    fn heng_crossing_takes_a_heng_not_a_ti() {
        // 土's bottom 横, rising a little to the right.
        assert!(heng_crossing([[-1.0, 0.05], [1.0, -0.15]]));
        // 扌's 提 across its 竖钩 (担 at 128 px: 21° and 32°).
        assert!(!heng_crossing([[-1.0, 0.38], [1.0, -0.62]]));
        // A steep branch is no 横.
        assert!(!heng_crossing([[-1.0, 0.0], [0.2, 1.0]]));
    }

    #[test]
    fn outer_lines_rank_the_pairs_the_near_lines_limit_them() {
        // 石's 撇 at 口's top-left corner: branches 0 (the 撇 above), 1 (口's 竖), 2 (the 撇
        // below), 3 (口's 横). Near the junction 0-1 is straightest (23°), so greedily 0-1 and
        // then 2-3 (38°); further out 0-2 run 16° apart and 0-1 30°.
        let inf = f64::INFINITY;
        let dev = vec![
            vec![inf, 23.0, 25.0, inf],
            vec![23.0, inf, inf, inf],
            vec![25.0, inf, inf, 38.0],
            vec![inf, inf, 38.0, inf],
        ];
        assert_eq!(straightest_pairs(&dev, &dev, PAIR_MAX_DEG), vec![Some(1), Some(0), Some(3), Some(2)]);
        let outer =
            [[inf, 30.0, 16.0, inf], [30.0, inf, inf, inf], [16.0, inf, inf, 37.0], [inf, inf, 37.0, inf]];
        let rank: Vec<Vec<f64>> =
            (0..4).map(|i| (0..4).map(|j| dev[i][j].min(outer[i][j])).collect()).collect();
        // The 撇's two parts pair; 口's 竖 and 横 meet at a corner, unpaired.
        assert_eq!(straightest_pairs(&dev, &rank, PAIR_MAX_DEG), vec![Some(2), None, Some(0), None]);
        // A pair straight only further out is still no pair: the near lines limit it.
        let mut far_only = dev.clone();
        far_only[0][2] = PAIR_MAX_DEG + 5.0;
        far_only[2][0] = PAIR_MAX_DEG + 5.0;
        assert_eq!(straightest_pairs(&far_only, &rank, PAIR_MAX_DEG)[0], Some(1));
    }

    /// A junction at (50, 50) with four straight 40 px branches (right, left, up, down; half
    /// width 6 px, the junction's radius 6 px), the lower one only `foot` px half wide up to
    /// 8 px from the centre: a 竖 whose end touches the 横 from below when `foot` is small.
    fn cross_with_foot(foot: f32, thick_ink: bool) -> (SkeletonGraph, Vec<f32>) {
        let (w, mut g, mut dist) = junction_at_50(4, thick_ink);
        for (e, (dx, dy)) in [(1, 0), (-1, 0), (0, -1), (0, 1)].into_iter().enumerate() {
            let pixels: Vec<[i32; 2]> = (1..=40).map(|k| [50 + dx * k, 50 + dy * k]).collect();
            for (k, p) in pixels.iter().enumerate() {
                dist[p[1] as usize * w + p[0] as usize] = if dy == 1 && k < 8 { foot } else { 6.0 };
            }
            push_branch(&mut g, e, pixels);
        }
        (g, dist)
    }

    /// A 100 × 100 px graph with one junction node at (50, 50) (radius and half width 6 px, median
    /// half width 6 px) that `branches` edges will leave, and its distance map (0 but the centre):
    /// the image width, the graph and the map.
    fn junction_at_50(branches: usize, thick_ink: bool) -> (usize, SkeletonGraph, Vec<f32>) {
        let w = 100usize;
        let mut g = SkeletonGraph { work_width: w, median_radius: 6.0, thick_ink, ..Default::default() };
        let mut dist = vec![0.0f32; w * w];
        dist[50 * w + 50] = 6.0;
        g.nodes.push(crate::strokes::graph::Node {
            kind: NodeKind::Junction,
            pixels: vec![[50, 50]],
            centre: [50.0, 50.0],
            radius: 6.0,
            edges: (0..branches).collect(),
            alive: true,
        });
        (w, g, dist)
    }

    /// Adds branch `e` (work px, from the junction node 0 outwards) to `g`: the edge and the free
    /// end node (radius 6 px) at its last pixel.
    fn push_branch(g: &mut SkeletonGraph, e: usize, pixels: Vec<[i32; 2]>) {
        let end = *pixels.last().unwrap_or(&[50, 50]);
        g.nodes.push(crate::strokes::graph::Node {
            kind: NodeKind::End,
            pixels: vec![end],
            centre: [end[0] as f64, end[1] as f64],
            radius: 6.0,
            edges: vec![e],
            alive: true,
        });
        g.edges.push(crate::strokes::graph::Edge { a: 0, b: e + 1, pixels, alive: true });
    }

    /// A junction of three straight branches leaving (50, 50) at these image angles (degrees, y
    /// down), 40 px long and 6 px half wide, median half width 6 px.
    fn tee(angles: [f64; 3], thick_ink: bool) -> (SkeletonGraph, Vec<f32>) {
        let (w, mut g, mut dist) = junction_at_50(3, thick_ink);
        for (e, a) in angles.into_iter().enumerate() {
            let (c, s) = (a.to_radians().cos(), a.to_radians().sin());
            let mut pixels: Vec<[i32; 2]> = Vec::new();
            for k in 1..=40 {
                let p = [50 + (k as f64 * c).round() as i32, 50 + (k as f64 * s).round() as i32];
                if pixels.last() != Some(&p) {
                    pixels.push(p);
                }
            }
            for p in &pixels {
                dist[p[1] as usize * w + p[0] as usize] = 6.0;
            }
            push_branch(&mut g, e, pixels);
        }
        (g, dist)
    }

    #[test]
    fn a_tee_of_thick_ink_pairs_a_through_stroke_bent_past_45_degrees() {
        // Branch 0 leaves left, branch 1 50° off straight on from it, branch 2 down to the left
        // (over 100° off straight on from both).
        for (thick, want) in [(false, None), (true, Some(1))] {
            let (g, dist) = tee([180.0, 50.0, 110.0], thick);
            let p = pairing(&g, &dist);
            assert_eq!(mate_of(&p, 0), want, "thick ink: {thick}");
            assert_eq!(mate_of(&p, 2), None);
        }
        // Past the thick-ink limit (60°) no pair either way.
        let (g, dist) = tee([180.0, 60.0, 120.0], true);
        assert_eq!(mate_of(&pairing(&g, &dist), 0), None);
        assert_eq!(pair_max_deg(true, 4), PAIR_MAX_DEG);
        assert_eq!(pair_max_deg(true, 3), PAIR_MAX_THICK_TEE_DEG);
    }

    fn mate_of(p: &Pairing, e: usize) -> Option<usize> {
        p.pairs[0].iter().find(|b| b.0 == e).and_then(|b| b.1.map(|m| m.0))
    }

    #[test]
    fn a_branch_narrowing_into_a_junction_of_thick_ink_pairs_with_none() {
        // The lower branch is 2.5 of 6 px half wide where it leaves the junction: a stroke's end
        // touching the 横, not a 竖 crossing it.
        let (g, dist) = cross_with_foot(2.5, true);
        let ratio = branch_taper(&g, &dist, 3, 0).unwrap_or(f64::NAN);
        assert!((ratio - 2.5 / 6.0).abs() < 1e-9, "{ratio}");
        assert_eq!(branch_taper(&g, &dist, 2, 0), Some(1.0));
        let p = pairing(&g, &dist);
        assert_eq!(mate_of(&p, 0), Some(1), "the 横 still runs through");
        assert_eq!(mate_of(&p, 2), None);
        assert_eq!(mate_of(&p, 3), None);
        assert_eq!(p.tapers.len(), 1);
        assert_eq!(p.tapers[0].edges, [3, 2]);
        // The same ink with the usual pen, or a foot as wide as the rest (0.6 > 0.55), pairs.
        for (foot, thick) in [(2.5, false), (3.6, true)] {
            let (g, dist) = cross_with_foot(foot, thick);
            let p = pairing(&g, &dist);
            assert_eq!(mate_of(&p, 2), Some(3), "foot {foot} thick {thick}");
            assert!(p.tapers.is_empty());
        }
    }

    /// A junction at (50, 50) of ink as drawn with a 竖 (branches 0 up and 1 down) and a
    /// diagonal (2 leaving along `diag`, 3 the opposite way), 40 steps each, 6 px half wide but
    /// branch 2, only `tail` px half wide up to its 8th pixel.
    fn cross_with_tail(diag: (i32, i32), tail: f32) -> (SkeletonGraph, Vec<f32>) {
        let (w, mut g, mut dist) = junction_at_50(4, false);
        let (dx, dy) = diag;
        for (e, (dx, dy)) in [(0, -1), (0, 1), (dx, dy), (-dx, -dy)].into_iter().enumerate() {
            let pixels: Vec<[i32; 2]> = (1..=40).map(|k| [50 + dx * k, 50 + dy * k]).collect();
            for (k, p) in pixels.iter().enumerate() {
                dist[p[1] as usize * w + p[0] as usize] = if e == 2 && k < 8 { tail } else { 6.0 };
            }
            push_branch(&mut g, e, pixels);
        }
        (g, dist)
    }

    #[test]
    fn a_pie_tail_ending_at_a_junction_of_ink_as_drawn_pairs_with_none() {
        // 豕: the short 撇 from the upper right ends on the 弯钩 (2.5 of 6 px half wide where it
        // leaves the junction), the long 撇 starts on its other side in line.
        let (g, dist) = cross_with_tail((1, -1), 2.5);
        assert!(!g.thick_ink);
        let p = pairing(&g, &dist);
        assert_eq!(mate_of(&p, 0), Some(1), "the 竖 still runs through");
        assert_eq!(mate_of(&p, 2), None);
        assert_eq!(mate_of(&p, 3), None);
        assert_eq!(p.tapers.len(), 1);
        assert_eq!(p.tapers[0].edges, [2, 3]);
        // A tail as wide as the rest (a 撇 crossing), or a narrow upper-left branch (no 撇),
        // pairs.
        for (diag, tail) in [((1, -1), 6.0), ((-1, -1), 2.5)] {
            let (g, dist) = cross_with_tail(diag, tail);
            let p = pairing(&g, &dist);
            assert_eq!(mate_of(&p, 2), Some(3), "diagonal {diag:?} tail {tail}");
            assert!(p.tapers.is_empty());
        }
        // The upper branch must taper, the lower not, and the pair run as a 撇 (11° is a 横).
        assert_eq!(pie_tail([1.0, -1.0], [-1.0, 1.0], |x| [Some(0.4), Some(1.0)][x]), Some((0, 0.4)));
        assert_eq!(pie_tail([-1.0, 1.0], [1.0, -1.0], |x| [Some(1.0), Some(0.4)][x]), Some((1, 0.4)));
        assert_eq!(pie_tail([1.0, -1.0], [-1.0, 1.0], |x| [Some(0.4), Some(0.4)][x]), None);
        assert_eq!(pie_tail([1.0, -0.2], [-1.0, 0.2], |x| [Some(0.4), Some(1.0)][x]), None);
    }

    #[test]
    fn a_taper_needs_two_widths_read_before_the_far_node() {
        // 6 px radius, 12 px span: the reads lie 12, 18, 24 and 30 px from the centre, each
        // taken only one median radius (6 px) short of the branch's chain length. A branch of
        // 20 pixels (19 px long) allows one read: no ratio; of 26 pixels (25 px), two.
        let (mut g, dist) = cross_with_foot(2.5, true);
        g.edges[3].pixels.truncate(20);
        assert_eq!(branch_taper(&g, &dist, 3, 0), None);
        let (mut g, dist) = cross_with_foot(2.5, true);
        g.edges[3].pixels.truncate(26);
        let ratio = branch_taper(&g, &dist, 3, 0).unwrap_or(f64::NAN);
        assert!((ratio - 2.5 / 6.0).abs() < 1e-9, "{ratio}");
    }

    #[test]
    fn a_curved_branch_reads_no_width_it_does_not_reach() {
        // The lower branch runs 18 px down, 10 px right and 10 px back up (37 px long): its
        // pixels never get 24 px from the centre (20.6 px at most), so only the reads at 12 and
        // 18 px count; the far node's blob at its last pixel (12 px half wide) is not read.
        let (mut g, mut dist) = cross_with_foot(2.5, true);
        let w = g.work_width;
        let mut pixels: Vec<[i32; 2]> = (1..=18).map(|k| [50, 50 + k]).collect();
        pixels.extend((1..=10).map(|k| [50 + k, 68]));
        pixels.extend((1..=10).map(|k| [60, 68 - k]));
        for (k, q) in pixels.iter().enumerate() {
            dist[q[1] as usize * w + q[0] as usize] = if k < 8 { 2.5 } else { 6.0 };
        }
        let end = pixels[pixels.len() - 1];
        dist[end[1] as usize * w + end[0] as usize] = 12.0;
        g.edges[3].pixels = pixels;
        let d = |q: [i32; 2]| (((q[0] - 50).pow(2) + (q[1] - 50).pow(2)) as f64).sqrt();
        assert!(g.edges[3].pixels.iter().all(|&q| d(q) < 24.0));
        assert_eq!(branch_taper(&g, &dist, 3, 0), Some(2.5 / 6.0));
    }

    #[test]
    fn a_pie_onto_a_frame_corner_is_kept_from_the_shu_from_20_degrees() {
        // 鸠's 鸟: the 撇 arrives at 58°, the 竖 leaves at -94° (28° off straight on, under the
        // usual 35°) and the 横 at 13°: at a frame's top-left corner the pair is kept apart.
        let (up, down) = (at(58.0), at(-94.0));
        let dev = angle_between(up, [-down[0], -down[1]]);
        assert!((dev - 28.0).abs() < 0.5, "{dev}");
        assert!(!pie_then_down_pair(up, down, dev));
        assert!(pie_then_down_pair_over(up, down, dev, PIE_ON_CORNER_MIN_TURN_DEG));
        // The third branch: a 横 leaving to the right, not a 撇's tail or a steep stroke.
        assert!(flat_right(at(13.0)) && flat_right(at(-20.0)));
        assert!(!flat_right(at(45.0)) && !flat_right(at(-135.0)));
    }

    #[test]
    fn a_pie_arriving_does_not_pair_with_a_shu_leaving() {
        // 喈's 白: the 撇 on top arrives from up to the right at the frame's top-left corner and
        // the side leaves straight down, 39° off straight on (the pair logged there; traced as
        // one, the 撇 ran on down the side).
        let (up, down) = (at(50.0), at(-91.0));
        let dev = angle_between(up, [-down[0], -down[1]]);
        assert!((dev - 39.0).abs() < 0.5, "{dev}");
        assert!(pie_then_down_pair(up, down, dev));
        // Either order of the branches.
        assert!(pie_then_down_pair(down, up, dev));
        // A 撇 into a 竖 nearly straight on (under the connection's 35°): left to the pairing.
        assert!(!pie_then_down_pair(at(60.0), at(-100.0), 20.0));
        assert!(pie_then_down_pair(at(60.0), at(-100.0), PIE_THEN_DOWN_MIN_TURN_DEG + 1.0));
        // Past the pairing's limit they are no pair anyway: nothing to keep apart.
        let (up5, down5) = (at(30.0), at(-95.0));
        assert!(!pie_then_down_pair(up5, down5, angle_between(up5, [-down5[0], -down5[1]])));
        // A 竖 arriving from straight above (within the connection's limit: one stroke).
        let (up2, down2) = (at(70.0), at(-92.0));
        assert!(!pie_then_down_pair(up2, down2, angle_between(up2, [-down2[0], -down2[1]])));
        // A 撇 running on down to the left (撇 through a crossing), or a 竖 turning into a 撇
        // below (竖撇): no 撇 then 竖.
        let (up3, down3) = (at(50.0), at(-120.0));
        assert!(!pie_then_down_pair(up3, down3, angle_between(up3, [-down3[0], -down3[1]])));
        let (up4, down4) = (at(90.0), at(-125.0));
        assert!(!pie_then_down_pair(up4, down4, angle_between(up4, [-down4[0], -down4[1]])));
    }

    #[test]
    fn far_in_line_needs_steep_far_lines_in_line_and_close() {
        // 杉's 木 (work px): the upper half leaves at (92, 88) going up, the lower at (87, 114)
        // going down; their near rays miss each other by 10 px, their far lines by less.
        let (a, b, max) = ([92.0, 88.0], [87.0, 114.0], 9.2);
        assert!(branch_offset(a, [-1.0, -11.0], b, [3.0, 9.0]) > max);
        let dev = far_in_line(a, b, [0.0, -12.0], [-1.0, 12.0], max).expect("in line");
        assert!(dev > 4.0 && dev < 5.0, "{dev}");
        // An unmeasured far line, one that bends away, or a flat pair (豕's 撇 through the 弯钩).
        assert_eq!(far_in_line(a, b, [0.0, 0.0], [-1.0, 12.0], max), None);
        assert_eq!(far_in_line(a, b, [0.0, -12.0], [4.0, 12.0], max), None);
        assert_eq!(far_in_line([100.0, 100.0], [90.0, 110.0], [12.0, -10.0], [-12.0, 10.0], 8.0), None);
        // Far lines parallel but side by side (蚩: two strokes from either side).
        assert_eq!(far_in_line([92.0, 88.0], [80.0, 114.0], [0.0, -12.0], [0.0, 12.0], max), None);
    }

    #[test]
    fn entry_knob_needs_a_wider_lower_branch_a_bend_and_a_vertical() {
        // 挂's 圭: the branch below is 1.5 px wider and the two bend 21° off straight.
        let down = [0.4, 1.0];
        assert_eq!(entry_knob(down, 7.0, 5.5, 21.0, ENTRY_MIN_DEV_DEG), Some(1.5));
        // The same seen from the upper branch (pointing up): the lower one is still `wb`.
        assert_eq!(entry_knob([-0.4, -1.0], 5.5, 7.0, 21.0, ENTRY_MIN_DEV_DEG), Some(1.5));
        // A difference, not a ratio: 2 px thicker strokes keep the knob.
        assert_eq!(entry_knob(down, 9.0, 7.5, 21.0, ENTRY_MIN_DEV_DEG), Some(1.5));
        // Straighter than the bend limit: one 竖 crossing.
        assert_eq!(entry_knob(down, 7.0, 5.5, ENTRY_MIN_DEV_DEG - 1.0, ENTRY_MIN_DEV_DEG), None);
        // The upper branch is the wider one: a stroke does not start with a knob below.
        assert_eq!(entry_knob(down, 5.5, 7.0, 21.0, ENTRY_MIN_DEV_DEG), None);
        // Not enough wider.
        assert_eq!(entry_knob(down, 6.5, 5.5, 21.0, ENTRY_MIN_DEV_DEG), None);
        // Flatter than the tilt limit: not a 竖.
        assert_eq!(entry_knob([1.0, 1.0], 7.0, 5.5, 21.0, ENTRY_MIN_DEV_DEG), None);
        assert_eq!(entry_knob([1.0, 0.1], 7.0, 5.5, 21.0, ENTRY_MIN_DEV_DEG), None);
        // 哥 at +1 px: an 8° bend is a knob only under the thick-ink limit.
        assert_eq!(entry_knob(down, 7.5, 5.5, 8.0, ENTRY_MIN_DEV_DEG), None);
        assert_eq!(entry_knob(down, 7.5, 5.5, 8.0, ENTRY_MIN_DEV_THICK_DEG), Some(2.0));
        assert_eq!(entry_knob(down, 7.5, 5.5, ENTRY_MIN_DEV_THICK_DEG - 0.5, ENTRY_MIN_DEV_THICK_DEG), None);
    }
}
