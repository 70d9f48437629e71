//! Necks on the skeleton: where two strokes that were apart come to touch (a thicker pen, a
//! blotted scan), their ink joins through a neck narrower than the strokes on both sides, so the
//! half width along the skeleton chain that crosses the touch dips well below the half width on
//! both sides. A natural junction has the opposite profile (the half width grows into it).
//! [`cut_necks`] cuts the raw skeleton graph there, before its clean-up, so that each stroke is
//! traced on its own. Its new line ends ([`SkeletonGraph::neck_ends`]) are kept where they are
//! by the end refinement (not extended as ink tips); the graph's later steps (spur pruning, the
//! corner split's serif zone) treat them as any other line end. Coordinates: work px.

use super::decision::{Decision, Stage};
use super::graph::{NodeKind, SkeletonGraph, at, step_length};
use crate::lazy_text;

/// A local minimum of the half width along one skeleton edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neck {
    /// The edge it lies on.
    pub edge: usize,
    /// Index of its pixel in the edge's chain.
    pub at: usize,
    /// Half width at the neck, work px.
    pub radius: f64,
    /// Largest half width within the window before it (towards the edge's `a` node), work px.
    pub before: f64,
    /// Largest half width within the window after it (towards `b`), work px.
    pub after: f64,
    /// Chain length from the neck to the nearer junction at either end of the edge (infinite
    /// with none), work px.
    pub to_junction: f64,
}

impl Neck {
    /// Neck half width over the smaller of the two sides' largest half widths.
    pub fn ratio(&self) -> f64 {
        self.radius / self.before.min(self.after).max(1e-9)
    }
}

/// Half width at every pixel of edge `e`'s chain; a junction end takes its node's radius (the
/// largest of its cluster), work px.
pub fn edge_profile(g: &SkeletonGraph, dist: &[f32], e: usize) -> Vec<f64> {
    let ed = &g.edges[e];
    let w = g.work_width;
    let mut r: Vec<f64> = ed.pixels.iter().map(|&p| at(dist, w, p)).collect();
    let n = r.len();
    if n > 0 && g.nodes[ed.a].kind == NodeKind::Junction {
        r[0] = r[0].max(g.nodes[ed.a].radius);
    }
    if n > 0 && g.nodes[ed.b].kind == NodeKind::Junction {
        r[n - 1] = r[n - 1].max(g.nodes[ed.b].radius);
    }
    r
}

/// Every local minimum of the half width on edge `e` whose ratio to both sides' largest half
/// width within `window` chain pixels is under `max_ratio` (the lowest pixel of each run of
/// such pixels: the one of lowest ratio).
pub fn edge_necks(g: &SkeletonGraph, dist: &[f32], e: usize, window: usize, max_ratio: f64) -> Vec<Neck> {
    // No pixel can be a neck unless one inside the chain is under `max_ratio` of the chain's
    // widest (most chains: a look at each pixel, no profile built).
    let Some(widest) = may_have_neck(g, dist, e, max_ratio) else { return Vec::new() };
    let r = edge_profile(g, dist, e);
    let n = r.len();
    let mut out: Vec<Neck> = Vec::new();
    let mut run: Option<Neck> = None;
    let steps = step_lengths(&g.edges[e].pixels);
    let total: f64 = steps.iter().sum();
    let (ja, jb) =
        (g.nodes[g.edges[e].a].kind == NodeKind::Junction, g.nodes[g.edges[e].b].kind == NodeKind::Junction);
    let mut from_a = 0.0;
    for k in 0..n {
        if k > 0 {
            from_a += steps[k - 1];
        }
        let candidate = if k == 0 || k + 1 == n || r[k] >= max_ratio * widest {
            None
        } else {
            let before = r[k.saturating_sub(window)..k].iter().copied().fold(0.0, f64::max);
            let after = r[k + 1..(k + 1 + window).min(n)].iter().copied().fold(0.0, f64::max);
            let to_junction = match (ja, jb) {
                (true, true) => from_a.min(total - from_a),
                (true, false) => from_a,
                (false, true) => total - from_a,
                (false, false) => f64::INFINITY,
            };
            let neck = Neck { edge: e, at: k, radius: r[k], before, after, to_junction };
            (neck.ratio() < max_ratio).then_some(neck)
        };
        match (candidate, run) {
            (Some(c), Some(b)) => {
                if c.ratio() < b.ratio() {
                    run = Some(c);
                }
            }
            (Some(c), None) => run = Some(c),
            (None, Some(b)) => {
                out.push(b);
                run = None;
            }
            (None, None) => {}
        }
    }
    out.extend(run);
    out
}

