//! End refinement of the finished strokes: moves each stroke's two ends to where a writer's
//! centre line (the reference medians) ends, which the skeleton does not reach.
//!
//! Thinning stops a free stroke end about a half width short of the ink's tip, and spur
//! pruning cuts off a stroke head that overshoots a junction; a stroke that ends against a
//! crossing stroke instead runs on to that stroke's centre line. Measured on the tuning 4/5 of
//! the reference set (256 px, 6 730 matched strokes), with the end tangent t taken over the
//! last [`END_TANGENT_WORK_PX`] of the stroke and D the run of ink from the end along t:
//! - at a free end (a skeleton line end, or an end at a junction where a spur was pruned), the
//!   reference ends `D − 0.45·h` beyond the skeleton end (h: the stroke's median half width);
//! - at a junction, it ends about [`JUNCTION_TRIM_WORK_PX`] before the junction centre: near
//!   the crossing stroke's edge, not its centre line;
//! - except where a stroke written down-left (a 撇) starts at a junction: the reference
//!   starts ~6 px beyond it, at the head above the crossing stroke (女, 友), so that end is
//!   extended as a free end;
//! - at a corner (a 折 split, no spur) the skeleton end is already right.
//!
//! The scorer resamples a stroke by arc length, so an end off by a few px shifts every point:
//! the ends were most of the mean distance (3.14 px; 1.21 px with both ends put at the
//! reference's, along its tangent). Extension follows the end tangent and stops inside the
//! ink; trimming only shortens: the centre line stays smooth and inside the ink, as the robot
//! writes it. Widths of new points are read from the distance map, as tracing does.

use super::decision::{Decision, Stage};
use super::graph::{NodeKind, SkeletonGraph};
use super::trace::BasicStroke;
use super::{Stroke, dist};
use crate::glyph::{Bitmap, Similarity};
use crate::lazy_text;

/// Length over which an end's tangent is measured (chord from the end point to the first point
/// at least this far from it), work px.
pub const END_TANGENT_WORK_PX: f64 = 7.0;

/// A free end is moved to this many of the stroke's median half widths before the ink's edge,
/// along its tangent (negative moves trim).
pub const FREE_END_INSET_HALF_WIDTHS: f64 = 0.45;

/// An end is extended by at most this many of the stroke's median half widths: a longer run of
/// ink along the tangent is another stroke's body (的: 38 px along the 白's side before the cap).
/// Tuning 4/5 model: 2.373 px uncapped, 2.361 with 3, 2.350 with 4.
pub const MAX_EXTENSION_HALF_WIDTHS: f64 = 4.0;

/// The ink run along the tangent is followed at most this far, work px.
pub const MAX_RUN_WORK_PX: f64 = 48.0;

/// Ray-marching step, work px.
const RUN_STEP_WORK_PX: f64 = 0.25;

/// What the glyph offers the pass: images at work size and the map to the input image.
#[derive(Debug, Clone, Copy)]
pub struct RefineInput<'a> {
    /// Binary glyph at work size.
    pub binary: &'a Bitmap,
    /// Distance to the background of each work pixel (≈ local half width), work px.
    pub distance: &'a [f32],
    /// Maps work px to the strokes' frame (the upright image frame, px; scale and offset).
    pub frame_from_work: Similarity,
    /// The skeleton graph the strokes were traced on.
    pub graph: &'a SkeletonGraph,
    /// The basic strokes the strokes are made of.
    pub basics: &'a [BasicStroke],
}

/// How a stroke end sits in the skeleton graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndKind {
    /// A skeleton line end, or any end where a spur (an overshooting head) was pruned.
    Free,
    /// A junction with another stroke (the stroke ends against it).
    Junction,
    /// The start of a stroke written down-left or left (a 撇) at a junction: the brush enters
    /// above the crossing stroke (女, 友), so the end is extended through it as a free end.
    Head,
    /// A corner split (折), or unknown: left as it is.
    Keep,
}

/// What was done to one end, image px (positive: extended, negative: trimmed).
#[derive(Debug, Clone, Copy, PartialEq)]
struct EndMove {
    kind: EndKind,
    moved_px: f64,
}

impl RefineInput<'_> {
    fn work_from_image(&self, p: [f64; 2]) -> [f64; 2] {
        self.frame_from_work.inverse().apply(p)
    }

    fn is_ink(&self, w: [f64; 2]) -> bool {
        self.binary.get(w[0].floor() as i32, w[1].floor() as i32)
    }

    /// Distance value at a work point (0 outside), work px.
    fn half_width_at(&self, w: [f64; 2]) -> f64 {
        let (x, y) = (w[0].floor(), w[1].floor());
        if x < 0.0 || y < 0.0 || x >= self.binary.width as f64 || y >= self.binary.height as f64 {
            return 0.0;
        }
        let i = y as usize * self.binary.width + x as usize;
        self.distance.get(i).copied().unwrap_or(0.0) as f64
    }

    /// Length of the ink run from `w` along the unit vector `t`, work px.
    fn ink_run(&self, w: [f64; 2], t: [f64; 2]) -> f64 {
        let steps = (MAX_RUN_WORK_PX / RUN_STEP_WORK_PX) as usize;
        for k in 0..steps {
            let s = k as f64 * RUN_STEP_WORK_PX;
            if !self.is_ink([w[0] + s * t[0], w[1] + s * t[1]]) {
                return s;
            }
        }
        MAX_RUN_WORK_PX
    }

    /// The kind of the graph node `n` as a stroke end.
    fn end_kind(&self, n: usize) -> EndKind {
        let Some(node) = self.graph.nodes.get(n) else { return EndKind::Keep };
        let reach = 2.0 * node.radius.max(1.0);
        let spur = self.graph.spur_sites.iter().any(|s| dist(*s, node.centre) < reach);
        match node.kind {
            NodeKind::End if self.graph.neck_ends.contains(&n) => EndKind::Keep,
            NodeKind::End => EndKind::Free,
            _ if spur => EndKind::Free,
            NodeKind::Junction => EndKind::Junction,
            NodeKind::Corner | NodeKind::Isolated => EndKind::Keep,
        }
    }

    /// Kinds of a stroke's start and end (from its first and last basic strokes).
    fn stroke_end_kinds(&self, s: &Stroke) -> (EndKind, EndKind) {
        let node = |r: &super::BasicRef, last: bool| -> Option<usize> {
            let b = self.basics.get(r.basic)?;
            if b.pixels.len() < 2 {
                return None;
            }
            Some(if r.reversed != last { b.end_node } else { b.start_node })
        };
        let kind = |n: Option<usize>| n.map_or(EndKind::Keep, |n| self.end_kind(n));
        (kind(s.basic.first().and_then(|r| node(r, false))), kind(s.basic.last().and_then(|r| node(r, true))))
    }
}

/// Moves the ends of every stroke (see the module doc); strokes keep their order, direction,
/// basic strokes and kind. Logs one [`Decision`] per stroke that changed.
pub fn refine(mut strokes: Vec<Stroke>, input: &RefineInput<'_>, log: &mut Vec<Decision>) -> Vec<Stroke> {
    for (i, s) in strokes.iter_mut().enumerate() {
        if s.points_px.len() < 2 || s.basic.is_empty() {
            continue;
        }
        let (mut start_kind, end_kind) = input.stroke_end_kinds(s);
        if start_kind == EndKind::Junction {
            let scale = input.frame_from_work.scale;
            let skip = input.half_width_at(input.work_from_image(s.points_px[0])) * scale;
            if starts_down_left(&s.points_px, skip, END_TANGENT_WORK_PX * scale) {
                start_kind = EndKind::Head;
            }
        }
        let start = refine_end(s, start_kind, false, input);
        let end = refine_end(s, end_kind, true, input);
        if start.is_some() || end.is_some() {
            log.push(
                Decision::new(
                    Stage::Refine,
                    "end_refine",
                    vec![format!("S{i}")],
                    lazy_text!("S{i}: {}; {}", describe("start", start), describe("end", end)),
                )
                .at(s.points_px[0]),
            );
        }
    }
    strokes
}