/// The largest half width on edge `e` (junction ends at their node's radius, as
/// [`edge_profile`]) when some pixel inside the chain is under `max_ratio` of it, else None,
/// work px.
fn may_have_neck(g: &SkeletonGraph, dist: &[f32], e: usize, max_ratio: f64) -> Option<f64> {
    let ed = &g.edges[e];
    let n = ed.pixels.len();
    if n < 3 {
        return None;
    }
    let w = g.work_width;
    let end = |node: usize, p: [i32; 2]| {
        let v = at(dist, w, p);
        if g.nodes[node].kind == NodeKind::Junction { v.max(g.nodes[node].radius) } else { v }
    };
    let (mut widest, mut narrowest) =
        (end(ed.a, ed.pixels[0]).max(end(ed.b, ed.pixels[n - 1])), f64::INFINITY);
    for &p in &ed.pixels[1..n - 1] {
        let v = at(dist, w, p);
        widest = widest.max(v);
        narrowest = narrowest.min(v);
    }
    (narrowest < max_ratio * widest).then_some(widest)
}

/// Length of each step of an 8-connected chain ([`step_length`]), px.
fn step_lengths(p: &[[i32; 2]]) -> Vec<f64> {
    p.windows(2).map(|w| step_length(w[0], w[1])).collect()
}

/// Every neck of the graph's live edges (see [`edge_necks`]).
pub fn necks(g: &SkeletonGraph, dist: &[f32], window: usize, max_ratio: f64) -> Vec<Neck> {
    (0..g.edges.len())
        .filter(|&e| g.edges[e].alive)
        .flat_map(|e| edge_necks(g, dist, e, window, max_ratio))
        .collect()
}

/// A neck is cut when its half width is under this fraction of the smaller of the largest half
/// widths on its two sides (within [`NECK_WINDOW_RADII`]). Chosen from the distributions on
/// the raw skeletons of the 801 (`--weight-px` 0, 1, 2), before the rule was run: of the minima
/// with both sides at least [`NECK_MIN_SIDE_RADII`] median radii wide, the clean glyphs have 16
/// under 0.3 (6 under 0.25, 10 from 0.25 to 0.3), the +1 px glyphs 62 at the sites where two
/// strokes' ink gap closed and the +2 px glyphs 169. A second dump (the same side condition and
/// [`NECK_MIN_TO_JUNCTION_PX`]), labelled afterwards by the reference strokes' masks (a minimum
/// within w + 2.5 px of two strokes lies between them, else inside one), counts more clean
/// minima than the first (22 under 0.3; the two dumps' populations differ and were not
/// reconciled): under 0.3, 21 / 87 / 176 between and 1 / 2 / 13 inside at 0 / +1 / +2 px; from
/// 0.3 to 0.35 already 16 / 18 / 41 between against 5 / 2 / 14 inside, and about as many of each
/// from 0.4 on (a Kai stroke thins in its middle).
pub const NECK_MAX_RATIO: f64 = 0.3;

/// Both sides of a neck must reach at least this many median half widths: a dip between two
/// thin parts is a tapering tail or a thinning artefact, not two strokes' bodies.
pub const NECK_MIN_SIDE_RADII: f64 = 0.7;

/// The window on each side of a neck, in median half widths, counted in chain pixels (up to √2
/// longer in work px along a diagonal): about one and a half stroke widths, past the touching
/// stroke's edge to its centre line.
pub const NECK_WINDOW_RADII: f64 = 3.0;

/// A neck closer than this to a junction along its chain (work px, not scaled with the work size
/// or the pen: a pixel step or two of the junction itself) is the junction's own step, not ink
/// between two strokes.
pub const NECK_MIN_TO_JUNCTION_PX: f64 = 1.5;

/// Which side of neck `n` is the stub on the touched stroke: `Some(true)` for the `a` side,
/// `Some(false)` for `b`, when a junction lies within `window` chain pixels on that side (the
/// nearer one if both do); None when neither does (two strokes touching end to end), or when `n`
/// does not lie inside one of `g`'s edges.
pub fn stub_side(g: &SkeletonGraph, n: &Neck, window: usize) -> Option<bool> {
    let ed = g.edges.get(n.edge)?;
    let to_a = n.at;
    let to_b = ed.pixels.len().checked_sub(1 + n.at)?;
    let ja = g.nodes[ed.a].kind == NodeKind::Junction && to_a <= window;
    let jb = g.nodes[ed.b].kind == NodeKind::Junction && to_b <= window;
    match (ja, jb) {
        (true, true) => Some(to_a <= to_b),
        (true, false) => Some(true),
        (false, true) => Some(false),
        (false, false) => None,
    }
}