fn describe(which: &str, m: Option<EndMove>) -> String {
    match m {
        None => format!("{which} kept"),
        Some(EndMove { kind: EndKind::Junction, moved_px }) => format!(
            "{which} trimmed {:.1} px back from the junction centre to the crossing stroke's edge",
            -moved_px
        ),
        Some(EndMove { kind: EndKind::Head, moved_px }) if moved_px >= 0.0 => format!(
            "{which} extended {moved_px:.1} px through the crossing stroke: a 撇 starting at a \
             junction enters above it"
        ),
        Some(EndMove { moved_px, .. }) if moved_px >= 0.0 => format!(
            "{which} extended {moved_px:.1} px along its tangent toward the ink's tip (a free end: \
             thinning or spur pruning stops the skeleton short of it)"
        ),
        Some(EndMove { moved_px, .. }) => {
            format!("{which} trimmed {:.1} px: the ink's tip is closer than the skeleton end", -moved_px)
        }
    }
}

/// Refines one end (`last`: the stroke's last point) in place; the move, if any.
fn refine_end(s: &mut Stroke, kind: EndKind, last: bool, input: &RefineInput<'_>) -> Option<EndMove> {
    let scale = input.frame_from_work.scale;
    if scale.is_nan() || scale <= 0.0 {
        return None;
    }
    let done = match kind {
        EndKind::Keep => return None,
        EndKind::Free | EndKind::Head => {
            let end_img = if last { s.points_px[s.points_px.len() - 1] } else { s.points_px[0] };
            let t = end_tangent(&s.points_px, last, END_TANGENT_WORK_PX * scale)?;
            let half = median_half_width_work(&s.width_px, scale);
            let run = input.ink_run(input.work_from_image(end_img), t);
            let moved_px =
                (run - FREE_END_INSET_HALF_WIDTHS * half).min(MAX_EXTENSION_HALF_WIDTHS * half) * scale;
            if moved_px.abs() < MIN_MOVE_PX {
                return None;
            }
            let ok =
                if moved_px > 0.0 { extend(s, last, t, moved_px, input) } else { trim(s, last, -moved_px) };
            ok.then_some(moved_px)
        }
        EndKind::Junction => {
            let moved_px = JUNCTION_TRIM_WORK_PX * scale;
            trim(s, last, moved_px).then_some(-moved_px)
        }
    };
    done.map(|moved_px| EndMove { kind, moved_px })
}

/// Moves shorter than this are not made, image px.
const MIN_MOVE_PX: f64 = 0.05;

/// A junction end is trimmed by this much arc length, work px: about 0.6 of the reference
/// font's half width (the crossing stroke's edge). A fixed length rather than 0.6 of the local
/// half width: the reference ends stay put when the ink is drawn thicker (`--weight-px 3`: mean
/// distance 3.66 px with the fixed length, 3.78 px with 0.6 of the local half width; 2.42 and
/// 2.41 px on clean glyphs).
pub const JUNCTION_TRIM_WORK_PX: f64 = 3.5;

/// A 撇's writing direction at its start (just outside the junction): between [`HEAD_MIN_DEG`] and [`HEAD_MAX_DEG`] from
/// +x (y down: 90° is straight down, 180° left), degrees.
pub const HEAD_MIN_DEG: f64 = 100.0;
/// See [`HEAD_MIN_DEG`].
pub const HEAD_MAX_DEG: f64 = 210.0;

/// Whether the stroke leaves its start down-left or left, measured over `len` image px of arc
/// from `skip` image px in (outside the junction, where the skeleton bends toward the crossing
/// stroke).
fn starts_down_left(p: &[[f64; 2]], skip: f64, len: f64) -> bool {
    let (Some(a), Some(b)) = (point_at_arc(p, skip), point_at_arc(p, skip + len)) else { return false };
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    if dx.hypot(dy) < 1e-9 {
        return false;
    }
    // The angle from +x, y down (90° is straight down, 180° left), in [0, 360).
    let deg = dy.atan2(dx).to_degrees().rem_euclid(360.0);
    (HEAD_MIN_DEG..=HEAD_MAX_DEG).contains(&deg)
}

/// The point `s` image px of arc length from the start (the last point past the end).
fn point_at_arc(p: &[[f64; 2]], s: f64) -> Option<[f64; 2]> {
    let mut acc = 0.0;
    for w in p.windows(2) {
        let seg = dist(w[0], w[1]);
        if acc + seg >= s && seg > 0.0 {
            let f = ((s - acc) / seg).clamp(0.0, 1.0);
            return Some([w[0][0] + f * (w[1][0] - w[0][0]), w[0][1] + f * (w[1][1] - w[0][1])]);
        }
        acc += seg;
    }
    p.last().copied()
}