/// Whether `n` is a neck two touching strokes make (see [`NECK_MAX_RATIO`]).
pub fn is_touch_neck(n: &Neck, median_radius: f64) -> bool {
    n.ratio() < NECK_MAX_RATIO
        && n.before.min(n.after) >= NECK_MIN_SIDE_RADII * median_radius
        && n.to_junction > NECK_MIN_TO_JUNCTION_PX
}

/// Cuts the skeleton at every neck of two touching strokes ([`is_touch_neck`]) into two line
/// ends, so that neither stroke is traced into the other. The stub on the touched stroke (the
/// side with a junction within the window of chain pixels, the nearer if both have one) is
/// removed with its new end; with no junction near (two strokes touching end to end) both new
/// ends stay. Logs a `neck_cut` decision for each cut; returns how many were made.
pub fn cut_necks(g: &mut SkeletonGraph, dist: &[f32], log: &mut Vec<Decision>) -> usize {
    let window = (NECK_WINDOW_RADII * g.median_radius).ceil() as usize;
    let mut cuts: Vec<Neck> = necks(g, dist, window, NECK_MAX_RATIO)
        .into_iter()
        .filter(|n| is_touch_neck(n, g.median_radius))
        .collect();
    // Per edge from its far end back: a cut keeps the chain's pixels before it in place, so
    // each later (nearer) neck's index still names its pixel.
    cuts.sort_by(|x, y| (x.edge, y.at).cmp(&(y.edge, x.at)));
    let mut done = 0;
    for n in cuts {
        let (old_a, old_b) = (g.edges[n.edge].a, g.edges[n.edge].b);
        let stub_on_a = stub_side(g, &n, window);
        let Some(new_edge) = g.cut_edge(n.edge, n.at, dist) else { continue };
        done += 1;
        let (a, b) = (g.edges[n.edge].b, g.edges[new_edge].a);
        // The touched stroke's side of the neck, up to its centre line, is no stroke's own.
        let (end, stub_to) = match stub_on_a {
            Some(true) => {
                g.remove_edge(n.edge);
                g.nodes[a].alive = false;
                (b, Some(old_a))
            }
            Some(false) => {
                g.remove_edge(new_edge);
                g.nodes[b].alive = false;
                (a, Some(old_b))
            }
            None => (a, None),
        };
        let (r, before, after, q) = (n.radius, n.before, n.after, n.ratio());
        let narrows = move || {
            format!(
                "the ink narrows to {r:.1} px half width between {before:.1} and {after:.1} px on either side ({q:.2} of the narrower side, under {NECK_MAX_RATIO}): two strokes touch there"
            )
        };
        let decision = match stub_to {
            Some(j) => {
                g.neck_ends.push(end);
                Decision::new(
                    Stage::Skeleton,
                    "neck_cut",
                    vec![format!("N{end}"), format!("N{j}")],
                    lazy_text!(
                        "{}; the skeleton is cut there: N{end} is a line end, and the stub from the cut to junction N{j} on the touched stroke is dropped",
                        narrows()
                    ),
                )
            }
            None => {
                g.neck_ends.extend([a, b]);
                Decision::new(
                    Stage::Skeleton,
                    "neck_cut",
                    vec![format!("N{a}"), format!("N{b}")],
                    lazy_text!("{}; the skeleton is cut into two line ends N{a} and N{b}", narrows()),
                )
            }
        };
        log.push(decision.distance(r));
    }
    done
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::strokes::graph::width_tests::{Piece, graph_of};

    /// (alive junctions, alive line ends).
    fn shape(g: &SkeletonGraph) -> (usize, usize) {
        let alive = |k: NodeKind| g.nodes.iter().filter(|n| n.alive && n.kind == k).count();
        (alive(NodeKind::Junction), alive(NodeKind::End))
    }

    /// A 横 and, above it, a 竖 whose tapered foot stops `gap` px short of it.
    fn shu_over_heng(gap: f64) -> Vec<Piece> {
        let foot = 150.0 - 5.0 - 2.0 - gap;
        vec![
            ([40.0, 150.0], [128.0, 150.0], 3.0, 5.0),
            ([128.0, 150.0], [216.0, 150.0], 5.0, 3.0),
            ([128.0, 50.0], [128.0, foot - 8.0], 4.0, 6.0),
            ([128.0, foot - 8.0], [128.0, foot], 6.0, 2.0),
        ]
    }

    #[test]
    fn an_edge_is_cut_only_inside_it_and_keeps_two_pixels_each_side() {
        let (mut g, _) = graph_of(&shu_over_heng(4.0), 0.0);
        let dist = vec![4.0f32; g.work_width * 256];
        let e = (0..g.edges.len()).find(|&e| g.edges[e].alive).expect("an edge");
        let len = g.edges[e].pixels.len();
        for k in [0, 1, len - 2, len - 1, len, len + 5] {
            assert_eq!(g.cut_edge(e, k, &dist), None, "k = {k} of {len}");
        }
        assert_eq!(g.cut_edge(g.edges.len() + 3, 4, &dist), None);
        let new = g.cut_edge(e, 2, &dist).expect("cut");
        assert_eq!((g.edges[e].pixels.len(), g.edges[new].pixels.len()), (2, len - 3));
        for ed in g.edges.iter().filter(|ed| ed.alive) {
            assert!(ed.pixels.len() >= 2);
            assert!(g.nodes[ed.a].alive && g.nodes[ed.b].alive);
        }
        let stale = Neck { edge: e, at: 99, radius: 1.0, before: 5.0, after: 5.0, to_junction: 9.0 };
        assert_eq!(stub_side(&g, &stale, 8), None);
    }

    #[test]
    fn strokes_that_touch_through_a_neck_are_cut_apart() {
        // Apart as drawn: two strokes, four line ends, no junction.
        let (g, log) = graph_of(&shu_over_heng(4.0), 0.0);
        assert_eq!(shape(&g), (0, 4));
        assert!(!log.iter().any(|d| d.rule == "neck_cut"));
        // 2 px thicker, the 竖's foot touches the 横 through a neck: cut, the stub on the 横
        // dropped, so the 横 runs straight through and the 竖 ends above it.
        let (g, log) = graph_of(&shu_over_heng(4.0), 2.0);
        let cut = log.iter().find(|d| d.rule == "neck_cut").expect("a neck cut");
        assert!(cut.text.contains("two strokes touch there"), "{}", cut.text);
        assert_eq!(shape(&g), (0, 4), "{:?}", log.iter().map(|d| &d.text).collect::<Vec<_>>());
        assert_eq!(g.neck_ends.len(), 1);
    }

    #[test]
    fn a_stroke_ending_on_another_keeps_its_junction() {
        // The 竖 runs into the 横 (its foot on the 横's centre line): the half width grows into
        // the junction, no neck, at every width.
        for extra in [0.0, 1.0, 2.0, 3.0] {
            let (g, log) = graph_of(&shu_over_heng(-9.0), extra);
            assert!(!log.iter().any(|d| d.rule == "neck_cut"), "+{extra} px");
            assert_eq!(shape(&g).0, 1, "+{extra} px: {:?}", log.iter().map(|d| &d.text).collect::<Vec<_>>());
        }
    }

    #[test]
    fn a_neck_is_a_minimum_below_both_sides() {
        // A profile 6 6 6 1.5 6 6 6 on a chain between two line ends: one neck at index 3.
        let mut g = SkeletonGraph { work_width: 16, ..Default::default() };
        let mut dist = vec![0.0f32; 16 * 16];
        let pixels: Vec<[i32; 2]> = (2..9).map(|x| [x, 5]).collect();
        for (k, p) in pixels.iter().enumerate() {
            dist[p[1] as usize * 16 + p[0] as usize] = if k == 3 { 1.5 } else { 6.0 };
        }
        for p in [pixels[0], pixels[6]] {
            g.nodes.push(super::super::graph::Node {
                kind: NodeKind::End,
                pixels: vec![p],
                centre: [p[0] as f64, p[1] as f64],
                radius: 6.0,
                edges: vec![0],
                alive: true,
            });
        }
        g.edges.push(super::super::graph::Edge { a: 0, b: 1, pixels, alive: true });
        let found = edge_necks(&g, &dist, 0, 3, 0.85);
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].at, 3);
        assert!((found[0].ratio() - 0.25).abs() < 1e-9);
        assert!(found[0].to_junction.is_infinite());
    }
}