/// Median of the widths, as a half width in work px.
fn median_half_width_work(width_px: &[f64], scale: f64) -> f64 {
    if width_px.is_empty() {
        return 0.0;
    }
    let mut w = width_px.to_vec();
    let mid = w.len() / 2;
    // The element a full sort would put in the middle, without sorting the rest.
    let (_, median, _) = w.select_nth_unstable_by(mid, f64::total_cmp);
    *median / 2.0 / scale
}

/// Outward unit tangent at an end: from the first point at least `len` away (or the far end)
/// to the end point. None for a stroke of coincident points.
fn end_tangent(p: &[[f64; 2]], last: bool, len: f64) -> Option<[f64; 2]> {
    let n = p.len();
    let at = |k: usize| if last { p[n - 1 - k] } else { p[k] };
    let e = at(0);
    let mut far = at(n - 1);
    for k in 1..n {
        if dist(at(k), e) >= len {
            far = at(k);
            break;
        }
    }
    let (dx, dy) = (e[0] - far[0], e[1] - far[1]);
    let l = dx.hypot(dy);
    (l > 1e-9).then(|| [dx / l, dy / l])
}

/// Adds points from the end along `t` for `len` image px, about one per px, widths from the
/// distance map.
fn extend(s: &mut Stroke, last: bool, t: [f64; 2], len: f64, input: &RefineInput<'_>) -> bool {
    let e = if last { s.points_px[s.points_px.len() - 1] } else { s.points_px[0] };
    let n = len.ceil().max(1.0) as usize;
    let scale = input.frame_from_work.scale;
    let new: Vec<([f64; 2], f64)> = (1..=n)
        .map(|k| {
            let d = len * k as f64 / n as f64;
            let p = [e[0] + d * t[0], e[1] + d * t[1]];
            let w = 2.0 * input.half_width_at(input.work_from_image(p)).max(0.5) * scale;
            (p, w)
        })
        .collect();
    if last {
        for (p, w) in new {
            s.points_px.push(p);
            s.width_px.push(w);
        }
    } else {
        let (mut p, mut w): (Vec<_>, Vec<_>) = new.into_iter().rev().unzip();
        p.append(&mut s.points_px);
        w.append(&mut s.width_px);
        s.points_px = p;
        s.width_px = w;
    }
    true
}

/// Whether `polyline_length(p) < limit`, summing only until the answer is known: the partial
/// sums (the same additions in the same order) never decrease, so once one reaches `limit` the
/// whole length does too.
fn shorter_than(p: &[[f64; 2]], limit: f64) -> bool {
    let mut acc = 0.0;
    for w in p.windows(2) {
        acc += dist(w[0], w[1]);
        if acc >= limit {
            return false;
        }
    }
    acc < limit
}

/// Cuts `len` image px of arc length off an end (interpolating the new end point and width);
/// nothing when the stroke is shorter than twice that plus 2 px.
fn trim(s: &mut Stroke, last: bool, len: f64) -> bool {
    if shorter_than(&s.points_px, 2.0 * len + 2.0) || s.width_px.len() != s.points_px.len() {
        return false;
    }
    if last {
        s.points_px.reverse();
        s.width_px.reverse();
    }
    let mut acc = 0.0;
    let mut cut = None;
    for k in 0..s.points_px.len() - 1 {
        let seg = dist(s.points_px[k], s.points_px[k + 1]);
        if acc + seg >= len && seg > 0.0 {
            let f = (len - acc) / seg;
            let (a, b) = (s.points_px[k], s.points_px[k + 1]);
            let w = s.width_px[k] + f * (s.width_px[k + 1] - s.width_px[k]);
            cut = Some((k, [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])], w));
            break;
        }
        acc += seg;
    }
    let done = if let Some((k, p, w)) = cut {
        s.points_px.drain(..k);
        s.width_px.drain(..k);
        s.points_px[0] = p;
        s.width_px[0] = w;
        true
    } else {
        false
    };
    if last {
        s.points_px.reverse();
        s.width_px.reverse();
    }
    done
}

#[cfg(test)]
mod tests;
