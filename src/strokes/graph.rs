//! The skeleton as a graph: nodes are end points, junction clusters and corners; edges are the
//! pixel chains between them. Clean-up fixes what thinning gets wrong (strokes-benchmark §3):
//! spurs are pruned (and their junctions dissolved, re-merging the two remaining branches),
//! junctions closer than about a stroke width are merged (an X-crossing that thinning split into
//! two T-junctions becomes one), small rings from holes are cut, and edges are split at sharp
//! corners so every edge is a nearly straight or smoothly curved piece. Before that, the raw
//! skeleton is cut where two strokes touch through a neck ([`super::neck::cut_necks`]).
//! Coordinates: work px.
//!
//! The spur, junction and ring limits are measured on the *core* width: the half widths less
//! the glyph's [`SkeletonGraph::excess_radius`], how much blunter its stroke ends are than a brush
//! tip. A glyph written with a thicker pen (or thickened by the scan) has every half width larger
//! by about that much while its stroke lengths and junction spacing stay the same; with limits
//! proportional to the full width, the tops of 革's 廿 were pruned as spurs and the 撇 and 捺 of
//! 永 merged into one junction at +3 px.

use crate::glyph::Bitmap;
use crate::glyph::thin::NEIGHBOURS;
use crate::lazy_text;
use crate::profile::ExtractionConfig;

use super::decision::{Decision, Stage};

/// No corner is split closer than this many median stroke radii (about 1.5 stroke widths) to a
/// free line end: a sharp turn there is the brush's entry or exit shape (the thinning keeps
/// stroke ends), and a hook that short stays part of its stroke.
const SERIF_RADII: f64 = 3.0;

/// Turn (degrees) over about half a stroke width above which an edge is split at a corner.
pub const CORNER_TURN_DEG: f64 = 50.0;

/// Turn (degrees) over twice that span above which an edge with no sharper corner is split at a
/// rounded one: where two strokes start at a corner (尸's and 阝's top left, 斤's 撇 into its
/// 竖撇) the skeleton rounds it off and turns too slowly over the short span to pass
/// [`CORNER_TURN_DEG`]. Measured on the 801 at 50 / 55 / 60 / 65 / 70°: count_exact 0.824 /
/// 0.835 / 0.834 / 0.828 / 0.824, held-out 0.838 / 0.838 / 0.838 / 0.819 / 0.812.
pub const ROUNDED_CORNER_TURN_DEG: f64 = 60.0;

/// Half width of a brush tip as a fraction of the work size (2.5 px at 256 px): the median half
/// width at the free ends of the skeleton above it is the glyph's
/// [`SkeletonGraph::excess_radius`]. Tapered brush strokes end at about this half width (the
/// median over the 801 reference glyphs at 256 px is 3.5 px, their 10th percentile 2.5 px);
/// strokes thickened by d px end about d px wider.
pub const TIP_RADIUS_FRAC: f64 = 2.5 / 256.0;

/// Smallest shortfall of the line ends' half width below the usual pen's, work px, for
/// [`SkeletonGraph::corner_heel_limit`]: only a thinner pen's skeleton reaches into a corner's heel.
pub const CORNER_HEEL_MIN_DEFICIT_PX: f64 = 0.5;
/// Turn between the two other branches at a corner-heel spur's junction, degrees.
pub const CORNER_HEEL_TURN_DEG: std::ops::RangeInclusive<f64> = 110.0..=150.0;
/// Largest angle between a corner-heel spur and its corner's outward bisector, degrees.
pub const CORNER_HEEL_BISECTOR_DEG: f64 = 15.0;
/// Largest angle of a corner-heel junction's arms from the axis they run along, degrees.
pub const CORNER_HEEL_ARM_DEG: f64 = 25.0;
/// Smallest half width of a corner-heel spur a quarter of its length from the junction, median
/// radii: a corner's heel starts inside the corner's blob, a thin stroke leaving it does not.
pub const CORNER_HEEL_MIN_ROOT_RADII: f64 = 1.0;
/// A corner-heel spur's limit over the usual spur limit.
pub const CORNER_HEEL_SPUR_RATIO: f64 = 1.5;

/// Fewest free ends of the raw skeleton for [`SkeletonGraph::excess_radius`]: a frame (口) has
/// only its corners' spurs as ends, whose radii say nothing about the pen.
pub const EXCESS_MIN_ENDS: usize = 5;

/// Usual half width at the free ends of the raw skeleton as a fraction of the work size
/// (3.5 px at 256 px: the median over the 801 reference glyphs; 1.5 px with strokes 2 px
/// thinner). A glyph whose ends are narrower was written (or scanned) with a thinner pen: its
/// [`SkeletonGraph::pen_radius`] adds the difference back.
pub const END_RADIUS_FRAC: f64 = 3.5 / 256.0;

/// Smallest angle, degrees, between a spur and the free branch on the far side of its junction
/// for [`SkeletonGraph::dot_across_tip`] to read the two as one dash (a 点) through the
/// junction. Over the unseen set's tuning split, the pruned spurs with a free partner at 140°
/// or more meet it at a median 161° where a 点 goes missing.
pub const DASH_MIN_ANGLE_DEG: f64 = 140.0;

/// [`DASH_MIN_ANGLE_DEG`] on ink still thicker than the usual pen after the pen rules
/// ([`SkeletonGraph::thick_excess`] over 0), degrees: the wider ink rounds the 点's crossing of
/// the 提's tip and bends its two halves apart (綵 綿 蓴 惠 on the unseen set 1 px thicker:
/// 151–154° as drawn, 133–138° at +1 px). Over the unseen +1 px tuning split, 135° / 130° /
/// 125° counted 6 / 8 / 8 more characters right and lost 0 / 1 / 2 (on a build that also read
/// the dash in the usual pen's radii, dropped); the smallest change was kept: alone, 5647 →
/// 5651 of 7019 there.
pub const DASH_MIN_ANGLE_THICK_DEG: f64 = 135.0;

/// [`DASH_MIN_ANGLE_DEG`] on ink the pen rules eroded by at least [`DASH_ERODED_MIN_PX`]
/// before thinning (a thick pen, no longer thick after the erosion), degrees: the erosion
/// rounds the 点's crossing of the 提's tip as the thicker ink did (糸's third stroke in 紀 on
/// the unseen set 2 px thicker: 126°). Over the unseen +2 px tuning split, 125° / 120° counted
/// 4 more characters right (倒 紀 組 縛) and lost 1 (綵); 110° and 100° lost one more (搗).
pub const DASH_MIN_ANGLE_ERODED_DEG: f64 = 120.0;

/// Least erosion by the pen rules before thinning, work px
/// ([`crate::glyph::pen::PenWidth::eroded_px`]), for [`DASH_MIN_ANGLE_ERODED_DEG`]: the thick
/// pen's erosion ([`crate::glyph::pen::erosion_px`]), 2 px for strokes 2 px thicker.
pub const DASH_ERODED_MIN_PX: f64 = 2.0;

/// Shortest and longest dash (the spur's length plus its free partner's), median stroke radii,
/// that [`SkeletonGraph::dot_across_tip`] keeps: over the unseen set's tuning split, 60 of the
/// 89 such spurs in characters missing a 点 make dashes of 3–7 radii, while those in characters
/// counted right spread from 1 to 70 radii (median 10). Dashes under [`SHORT_DASH_RADII`] must
/// also run [`SHORT_DASH_MIN_ANGLE_DEG`] straight.
pub const DASH_RADII: std::ops::Range<f64> = 2.0..7.0;

/// Dashes shorter than this, median stroke radii, are kept by [`SkeletonGraph::dot_across_tip`]
/// only when they run at least [`SHORT_DASH_MIN_ANGLE_DEG`] straight through the junction: 纟's
/// lower 点s in 糾 純 紗 are dashes of 2.4–2.9 radii at 159–176°, while the one short dash
/// counted wrong when kept (椪, a stroke end past a crossing) bends to 141°. Over the unseen
/// tuning split, 5 dashes fall in 2–3 radii; with this rule unseen 7291 → 7294 of 8773 (held-out
/// fifth unchanged: none there), no row lost. Not on thick ink
/// ([`SkeletonGraph::thick_excess`] over 0), where only [`DASH_MIN_ANGLE_THICK_DEG`] applies: the
/// ink's wider median radius reads every dash shorter in radii, and the wider crossing bends
/// the halves apart (1 px thicker, 紐's 糸 点 is a dash of 2.6 radii at 141°, 3.1 at 150° as
/// drawn). Over the unseen +1 px tuning split 5797 → 5804 of 7019 (絕 絡 綵 繡 轍 辮 魆, none lost).
pub const SHORT_DASH_RADII: f64 = 3.0;

/// Least angle, degrees, between the two halves of a dash shorter than [`SHORT_DASH_RADII`]
/// for [`SkeletonGraph::dot_across_tip`] to keep it (the longer dashes need only
/// [`DASH_MIN_ANGLE_DEG`] or [`DASH_MIN_ANGLE_THICK_DEG`]).
pub const SHORT_DASH_MIN_ANGLE_DEG: f64 = 150.0;

/// Largest half width at the junction, median stroke radii, for
/// [`SkeletonGraph::dot_across_tip`]: a 点 laid across a 提's thin tip keeps the junction about
/// one stroke wide (0.9–1.3 radii for 64 of the 89 spurs in characters missing a 点), while a
/// stroke end overshooting a heavier stroke or two strokes ending together make a wider blob
/// (median 1.6 radii in characters counted right).
pub const DASH_MAX_JUNCTION_RADII: f64 = 1.35;

/// What a node is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeKind {
    /// A line end (one edge).
    End,
    /// Three or more edges meet.
    Junction,
    /// Two edges meet at a sharp turn (split point), or the start of a closed ring.
    Corner,
    /// A lone skeleton pixel (a tiny dot).
    Isolated,
}

/// A graph node.
#[derive(Debug, Clone)]
pub struct Node {
    /// Its kind.
    pub kind: NodeKind,
    /// Skeleton pixels that belong to it, work px.
    pub pixels: Vec<[i32; 2]>,
    /// Centre, work px.
    pub centre: [f64; 2],
    /// Half stroke width at the node (largest distance-transform value of its pixels), work px.
    pub radius: f64,
    /// Incident edge ids.
    pub edges: Vec<usize>,
    /// False once merged away or removed.
    pub alive: bool,
}

/// A graph edge: the pixel chain from node `a` to node `b`.
#[derive(Debug, Clone)]
pub struct Edge {
    /// Start node.
    pub a: usize,
    /// End node.
    pub b: usize,
    /// Pixels from the `a` side to the `b` side, work px, 8-connected.
    pub pixels: Vec<[i32; 2]>,
    /// False once removed or merged into another edge.
    pub alive: bool,
}

/// The cleaned skeleton graph.
#[derive(Debug, Clone, Default)]
pub struct SkeletonGraph {
    /// Nodes (some dead).
    pub nodes: Vec<Node>,
    /// Edges (some dead).
    pub edges: Vec<Edge>,
    /// Median half width over the skeleton, work px.
    pub median_radius: f64,
    /// Row length of the work image, px.
    pub work_width: usize,
    /// Junction centres where a spur was pruned (a stroke end overshooting another), work px.
    pub spur_sites: Vec<[f64; 2]>,
    /// How much wider than a brush tip the stroke ends are: the median half width at the free
    /// ends of the raw skeleton less [`TIP_RADIUS_FRAC`] of the work size, negative for ends
    /// narrower than that (a thinner pen; 0 with fewer than [`EXCESS_MIN_ENDS`] ends), work px.
    /// The spur, junction-merge and ring limits subtract it from every half width.
    pub excess_radius: f64,
    /// The median half width at the usual pen: [`Self::median_radius`] plus how much narrower
    /// than usual (below [`END_RADIUS_FRAC`] of the work size) the free ends of the raw skeleton
    /// are; equal to `median_radius` for the usual or a thicker pen, work px. The corner split's
    /// spans are measured on it: a thinner pen moves no corner and no brush entry.
    pub pen_radius: f64,
    /// Line ends made by cutting the skeleton at a neck where two strokes touch
    /// ([`super::neck::cut_necks`]): the stroke ends there against the other, not at an ink tip.
    pub neck_ends: Vec<usize>,
    /// Whether the glyph's ink is wider than the usual pen for its skeleton by at least
    /// [`super::trace::TAPER_MIN_EXCESS_FRAC`] of the work size (set by
    /// [`super::build_graph`]; false by default): only then is a branch that narrows into a
    /// junction taken for a stroke's end touching another (`taper_touch`).
    pub thick_ink: bool,
    /// How much wider than the usual pen for its skeleton the ink the graph was built from is
    /// on each side, when that is at least [`super::trace::TAPER_MIN_EXCESS_FRAC`] of the work
    /// size (thick ink): [`crate::glyph::pen::PenWidth::excess_px`] plus what the pen rules
    /// grew it by (less what they eroded); 0 for the usual or a thinner pen (and by default),
    /// work px. [`Self::dot_across_tip`] asks a smaller angle of a 点 on such ink.
    pub thick_excess: f64,
    /// How far the pen rules eroded the ink before the final thinning, work px
    /// ([`crate::glyph::pen::PenWidth::eroded_px`]; 0: not eroded, and by default).
    /// [`Self::dot_across_tip`] asks a smaller angle of a 点 on ink eroded at least
    /// [`DASH_ERODED_MIN_PX`].
    pub eroded_px: f64,
    /// How much narrower than the usual pen each side of the ink still is, work px (set by
    /// [`super::build_graph`]; 0 by default): the line ends' deficit ([`Self::pen_radius`] less
    /// [`Self::median_radius`]) or, on ink the thin-pen rule dilated, what its mean half width
    /// still lacks of the usual pen's for its skeleton after the dilation
    /// ([`crate::glyph::pen::PenWidth::excess_px`]), whichever is larger. The connection reads a
    /// piece's end widths that much wider on each side (`thin_pen_widths`, connect.rs).
    pub width_deficit: f64,
    /// Junctions where [`Self::dot_across_tip`] kept a 点 across a 提's tip, each with whether
    /// its far half's dead-end blob was shrunk ([`Self::collapse_dead_end`]): the spur pruning
    /// reads them again on every pass, and logs each keeping once.
    pub(super) dots_kept: Vec<DotKept>,
}

/// A junction where a 点 across a 提's tip was kept ([`SkeletonGraph::dot_across_tip`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct DotKept {
    /// The junction (node index).
    junction: usize,
    /// Whether the 点's far half ended in a dead-end blob that was shrunk to a free end.
    blob_shrunk: bool,
}

/// The half width `d` holds at pixel `p` of a `w` px wide work image, work px.
pub(super) fn at(d: &[f32], w: usize, p: [i32; 2]) -> f64 {
    d[p[1] as usize * w + p[0] as usize] as f64
}

/// Length of one step of an 8-connected chain, from `a` to its neighbour `b`: √2 diagonally,
/// else 1, px.
pub fn step_length(a: [i32; 2], b: [i32; 2]) -> f64 {
    if a[0] != b[0] && a[1] != b[1] { std::f64::consts::SQRT_2 } else { 1.0 }
}

/// Pixel chain length (sum of steps), px.
pub fn chain_length(p: &[[i32; 2]]) -> f64 {
    p.windows(2).map(|w| step_length(w[0], w[1])).sum()
}

/// 8-connected steps from `a` to `b` (excluding `a`, including `b`).
pub fn line_steps(a: [i32; 2], b: [i32; 2]) -> Vec<[i32; 2]> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let n = dx.abs().max(dy.abs());
    (1..=n)
        .map(|k| {
            [
                a[0] + (dx as f64 * k as f64 / n as f64).round() as i32,
                a[1] + (dy as f64 * k as f64 / n as f64).round() as i32,
            ]
        })
        .collect()
}

/// `RawScratch::state` of a skeleton pixel that is in no node and not yet walked.
const FREE: u32 = u32::MAX;
/// `RawScratch::state` of a chain pixel already walked (node ids are below this).
const VISITED: u32 = u32::MAX - 1;

/// Per-pixel tables of [`SkeletonGraph::raw`], kept per thread and reused from glyph to glyph
/// (they are only read at skeleton pixels, which each build writes first).
#[derive(Default)]
struct RawScratch {
    /// 8-neighbour code of each skeleton pixel (bit k: `NEIGHBOURS[k]` is a skeleton pixel).
    code: Vec<u8>,
    /// Node id, [`FREE`] or [`VISITED`] of each skeleton pixel.
    state: Vec<u32>,
    /// `[x, y]` of each skeleton pixel, in the order of the indices given.
    xy: Vec<[i32; 2]>,
}

thread_local! {
    static RAW_SCRATCH: std::cell::RefCell<RawScratch> = std::cell::RefCell::new(RawScratch::default());
}

/// One of the two other branches at a junction where [`SkeletonGraph::dot_across_tip`] reads a
/// spur: its direction out of the junction (work px), whether it ends free, its length (work
/// px), and, when it ends in a dead-end blob, its edge, far node and the junction, for
/// [`SkeletonGraph::collapse_dead_end`].
#[derive(Clone, Copy)]
struct DashHalf {
    dir: [f64; 2],
    free: bool,
    len: f64,
    blob: Option<(usize, usize, usize)>,
}

impl SkeletonGraph {
    /// Builds and cleans the graph of `skel`, using `dist` (half widths) for the scale of every
    /// clean-up rule; records each clean-up in `log`. Leaves [`Self::thick_ink`] false (the
    /// usual pen): [`super::build_graph`] builds a prepared glyph's graph with it measured.
    pub fn build(skel: &Bitmap, dist: &[f32], cfg: &ExtractionConfig, log: &mut Vec<Decision>) -> Self {
        Self::build_with_pen(skel, &skel.ink_indices(), dist, [0.0, 0.0], cfg, log)
    }

    /// [`Self::build`] given the skeleton's pixel indices in raster order (`on`, as
    /// [`Bitmap::ink_indices`] gives them; e.g. [`crate::glyph::Glyph::skeleton_ink`]): the
    /// scans visit only these; for ink `thick_excess` px wider on each side than the usual pen
    /// for its skeleton ([`Self::thick_excess`]; 0: the usual or a thinner pen) and eroded by
    /// the pen rules by `eroded_px` px ([`Self::eroded_px`]): `[thick_excess, eroded_px]`.
    pub fn build_with_pen(
        skel: &Bitmap,
        on: &[usize],
        dist: &[f32],
        pen: [f64; 2],
        cfg: &ExtractionConfig,
        log: &mut Vec<Decision>,
    ) -> Self {
        Self::build_with_pen_median(skel, on, dist, pen, None, cfg, log)
    }

    /// [`Self::build_with_pen`] given, when known, the median of `dist` (as f64) over `on`
    /// (`median`: e.g. [`crate::glyph::Glyph::skeleton_median_radius_px`], the pen rules'
    /// selection on the same pixels); None: selected here.
    pub fn build_with_pen_median(
        skel: &Bitmap,
        on: &[usize],
        dist: &[f32],
        [thick_excess, eroded_px]: [f64; 2],
        median: Option<f64>,
        cfg: &ExtractionConfig,
        log: &mut Vec<Decision>,
    ) -> Self {
        let mut g = Self::raw(skel, dist, on);
        g.work_width = skel.width;
        g.thick_excess = thick_excess.max(0.0);
        g.eroded_px = eroded_px.max(0.0);
        let median = median.or_else(|| median_radius_of(on, dist));
        g.median_radius = median.unwrap_or(1.0).max(1.0);
        let end_r = g.end_radius();
        g.excess_radius = g.end_excess(end_r, cfg, log);
        let usual = END_RADIUS_FRAC * cfg.work_size_px as f64;
        g.pen_radius = g.median_radius + end_r.map_or(0.0, |r| (usual - r).max(0.0));
        super::neck::cut_necks(&mut g, dist, log);
        for _ in 0..4 {
            let a = g.prune_spurs(dist, skel.width, cfg, log);
            let b = g.merge_junctions(cfg, log);
            let c = g.cut_rings(log);
            if !(a || b || c) {
                break;
            }
        }
        g.split_corners(log);
        g
    }

    /// The graph straight from the skeleton pixels (`on`: their indices in raster order).
    /// Per-pixel tables live in a per-thread [`RawScratch`]; only skeleton pixels are read or
    /// written, so nothing is cleared between glyphs.
    fn raw(skel: &Bitmap, dist: &[f32], on: &[usize]) -> Self {
        RAW_SCRATCH.with(|cell| match cell.try_borrow_mut() {
            Ok(mut scratch) => Self::raw_in(skel, dist, on, &mut scratch),
            Err(_) => Self::raw_in(skel, dist, on, &mut RawScratch::default()),
        })
    }

    fn raw_in(skel: &Bitmap, dist: &[f32], on: &[usize], scratch: &mut RawScratch) -> Self {
        let (w, h) = (skel.width, skel.height);
        let idx = |p: [i32; 2]| p[1] as usize * w + p[0] as usize;
        // [x, y] of every skeleton pixel, in raster order, found once without a division.
        let xy = &mut scratch.xy;
        xy.clear();
        let mut y = 0usize;
        xy.extend(on.iter().map(|&i| {
            while i >= (y + 1) * w {
                y += 1;
            }
            [(i - y * w) as i32, y as i32]
        }));
        let xy = &*xy;
        // (index, [x, y]) of every skeleton pixel, in raster order.
        let pixels_of = || on.iter().copied().zip(xy.iter().copied());
        if scratch.code.len() < w * h {
            scratch.code.resize(w * h, 0);
            scratch.state.resize(w * h, FREE);
        }
        // `code`: which of the eight neighbours (bit k = NEIGHBOURS[k]) are skeleton pixels.
        let code = &mut scratch.code[..w * h];
        // `state`: node id, or FREE / VISITED (a chain pixel already walked).
        let state = &mut scratch.state[..w * h];
        let data = &skel.data;
        for (i, p) in pixels_of() {
            let mut c = 0u8;
            if p[0] >= 1 && p[1] >= 1 && (p[0] as usize) + 1 < w && (p[1] as usize) + 1 < h {
                // Inside the frame: the 3 × 3 neighbourhood as three row slices.
                let row = |r: usize| {
                    let s = &data[r - 1..r + 2];
                    [(s[0] != 0) as u8, (s[1] != 0) as u8, (s[2] != 0) as u8]
                };
                let (up, mid, down) = (row(i - w), row(i), row(i + w));
                // NEIGHBOURS order: N, NE, E, SE, S, SW, W, NW.
                c = up[1]
                    | up[2] << 1
                    | mid[2] << 2
                    | down[2] << 3
                    | down[1] << 4
                    | down[0] << 5
                    | mid[0] << 6
                    | up[0] << 7;
            } else {
                for (k, &(dx, dy)) in NEIGHBOURS.iter().enumerate() {
                    c |= (skel.get(p[0] + dx, p[1] + dy) as u8) << k;
                }
            }
            code[i] = c;
            state[i] = FREE;
        }
        let code = &*code;
        // Skeleton neighbours of skeleton pixel `p`, in NEIGHBOURS order (the set bits of its code).
        let neigh = |p: [i32; 2]| {
            let mut c = code[idx(p)];
            std::iter::from_fn(move || {
                if c == 0 {
                    return None;
                }
                let (dx, dy) = NEIGHBOURS[c.trailing_zeros() as usize];
                c &= c - 1;
                Some([p[0] + dx, p[1] + dy])
            })
        };
        let deg = |i: usize| code[i].count_ones();
        let is_node = |v: u32| v < VISITED;
        let mut g = SkeletonGraph::default();
        // Junction clusters and ends.
        for (i, p) in pixels_of() {
            if state[i] != FREE {
                continue;
            }
            let d = deg(i);
            if d == 2 {
                continue;
            }
            let id = g.nodes.len();
            let mut pixels = vec![p];
            state[i] = id as u32;
            let kind = match d {
                0 => NodeKind::Isolated,
                1 => NodeKind::End,
                _ => {
                    let mut k = 0;
                    while k < pixels.len() {
                        let q = pixels[k];
                        for r in neigh(q) {
                            if deg(idx(r)) >= 3 && state[idx(r)] == FREE {
                                state[idx(r)] = id as u32;
                                pixels.push(r);
                            }
                        }
                        k += 1;
                    }
                    NodeKind::Junction
                }
            };
            g.nodes.push(make_node(kind, pixels, dist, w));
        }
        // Chains.
        let mut direct: Vec<(usize, usize)> = Vec::new();
        // The chain being walked, reused from chain to chain: each edge gets an exact-size copy
        // (one allocation) instead of a vector grown pixel by pixel.
        let mut chain: Vec<[i32; 2]> = Vec::with_capacity(64);
        for n in 0..g.nodes.len() {
            for qi in 0..g.nodes[n].pixels.len() {
                let q = g.nodes[n].pixels[qi];
                for r in neigh(q) {
                    let rn = state[idx(r)];
                    if rn == n as u32 {
                        continue;
                    }
                    if is_node(rn) {
                        let key = (idx(q).min(idx(r)), idx(q).max(idx(r)));
                        if !direct.contains(&key) {
                            direct.push(key);
                            g.add_edge(n, rn as usize, vec![q, r]);
                        }
                        continue;
                    }
                    if rn == VISITED {
                        continue;
                    }
                    chain.clear();
                    chain.extend([q, r]);
                    state[idx(r)] = VISITED;
                    let (mut prev, mut cur) = (q, r);
                    let end = loop {
                        let next = neigh(cur).find(|&s| s != prev && s != q && state[idx(s)] != VISITED);
                        match next {
                            None => break None,
                            Some(s) => {
                                chain.push(s);
                                if is_node(state[idx(s)]) {
                                    break Some(state[idx(s)] as usize);
                                }
                                state[idx(s)] = VISITED;
                                prev = cur;
                                cur = s;
                            }
                        }
                    };
                    match end {
                        Some(m) => g.add_edge(n, m, chain.clone()),
                        // A chain that runs back to its own start cluster through `q`.
                        None => g.add_edge(n, n, chain.clone()),
                    };
                }
            }
        }
        // Closed rings without any node: start a corner node at their first pixel.
        for (i, p) in pixels_of() {
            if state[i] != FREE {
                continue;
            }
            let id = g.nodes.len();
            state[i] = id as u32;
            g.nodes.push(make_node(NodeKind::Corner, vec![p], dist, w));
            chain.clear();
            chain.push(p);
            let (mut prev, mut cur) = (p, p);
            while let Some(s) = neigh(cur).find(|&s| s != prev && state[idx(s)] == FREE && s != p) {
                state[idx(s)] = VISITED;
                chain.push(s);
                prev = cur;
                cur = s;
            }
            chain.push(p);
            // The start pixel is a node now: a later ring never walks into it.
            g.add_edge(id, id, chain.clone());
        }
        g
    }

    fn add_edge(&mut self, a: usize, b: usize, pixels: Vec<[i32; 2]>) -> usize {
        let id = self.edges.len();
        self.edges.push(Edge { a, b, pixels, alive: true });
        self.nodes[a].edges.push(id);
        if b != a {
            self.nodes[b].edges.push(id);
        } else {
            self.nodes[a].edges.push(id);
        }
        id
    }

    /// Cuts edge `e`'s chain at pixel `k`: `e` keeps the pixels before `k` and ends in a new
    /// line end there, a new edge from a second new line end takes the pixels after it, so both
    /// keep at least two pixels. Returns the new edge's id; None (nothing changed) when `e` is
    /// not a live edge or `k` is among its first two or last two pixels.
    pub(super) fn cut_edge(&mut self, e: usize, k: usize, dist: &[f32]) -> Option<usize> {
        let ok = self.edges.get(e).is_some_and(|ed| ed.alive && k >= 2 && k + 3 <= ed.pixels.len());
        if !ok {
            return None;
        }
        let w = self.work_width;
        let after: Vec<[i32; 2]> = self.edges[e].pixels.split_off(k + 1);
        self.edges[e].pixels.truncate(k);
        let b = self.edges[e].b;
        // `e` now ends at the first new end; the old `b` node takes the new edge instead.
        let first_end = self.nodes.len();
        let before_end = self.edges[e].pixels[k - 1];
        self.nodes.push(make_node(NodeKind::End, vec![before_end], dist, w));
        self.nodes[first_end].edges.push(e);
        if let Some(pos) = self.nodes[b].edges.iter().position(|&x| x == e) {
            self.nodes[b].edges.remove(pos);
        }
        self.edges[e].b = first_end;
        let second_end = self.nodes.len();
        self.nodes.push(make_node(NodeKind::End, vec![after[0]], dist, w));
        Some(self.add_edge(second_end, b, after))
    }

    /// Removes edge `e` from the graph (marked dead, dropped from its nodes' lists).
    pub(super) fn remove_edge(&mut self, e: usize) {
        self.edges[e].alive = false;
        let (a, b) = (self.edges[e].a, self.edges[e].b);
        self.nodes[a].edges.retain(|&x| x != e);
        self.nodes[b].edges.retain(|&x| x != e);
    }

    /// Pixels of edge `e` oriented to start at node `n`.
    pub fn oriented(&self, e: usize, from: usize) -> Vec<[i32; 2]> {
        let ed = &self.edges[e];
        if ed.a == from { ed.pixels.clone() } else { ed.pixels.iter().rev().copied().collect() }
    }

    /// Appends [`Self::oriented`]`(e, from)` to `out` (without a vector of its own).
    fn extend_oriented(&self, e: usize, from: usize, out: &mut Vec<[i32; 2]>) {
        let ed = &self.edges[e];
        if ed.a == from {
            out.extend_from_slice(&ed.pixels);
        } else {
            out.extend(ed.pixels.iter().rev().copied());
        }
    }

    /// The first and last pixel of [`Self::oriented`]`(e, from)` (None for an edge without
    /// pixels), read in place.
    fn oriented_ends(&self, e: usize, from: usize) -> Option<([i32; 2], [i32; 2])> {
        let px = &self.edges[e].pixels;
        let (first, last) = (*px.first()?, *px.last()?);
        Some(if self.edges[e].a == from { (first, last) } else { (last, first) })
    }

    /// The other node of edge `e`.
    pub fn other(&self, e: usize, n: usize) -> usize {
        if self.edges[e].a == n { self.edges[e].b } else { self.edges[e].a }
    }

    /// Whether edge `e` is alive and links two different junctions (the edges that
    /// the junction merge contracts when short, and the trace's split crossings bridge).
    pub fn links_two_junctions(&self, e: usize) -> bool {
        self.edges.get(e).is_some_and(|ed| {
            ed.alive
                && ed.a != ed.b
                && self.nodes[ed.a].kind == NodeKind::Junction
                && self.nodes[ed.b].kind == NodeKind::Junction
        })
    }

    /// Whether node `n` lies on a cycle of the graph (two of its edges are not bridges): a
    /// corner of a closed frame (口, 日) rather than of an open turn (山, 凵). `bridge` is
    /// [`Self::bridges`] of this graph (computed once by the caller, not per node).
    pub fn on_cycle(&self, n: usize, bridge: &[bool]) -> bool {
        self.nodes[n]
            .edges
            .iter()
            .filter(|&&e| self.edges[e].alive && !bridge.get(e).copied().unwrap_or(false))
            .count()
            >= 2
    }

    /// Bridge flag of every edge (removing it disconnects the graph); loops are never bridges.
    pub fn bridges(&self) -> Vec<bool> {
        let (nn, ne) = (self.nodes.len(), self.edges.len());
        let mut bridge = vec![false; ne];
        let mut disc = vec![usize::MAX; nn];
        let mut low = vec![0usize; nn];
        let mut t = 0usize;
        for root in 0..nn {
            if !self.nodes[root].alive || disc[root] != usize::MAX {
                continue;
            }
            // Iterative DFS: (node, edge it was entered by, next incident edge index).
            let mut stack: Vec<(usize, usize, usize)> = vec![(root, usize::MAX, 0)];
            disc[root] = t;
            low[root] = t;
            t += 1;
            while let Some(&mut (u, via, ref mut k)) = stack.last_mut() {
                if let Some(&e) = self.nodes[u].edges.get(*k) {
                    *k += 1;
                    if e == via || !self.edges[e].alive {
                        continue;
                    }
                    let v = self.other(e, u);
                    if disc[v] == usize::MAX {
                        disc[v] = t;
                        low[v] = t;
                        t += 1;
                        stack.push((v, e, 0));
                    } else {
                        low[u] = low[u].min(disc[v]);
                    }
                } else {
                    stack.pop();
                    if let Some(&(p, _, _)) = stack.last() {
                        low[p] = low[p].min(low[u]);
                        if low[u] > disc[p] && via != usize::MAX {
                            bridge[via] = true;
                        }
                    }
                }
            }
        }
        bridge
    }

    /// Median half width at the end nodes of the raw graph, work px; None with fewer than
    /// [`EXCESS_MIN_ENDS`] ends.
    fn end_radius(&self) -> Option<f64> {
        let mut ends: Vec<f64> =
            self.nodes.iter().filter(|n| n.kind == NodeKind::End).map(|n| n.radius).collect();
        if ends.len() < EXCESS_MIN_ENDS {
            return None;
        }
        let mid = ends.len() / 2;
        Some(*ends.select_nth_unstable_by(mid, f64::total_cmp).1)
    }

    /// [`Self::excess_radius`] from the raw graph's median end radius `end_r`, logged when
    /// above 0.
    fn end_excess(&self, end_r: Option<f64>, cfg: &ExtractionConfig, log: &mut Vec<Decision>) -> f64 {
        let Some(end_r) = end_r else { return 0.0 };
        let tip = TIP_RADIUS_FRAC * cfg.work_size_px as f64;
        // Signed: a thinner pen's ends are narrower than a brush tip, and its limits are judged
        // on the half widths plus the difference.
        let excess = end_r - tip;
        if excess > 0.0 {
            log.push(
                Decision::new(
                    Stage::Skeleton,
                    "width_excess",
                    Vec::new(),
                    lazy_text!(
                        "the stroke ends are {end_r:.1} px half wide, {excess:.1} px more than a brush tip ({tip:.1} px): spurs, junction merges and rings are judged on the half widths less {excess:.1} px"
                    ),
                )
                .distance(excess),
            );
        }
        excess
    }

    /// Core width scale at a node: its diameter, at least the median stroke width, both less
    /// twice [`Self::excess_radius`] (at least 2 px), work px.
    fn node_width(&self, n: usize) -> f64 {
        let core = |r: f64| (r - self.excess_radius).max(1.0);
        (2.0 * core(self.nodes[n].radius)).max(2.0 * core(self.median_radius) * 0.75)
    }

    /// Removes short branches ending in an end point at a junction (spurs) and dissolves
    /// junctions left with two edges. Returns whether anything changed.
    fn prune_spurs(
        &mut self,
        dist: &[f32],
        w: usize,
        cfg: &ExtractionConfig,
        log: &mut Vec<Decision>,
    ) -> bool {
        let mut changed = false;
        let mut spurs = Vec::new();
        let mut blobs = Vec::new();
        let mut kept_dots = std::mem::take(&mut self.dots_kept);
        for (e, ed) in self.edges.iter().enumerate() {
            if !ed.alive || ed.a == ed.b {
                continue;
            }
            for (j, t) in [(ed.a, ed.b), (ed.b, ed.a)] {
                if self.nodes[j].kind == NodeKind::Junction && self.nodes[t].kind == NodeKind::End {
                    let tip = self.nodes[t].centre;
                    let c = self.nodes[j].centre;
                    let len = ((tip[0] - c[0]).powi(2) + (tip[1] - c[1]).powi(2)).sqrt();
                    let limit = cfg.spur_length_ratio * self.node_width(j);
                    let limit = if len >= limit {
                        self.corner_heel_limit(e, j, limit, dist, w, log).unwrap_or(limit)
                    } else {
                        limit
                    };
                    // A spur stays inside the blob of its junction: its tip is still thick.
                    let kept = if len < limit {
                        self.dot_across_tip(e, j, t, limit, &mut kept_dots, log)
                    } else {
                        None
                    };
                    if let Some(Some(blob)) = kept {
                        blobs.push(blob);
                    }
                    if len < limit && kept.is_none() {
                        let tip_r = at(dist, w, self.nodes[t].pixels[0]);
                        spurs.push((e, j, t, len, limit, tip_r));
                    }
                }
            }
        }
        self.dots_kept = kept_dots;
        // A 点's far half that ends in a dead-end blob ends free at the blob's farthest pixel
        // from now on (the clean-up would shrink it to a free end later, and merge it away
        // first).
        for (o, far, j) in blobs {
            changed |= self.collapse_dead_end(o, far, j, dist, w, log);
        }
        // Shortest first; a junction keeps at least two branches.
        spurs.sort_by(|a, b| a.3.total_cmp(&b.3));
        for (e, j, t, len, limit, _) in spurs {
            if !self.edges[e].alive || self.nodes[j].edges.len() < 3 {
                continue;
            }
            self.remove_edge(e);
            self.nodes[t].alive = false;
            self.spur_sites.push(self.nodes[j].centre);
            changed = true;
            log.push(
                Decision::new(
                    Stage::Skeleton,
                    "spur_pruned",
                    vec![format!("N{j}")],
                    lazy_text!("branch of {len:.1} px at junction N{j} is shorter than {limit:.1} px: pruned as a spur"),
                )
                .distance(len),
            );
        }
        for n in 0..self.nodes.len() {
            if self.nodes[n].alive
                && self.nodes[n].kind == NodeKind::Junction
                && self.nodes[n].edges.len() == 2
            {
                self.dissolve(n);
                changed = true;
            }
        }
        changed
    }

    /// The spur limit, work px, for branch `e` from junction `j` when it runs into the outer
    /// tip of a corner on thin ink: the junction has three branches, the other two (read
    /// `limit` px along) turn by [`CORNER_HEEL_TURN_DEG`], `e` points within
    /// [`CORNER_HEEL_BISECTOR_DEG`] of the corner's outward bisector, and the corner is a
    /// 竖提/竖折's (arms up and to the right, heel down-left) or a 横折's (arms left and down,
    /// heel up-right), each arm within [`CORNER_HEEL_ARM_DEG`] of its axis (twice that for the
    /// second), and `e` is still at least [`CORNER_HEEL_MIN_ROOT_RADII`] median radii wide a
    /// quarter of its length from `j` (half widths `dist` of a `w` px wide work image). A
    /// thinner pen's skeleton reaches farther into a sharp corner's heel (钅's 竖提),
    /// past the usual limit: [`CORNER_HEEL_SPUR_RATIO`] times `limit`, logged when that prunes
    /// it. None: the usual limit.
    fn corner_heel_limit(
        &self,
        e: usize,
        j: usize,
        limit: f64,
        dist: &[f32],
        w: usize,
        log: &mut Vec<Decision>,
    ) -> Option<f64> {
        if self.pen_radius <= self.median_radius + CORNER_HEEL_MIN_DEFICIT_PX {
            return None;
        }
        let nj = &self.nodes[j];
        if nj.edges.len() != 3 {
            return None;
        }
        let c = nj.centre;
        let dir = |o: usize| -> Option<[f64; 2]> {
            let px = self.oriented(o, j);
            if px.is_empty() {
                return None;
            }
            let q = px[(limit.round() as usize).min(px.len() - 1)];
            let d = [q[0] as f64 - c[0], q[1] as f64 - c[1]];
            let n = d[0].hypot(d[1]);
            (n > 0.0).then(|| [d[0] / n, d[1] / n])
        };
        let others: Vec<usize> = nj.edges.iter().copied().filter(|&o| o != e).collect();
        let [a, b] = others[..] else { return None };
        if self.edges[a].a == self.edges[a].b || self.edges[b].a == self.edges[b].b {
            return None;
        }
        let (da, db, ds) = (dir(a)?, dir(b)?, dir(e)?);
        let opening = angle_between(da, db);
        let turn = 180.0 - opening;
        let out = [-(da[0] + db[0]), -(da[1] + db[1])];
        let off = angle_between(ds, out);
        // The heel of a 竖折/竖提 (down-left, the stroke's arms up and to the right) or of a
        // 横折 (up-right, the arms to the left and down), image y down.
        let near = |u: [f64; 2], v: [f64; 2], deg: f64| angle_between(u, v) <= deg;
        let (up, down, left, right) = ([0.0, -1.0], [0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]);
        let vert_heel = near(ds, [-1.0, 1.0], 2.0 * CORNER_HEEL_BISECTOR_DEG)
            && ((near(da, up, CORNER_HEEL_ARM_DEG) && near(db, right, 2.0 * CORNER_HEEL_ARM_DEG))
                || (near(db, up, CORNER_HEEL_ARM_DEG) && near(da, right, 2.0 * CORNER_HEEL_ARM_DEG)));
        let heng_heel = near(ds, [1.0, -1.0], 2.0 * CORNER_HEEL_BISECTOR_DEG)
            && ((near(da, left, CORNER_HEEL_ARM_DEG) && near(db, down, 2.0 * CORNER_HEEL_ARM_DEG))
                || (near(db, left, CORNER_HEEL_ARM_DEG) && near(da, down, 2.0 * CORNER_HEEL_ARM_DEG)));
        if !(CORNER_HEEL_TURN_DEG.contains(&turn)
            && off <= CORNER_HEEL_BISECTOR_DEG
            && (vert_heel || heng_heel))
        {
            return None;
        }
        let t = self.other(e, j);
        let tip = self.nodes[t].centre;
        let len = (tip[0] - c[0]).hypot(tip[1] - c[1]);
        let heel = limit * CORNER_HEEL_SPUR_RATIO;
        // A corner's heel starts inside the corner's blob, as wide as a stroke or wider; a thin
        // stroke leaving the corner (a 点 or 撇 drawn thin) is narrower from the start.
        let px = self.oriented(e, j);
        let root = px.get(px.len() / 4).map_or(0.0, |&p| at(dist, w, p));
        if root < CORNER_HEEL_MIN_ROOT_RADII * self.median_radius {
            return None;
        }
        if len < heel {
            log.push(
                Decision::new(
                    Stage::Skeleton,
                    "spur_corner_heel",
                    vec![format!("N{j}")],
                    lazy_text!(
                        "branch of {len:.1} px at junction N{j} runs {off:.0}° off the outward bisector of a {turn:.0}° corner on ink thinner than the usual pen: half width {root:.1} px a quarter along: a corner's heel, judged on {heel:.1} px ({CORNER_HEEL_SPUR_RATIO}× the spur limit)"
                    ),
                )
                .distance(len)
                .angle(turn),
            );
        }
        Some(heel)
    }

    /// Whether the short branch `e` from junction `j` to the free end `t` (its tip under the
    /// spur limit `limit`, work px, from the junction's centre) is half of a 点 laid across the
    /// tip of a 提 (糸's and 幺's third stroke, 虫's last, 厶's 点 in 專): the junction has three
    /// branches; the one farthest in direction from `e` (at least [`DASH_MIN_ANGLE_DEG`] off,
    /// read `limit` px along it) also ends free, and the two make a dash of [`DASH_RADII`]
    /// median stroke radii; the junction is at most [`DASH_MAX_JUNCTION_RADII`] median radii
    /// half wide; and the third branch rises into the junction from the lower left (more than
    /// about 14° above horizontal, image y down), as a 提 does. On ink still thick after the
    /// pen rules ([`Self::thick_excess`] over 0) the angle need only be
    /// [`DASH_MIN_ANGLE_THICK_DEG`], and on ink the pen rules eroded by at least
    /// [`DASH_ERODED_MIN_PX`] (and no longer thick) [`DASH_MIN_ANGLE_ERODED_DEG`]. Pruning `e`
    /// would leave the 提
    /// running on into the other half of its 点 as one stroke. The far half may also end in a
    /// dead-end blob of small rings and spurs, shorter than `limit` in all
    /// ([`Self::dead_end_blob`]: the raw skeleton of a 点's rounded tip, 糸 in 紅 線): it is read
    /// to the blob's pixel farthest from the junction, and when the 点 is kept its edge, far
    /// node and `j` are returned for [`Self::collapse_dead_end`] (the ring cut would leave it a
    /// free end only after the junction merge had taken it into `j`, and the 点 with it). Logs
    /// the keeping once per junction, recording it in `kept` (the graph's `dots_kept`, taken out
    /// for the pruning's loop over the edges). None: not such a 点 (the spur may be pruned); Some: kept,
    /// with the far half's blob to collapse if it ends in one.
    fn dot_across_tip(
        &self,
        e: usize,
        j: usize,
        t: usize,
        limit: f64,
        kept: &mut Vec<DotKept>,
        log: &mut Vec<Decision>,
    ) -> Option<Option<(usize, usize, usize)>> {
        let nj = &self.nodes[j];
        if nj.edges.len() != 3
            || self.median_radius <= 0.0
            || nj.radius >= DASH_MAX_JUNCTION_RADII * self.median_radius
        {
            return None;
        }
        // A 点 kept here once with its far half's blob shrunk stays kept: the pruning reads its
        // halves again on every pass, the far one now a chain to the blob's farthest pixel,
        // whose direction `limit` px along and length differ from the blob's reading.
        let before = kept.iter().find(|k| k.junction == j).copied();
        if before.is_some_and(|k| k.blob_shrunk) {
            return Some(None);
        }
        let c = nj.centre;
        let tip = self.nodes[t].centre;
        let spur = [tip[0] - c[0], tip[1] - c[1]];
        let len = (spur[0].powi(2) + spur[1].powi(2)).sqrt();
        // Each other branch: its direction out of the junction `limit` px along it, whether it
        // ends free, its length, and (a branch ending in a dead-end blob) its edge, far node and j.
        // Such a branch ends free at the blob's pixel farthest from the junction, which gives its
        // direction and (when farther than its chain is long) its length.
        let mut others: Vec<DashHalf> = Vec::with_capacity(2);
        for &o in &nj.edges {
            if o == e {
                continue;
            }
            let ed = &self.edges[o];
            if ed.a == ed.b || ed.pixels.is_empty() {
                return None;
            }
            let (far, px) = (self.other(o, j), self.oriented(o, j));
            if self.nodes[far].kind == NodeKind::Junction
                && let Some((_, q)) = self.dead_end_blob(o, far, j, limit)
            {
                let d = [q[0] as f64 - c[0], q[1] as f64 - c[1]];
                others.push(DashHalf {
                    dir: d,
                    free: true,
                    len: chain_length(&px).max(d[0].hypot(d[1])),
                    blob: Some((o, far, j)),
                });
                continue;
            }
            let q = px[(limit.round() as usize).min(px.len() - 1)];
            let d = [q[0] as f64 - c[0], q[1] as f64 - c[1]];
            others.push(DashHalf {
                dir: d,
                free: self.nodes[far].kind == NodeKind::End,
                len: chain_length(&px),
                blob: None,
            });
        }
        let [a, b] = others[..] else { return None };
        let (partner, third) =
            if angle_between(spur, a.dir) >= angle_between(spur, b.dir) { (a, b) } else { (b, a) };
        let angle = angle_between(spur, partner.dir);
        let dash = (len + partner.len) / self.median_radius;
        // The third branch seen from the junction: down-left, so the stroke rises into it.
        let rising = third.dir[0] < 0.0 && third.dir[1] > 0.25 * -third.dir[0];
        let thick = self.thick_excess > 0.0;
        let eroded = !thick && self.eroded_px >= DASH_ERODED_MIN_PX;
        let min_angle = if thick {
            DASH_MIN_ANGLE_THICK_DEG
        } else if eroded {
            DASH_MIN_ANGLE_ERODED_DEG
        } else {
            DASH_MIN_ANGLE_DEG
        };
        // A short dash must run straighter: a stroke end just past a crossing bends more. Not on
        // thick ink, whose wider median radius shortens every dash read in radii.
        let short = dash < SHORT_DASH_RADII && !thick;
        let min_angle = if short { min_angle.max(SHORT_DASH_MIN_ANGLE_DEG) } else { min_angle };
        if !(partner.free && angle >= min_angle && DASH_RADII.contains(&dash) && rising) {
            return None;
        }
        // Once per junction: the pruning runs again after every change, and both halves of the
        // 点 may be under the limit.
        if before.is_some() {
            return Some(partner.blob);
        }
        kept.push(DotKept { junction: j, blob_shrunk: false });
        let (excess, eroded_px) = (self.thick_excess, self.eroded_px);
        log.push(
            Decision::new(
                Stage::Skeleton,
                "spur_kept_dot_across_tip",
                vec![format!("N{j}")],
                lazy_text!(
                    "branch of {len:.1} px at junction N{j} is shorter than {limit:.1} px, but it runs on {angle:.0}°{} straight through the junction into a free branch, the two a dash of {dash:.1} stroke radii across the tip of a stroke rising into it: a 点 across a 提's tip (糸, 虫), kept",
                    if short {
                        format!(" (at least {min_angle:.0}° for a dash under {SHORT_DASH_RADII:.0} radii)")
                    } else if excess > 0.0 {
                        format!(" (at least {min_angle:.0}° on ink {excess:.1} px thicker than the usual pen)")
                    } else if eroded {
                        format!(" (at least {min_angle:.0}° on ink the pen rules eroded by {eroded_px:.1} px)")
                    } else {
                        String::new()
                    }
                ),
            )
            .distance(len)
            .angle(angle),
        );
        Some(partner.blob)
    }

    /// The piece of the graph beyond branch `o`'s far node `far` (seen from junction `j`) when
    /// it is a dead end that the clean-up will shrink to a free end: it does not lead back to
    /// `j`, and its edges (small rings, short spurs) are shorter than `max_len`, work px, in
    /// all. Returns its edges and its pixel farthest from `j`'s centre (`far`'s centre when it
    /// has no pixel farther out). None otherwise.
    fn dead_end_blob(&self, o: usize, far: usize, j: usize, max_len: f64) -> Option<(Vec<usize>, [i32; 2])> {
        let c = self.nodes[j].centre;
        let d2 = |p: [i32; 2]| (p[0] as f64 - c[0]).powi(2) + (p[1] as f64 - c[1]).powi(2);
        let fc = self.nodes[far].centre;
        let mut tip = [fc[0].round() as i32, fc[1].round() as i32];
        let (mut nodes, mut edges) = (vec![far], Vec::new());
        let mut total = 0.0;
        let mut k = 0;
        while k < nodes.len() {
            let n = nodes[k];
            k += 1;
            for &e in &self.nodes[n].edges {
                if e == o || edges.contains(&e) {
                    continue;
                }
                edges.push(e);
                total += chain_length(&self.edges[e].pixels);
                let f = self.other(e, n);
                if f == j || total >= max_len {
                    return None;
                }
                for &p in &self.edges[e].pixels {
                    if d2(p) > d2(tip) {
                        tip = p;
                    }
                }
                if !nodes.contains(&f) {
                    nodes.push(f);
                }
            }
        }
        Some((edges, tip))
    }

    /// Shrinks the dead-end blob beyond branch `o`'s far node `far` (seen from junction `j`;
    /// [`Self::dead_end_blob`]) to a free end: the blob's edges and nodes are removed and `o`
    /// runs on in a straight line to the blob's pixel farthest from `j`, where `far` becomes
    /// a line end. Returns whether it did; logs it and marks `j` in `dots_kept` as shrunk.
    fn collapse_dead_end(
        &mut self,
        o: usize,
        far: usize,
        j: usize,
        dist: &[f32],
        w: usize,
        log: &mut Vec<Decision>,
    ) -> bool {
        if !self.edges[o].alive || self.other(o, j) != far || self.nodes[far].kind != NodeKind::Junction {
            return false;
        }
        let Some((blob, tip)) = self.dead_end_blob(o, far, j, f64::INFINITY) else { return false };
        match self.dots_kept.iter_mut().find(|k| k.junction == j) {
            Some(k) => k.blob_shrunk = true,
            None => self.dots_kept.push(DotKept { junction: j, blob_shrunk: true }),
        }
        let blob_len: f64 = blob.iter().map(|&e| chain_length(&self.edges[e].pixels)).sum();
        let [x, y] = tip;
        log.push(
            Decision::new(
                Stage::Skeleton,
                "dot_half_blob_ended",
                vec![format!("N{j}"), format!("N{far}")],
                lazy_text!(
                    "the 点's far half from junction N{j} ends at N{far} in a dead end of {blob_len:.1} px of small rings and spurs: it ends free at ({x}, {y}) work px, the blob's farthest pixel, before the junction merge can take it"
                ),
            )
            .distance(blob_len),
        );
        for &e in &blob {
            let (a, b) = (self.edges[e].a, self.edges[e].b);
            self.remove_edge(e);
            for n in [a, b] {
                if n != far && self.nodes[n].edges.is_empty() {
                    self.nodes[n].alive = false;
                }
            }
        }
        let mut px = self.oriented(o, j);
        if let Some(&last) = px.last() {
            px.extend(line_steps(last, tip));
        }
        px.dedup();
        self.remove_edge(o);
        self.nodes[far] = make_node(NodeKind::End, vec![tip], dist, w);
        self.add_edge(j, far, px);
        true
    }

    /// Joins the two edges of a node into one, through the node centre.
    fn dissolve(&mut self, n: usize) {
        let (e1, e2) = (self.nodes[n].edges[0], self.nodes[n].edges[1]);
        if e1 == e2 {
            // A ring through this node only: keep it, the node becomes its corner.
            self.nodes[n].kind = NodeKind::Corner;
            return;
        }
        let a = self.other(e1, n);
        let b = self.other(e2, n);
        let c = self.nodes[n].centre;
        let ci = [c[0].round() as i32, c[1].round() as i32];
        // `e1` from `a` to this node, the steps through its centre, `e2` from it to `b`: built
        // in one vector of the final size at most.
        let last = self.oriented_ends(e1, a).map(|(_, l)| l);
        let bridge = match (last, self.oriented_ends(e2, n).map(|(f, _)| f)) {
            (Some(last), Some(first)) => {
                let mut bridge = line_steps(last, ci);
                bridge.extend(line_steps(ci, first));
                bridge.pop();
                bridge
            }
            _ => Vec::new(),
        };
        let (n1, n2) = (self.edges[e1].pixels.len(), self.edges[e2].pixels.len());
        let mut p1: Vec<[i32; 2]> = Vec::with_capacity(n1 + bridge.len() + n2);
        self.extend_oriented(e1, a, &mut p1);
        if let Some(last) = last {
            p1.extend(bridge.into_iter().filter(|&q| q != last));
        }
        self.extend_oriented(e2, n, &mut p1);
        p1.dedup();
        self.remove_edge(e1);
        self.remove_edge(e2);
        self.nodes[n].alive = false;
        self.add_edge(a, b, p1);
    }

    /// Contracts edges between two junctions shorter than `junction_merge_ratio` × stroke width.
    fn merge_junctions(&mut self, cfg: &ExtractionConfig, log: &mut Vec<Decision>) -> bool {
        let mut changed = false;
        loop {
            let mut best: Option<(usize, f64, f64)> = None;
            for (e, ed) in self.edges.iter().enumerate() {
                if !self.links_two_junctions(e) {
                    continue;
                }
                let limit = cfg.junction_merge_ratio * 0.5 * (self.node_width(ed.a) + self.node_width(ed.b));
                // Every step is at least 1 px (and a float sum of such steps is never less).
                if ed.pixels.len().saturating_sub(1) as f64 >= limit {
                    continue;
                }
                let len = chain_length(&ed.pixels);
                if len < limit && best.is_none_or(|b| len < b.1) {
                    best = Some((e, len, limit));
                }
            }
            let Some((e, len, limit)) = best else { break };
            let (a, b) = (self.edges[e].a, self.edges[e].b);
            let mid = self.edges[e].pixels.clone();
            self.remove_edge(e);
            let moved: Vec<usize> = self.nodes[b].edges.clone();
            for m in moved {
                let ed = &mut self.edges[m];
                if ed.a == b {
                    ed.a = a;
                }
                if ed.b == b {
                    ed.b = a;
                }
                self.nodes[a].edges.push(m);
            }
            let bp = std::mem::take(&mut self.nodes[b].pixels);
            self.nodes[b].alive = false;
            self.nodes[b].edges.clear();
            let rb = self.nodes[b].radius;
            let na = &mut self.nodes[a];
            na.pixels.extend(bp);
            na.pixels.extend(mid);
            na.radius = na.radius.max(rb);
            let na = &mut self.nodes[a];
            let n = na.pixels.len() as f64;
            na.centre = [
                na.pixels.iter().map(|p| p[0] as f64).sum::<f64>() / n,
                na.pixels.iter().map(|p| p[1] as f64).sum::<f64>() / n,
            ];
            changed = true;
            log.push(
                Decision::new(
                    Stage::Skeleton,
                    "junctions_merged",
                    vec![format!("N{a}"), format!("N{b}")],
                    lazy_text!(
                        "junctions N{a} and N{b} are {len:.1} px apart, less than {limit:.1} px (about a stroke width): merged into one crossing"
                    ),
                )
                .distance(len),
            );
        }
        changed
    }

    /// Cuts small rings: a loop edge, or two parallel edges between the same two nodes, whose
    /// perimeter is under six stroke widths (a hole that was not filled). Returns whether
    /// anything changed.
    fn cut_rings(&mut self, log: &mut Vec<Decision>) -> bool {
        let mut changed = false;
        for n in 0..self.nodes.len() {
            if !self.nodes[n].alive {
                continue;
            }
            let limit = 6.0 * self.node_width(n);
            let edges = self.nodes[n].edges.clone();
            for (i, &e1) in edges.iter().enumerate() {
                if !self.edges[e1].alive {
                    continue;
                }
                // Lengths are measured only where a ring is found (most edges are in none).
                let loop_edge = self.edges[e1].a == self.edges[e1].b;
                if loop_edge
                    && self.nodes[n].kind == NodeKind::Junction
                    && chain_length(&self.edges[e1].pixels) < limit
                {
                    let l1 = chain_length(&self.edges[e1].pixels);
                    self.remove_edge(e1);
                    changed = true;
                    log.push(Decision::new(
                        Stage::Skeleton,
                        "ring_cut",
                        vec![format!("N{n}")],
                        lazy_text!("small ring of {l1:.1} px at N{n}: removed (a hole in the ink)"),
                    ));
                    continue;
                }
                for &e2 in &edges[i + 1..] {
                    if e2 == e1 || !self.edges[e2].alive || !self.edges[e1].alive {
                        continue;
                    }
                    let (a1, b1, a2, b2) =
                        (self.edges[e1].a, self.edges[e1].b, self.edges[e2].a, self.edges[e2].b);
                    if a1 == b1 || !((a1 == a2 && b1 == b2) || (a1 == b2 && b1 == a2)) {
                        continue;
                    }
                    let l1 = chain_length(&self.edges[e1].pixels);
                    let l2 = chain_length(&self.edges[e2].pixels);
                    if l1 + l2 < limit {
                        let drop = if l1 >= l2 { e1 } else { e2 };
                        self.remove_edge(drop);
                        changed = true;
                        log.push(Decision::new(
                            Stage::Skeleton,
                            "ring_cut",
                            vec![format!("N{a1}"), format!("N{b1}")],
                            lazy_text!(
                                "small ring of {:.1} px between N{a1} and N{b1}: longer side removed",
                                l1 + l2
                            ),
                        ));
                    }
                }
            }
        }
        for n in 0..self.nodes.len() {
            if self.nodes[n].alive && self.nodes[n].kind == NodeKind::Junction {
                match self.nodes[n].edges.len() {
                    2 => self.dissolve(n),
                    1 => self.nodes[n].kind = NodeKind::End,
                    0 => self.keep_as_dot(n, log),
                    _ => {}
                }
            }
        }
        changed
    }

    /// Keeps junction `n`, left with no edges once the rings through it were cut, as a lone
    /// dot: a small blob of ink (爫's middle 点) thins to a tiny ring with a spur, and cutting
    /// the ring must not erase the stroke. Its one pixel is the one nearest its centre (work px).
    fn keep_as_dot(&mut self, n: usize, log: &mut Vec<Decision>) {
        let c = self.nodes[n].centre;
        let d2 = |p: &[i32; 2]| (p[0] as f64 - c[0]).powi(2) + (p[1] as f64 - c[1]).powi(2);
        if let Some(&p) = self.nodes[n].pixels.iter().min_by(|a, b| d2(a).total_cmp(&d2(b))) {
            self.nodes[n].pixels = vec![p];
        }
        self.nodes[n].kind = NodeKind::Isolated;
        let [x, y] = self.nodes[n].pixels.first().copied().unwrap_or([c[0] as i32, c[1] as i32]);
        log.push(Decision::new(
            Stage::Skeleton,
            "ring_dot",
            vec![format!("N{n}")],
            lazy_text!(
                "N{n} at ({x}, {y}) work px has no branch left once its small rings were cut: the ink there \
                 is a dot of its own, kept"
            ),
        ));
    }

    /// Splits edges at sharp corners (turn above [`CORNER_TURN_DEG`] over about half a stroke
    /// width on each side), adding a corner node there.
    fn split_corners(&mut self, log: &mut Vec<Decision>) {
        // Spans in pen radii: a thinner pen leaves the glyph's turns where they are.
        let rr = self.pen_radius;
        let l = (rr.round() as usize).clamp(3, 8);
        let mut e = 0;
        while e < self.edges.len() {
            if !self.edges[e].alive {
                e += 1;
                continue;
            }
            let p = &self.edges[e].pixels;
            // Keep clear of corners already split (a rounded corner turns in two halves).
            // Near a line end a sharp turn is the brush's entry or exit (a serif), not a corner
            // between two strokes: keep SERIF_RADII median radii clear of free ends.
            let serif = (SERIF_RADII * rr).round() as usize;
            let keep = |kind: NodeKind| match kind {
                NodeKind::Corner => 2 * l,
                NodeKind::End => l.max(serif),
                _ => l,
            };
            let lo = keep(self.nodes[self.edges[e].a].kind);
            let hi = keep(self.nodes[self.edges[e].b].kind);
            let mut best = find_corner(p, l, lo, hi);
            // On eroded ink a 提 whose free end turns back up-left into a 点 laid across its
            // tip (traditional 糸) left no junction: split it inside the serif zone.
            let eroded = self.eroded_px >= DASH_ERODED_MIN_PX;
            let mut tip_turn = false;
            if best.is_none() && eroded {
                let (ka, kb) = (self.nodes[self.edges[e].a].kind, self.nodes[self.edges[e].b].kind);
                if kb == NodeKind::End {
                    best = find_tip_turn(p, l, lo, serif);
                } else if ka == NodeKind::End {
                    let rev: Vec<[i32; 2]> = p.iter().rev().copied().collect();
                    best = find_tip_turn(&rev, l, hi, serif).map(|(i, t, s)| (p.len() - 1 - i, t, s));
                }
                tip_turn = best.is_some();
            }
            if let Some((i, t, span)) = best {
                // Refine: the pixel farthest from the chord between the two arms.
                let (a, b) = (self.edges[e].a, self.edges[e].b);
                let pix = self.edges[e].pixels.clone();
                let from_left = span != l && t <= ROUNDED_CORNER_TURN_DEG && left_then_down_at(&pix, i, span);
                let i = refine_corner(&pix, i, l);
                let id = self.nodes.len();
                let mut node = make_node_r(NodeKind::Corner, vec![pix[i]], 0.0);
                node.radius = rr;
                self.nodes.push(node);
                self.remove_edge(e);
                self.add_edge(a, id, pix[..=i].to_vec());
                self.add_edge(id, b, pix[i..].to_vec());
                let (x, y) = (pix[i][0], pix[i][1]);
                let (rule, text) = if tip_turn {
                    (
                        "tip_turn_split",
                        lazy_text!(
                            "the skeleton rises and turns {t:.0}° back up-left at ({x}, {y}), within {SERIF_RADII:.0} median radii of its free end, on ink the pen rules eroded: a 点 laid across a 提's tip with no junction left (traditional 糸), split there (corner N{id})"
                        ),
                    )
                } else if span == l {
                    (
                        "corner_split",
                        lazy_text!("the skeleton turns {t:.0}° at ({x}, {y}): split there (corner N{id})"),
                    )
                } else if t <= ROUNDED_CORNER_TURN_DEG && !from_left {
                    (
                        "down_then_left_split",
                        lazy_text!(
                            "the skeleton turns {t:.0}° over {span} px at ({x}, {y}), under a rounded corner's {ROUNDED_CORNER_TURN_DEG:.0}°, but from a piece running down into a flat one running left, which no stroke does but a hook, which rises (口's 横折 into its bottom 横 on thick ink): split there (corner N{id})"
                        ),
                    )
                } else if t <= ROUNDED_CORNER_TURN_DEG {
                    (
                        "left_then_down_split",
                        lazy_text!(
                            "the skeleton turns {t:.0}° over {span} px at ({x}, {y}), under a rounded corner's {ROUNDED_CORNER_TURN_DEG:.0}°, but from a flat piece running left into one running down, which no stroke does (斤's 撇 into its 竖撇, 厂's 横 over its 撇): split there (corner N{id})"
                        ),
                    )
                } else {
                    (
                        "rounded_corner_split",
                        lazy_text!(
                            "the skeleton turns {t:.0}° over {span} px at ({x}, {y}) but under {CORNER_TURN_DEG:.0}° over {l} px: a rounded corner where two strokes meet (尸, 阝), split there (corner N{id})"
                        ),
                    )
                };
                log.push(Decision::new(Stage::Skeleton, rule, vec![format!("N{id}")], text).angle(t));
                // Re-examine both halves (the new edges are at the end of the list).
            }
            e += 1;
        }
    }
}

/// The sharpest corner of an edge's pixel chain `p` (work px), keeping `lo` and `hi` pixels
/// clear of its two ends: the index, its turn (degrees) and the span (px each side) it was
/// measured over. A turn over `l` px beyond [`CORNER_TURN_DEG`] first; if there is none, a turn
/// over `2 l` px beyond [`ROUNDED_CORNER_TURN_DEG`] (a rounded corner, clear of the ends by at
/// least `2 l`); if there is none either, a turn over `2 l` px beyond
/// [`LEFT_THEN_DOWN_TURN_DEG`] from a flat piece running left into one running down
/// ([`left_then_down`]); if there is none either, a turn over `2 l` px beyond
/// [`DOWN_THEN_LEFT_TURN_DEG`] from a piece running down into a flat one running left
/// ([`down_then_left`]).
fn find_corner(p: &[[i32; 2]], l: usize, lo: usize, hi: usize) -> Option<(usize, f64, usize)> {
    let n = p.len();
    let mut best: Option<(usize, f64, usize)> = None;
    if n > lo + hi {
        for i in lo..n - hi {
            if surely_turns_less(p[i - l], p[i], p[i + l], CORNER_COS2_BOUND)
                || !may_turn_more(p[i - l], p[i], p[i + l], CORNER_COS_BOUND)
            {
                continue;
            }
            let t = turn_deg(p[i - l], p[i], p[i + l]);
            if t > CORNER_TURN_DEG && best.is_none_or(|b| t > b.1) {
                best = Some((i, t, l));
            }
        }
    }
    let l2 = 2 * l;
    let (lo2, hi2) = (lo.max(l2), hi.max(l2));
    if best.is_none() && n > lo2 + hi2 {
        for i in lo2..n - hi2 {
            if surely_turns_less(p[i - l2], p[i], p[i + l2], ROUNDED_COS2_BOUND) {
                continue;
            }
            let t = turn_deg(p[i - l2], p[i], p[i + l2]);
            if t > ROUNDED_CORNER_TURN_DEG && best.is_none_or(|b| t > b.1) {
                best = Some((i, t, l2));
            }
        }
    }
    // A rounded corner from a flat piece running left into a steeper one running down (斤's
    // first 撇 into its 竖撇, 厂's 横 under its 撇 read backwards): no stroke steepens so.
    if best.is_none() && n > lo2 + hi2 {
        best = shaped_corner(p, l2, lo2, hi2, left_then_down, LEFT_THEN_DOWN_TURN_DEG);
    }
    // A rounded corner from a piece running down into a flat one running left, not rising
    // (口's 横折 into its bottom 横 read backwards, on thick ink): no stroke turns so but a
    // hook, which rises.
    if best.is_none() && n > lo2 + hi2 {
        best = shaped_corner(p, l2, lo2, hi2, down_then_left, DOWN_THEN_LEFT_TURN_DEG);
    }
    best
}

/// Turn (degrees, over the rounded corner's span) above which a piece running down into a
/// flat one running left and not rising is split at a corner ([`down_then_left`]), below
/// [`ROUNDED_CORNER_TURN_DEG`]: on ink 2 px thicker the skeleton rounds 口's bottom-right
/// corner (the 横折's 竖 into the bottom 横, 喟 嘚 噍) to 50–60°, and as drawn some 口 and
/// 弓 too (嗊 強). Measured on the unseen tuning split (count_exact, characters of 7019 gained,
/// as drawn / 2 px thicker) at 42 / 46 / 50 / 55°: +33 / +21, +30 / +26, +30 / +23, +22 / +14;
/// 50° as [`LEFT_THEN_DOWN_TURN_DEG`] (chosen before the sweep). Below 46° flat 撇 heads (乇 in
/// 毫, 禾 in 魏) split more often.
pub const DOWN_THEN_LEFT_TURN_DEG: f64 = 50.0;

/// Largest lean (|dx| / dy, either way) of the piece into the corner that [`down_then_left`]
/// reads as running down: about 20° off vertical (the value of [`left_then_down`]'s
/// [`DOWN_MAX_RIGHT_LEAN`], which limits a lean to the right only).
const DOWN_MAX_LEAN: f64 = 0.36;

/// Steepest fall (dy / −dx, y down) of the piece out of the corner that [`down_then_left`]
/// reads as running left flat: about 35° below the horizontal (the value of
/// [`left_then_down`]'s [`LEFT_FLAT_MAX_SLOPE`], there either way).
const LEFT_MAX_FALL: f64 = 0.7;

/// Steepest rise (−dy / −dx) of the piece out of the corner that [`down_then_left`] still
/// reads as flat: about 10° above the horizontal (a hook rises 30° and more).
const LEFT_MAX_RISE: f64 = 0.18;

/// Whether the chain `a` → `b` → `c` (work px, y down) runs down into `b` (leaning at most
/// [`DOWN_MAX_LEAN`] either way) and leaves it to the left, flat (falling at most
/// [`LEFT_MAX_FALL`], rising at most [`LEFT_MAX_RISE`]), turning clockwise on screen: a 横
/// that rises to the right, read backwards from the foot of the 竖 it closes. A hook leaves a
/// 竖 rising to the left, a 竖撇 leaves it down to the left.
fn down_then_left(a: [i32; 2], b: [i32; 2], c: [i32; 2]) -> bool {
    let into = [(b[0] - a[0]) as f64, (b[1] - a[1]) as f64];
    let out = [(c[0] - b[0]) as f64, (c[1] - b[1]) as f64];
    let down = into[1] > 0.0 && into[0].abs() <= DOWN_MAX_LEAN * into[1];
    let flat_left = out[0] < 0.0 && out[1] <= LEFT_MAX_FALL * -out[0] && -out[1] <= LEFT_MAX_RISE * -out[0];
    down && flat_left && into[0] * out[1] - into[1] * out[0] > 0.0
}

/// Least turn (degrees, over about half a stroke width) at which a rising piece that turns
/// back up-left within [`SERIF_RADII`] median radii of its free end is split there on eroded
/// ink ([`find_tip_turn`]): traditional 糸's 提 runs into the upper half of the 点 laid
/// across its tip, and the erosion leaves no junction there (紅 級 紛 on the unseen set 2 px
/// thicker: 98–117°). Over the unseen +2 px tuning split, 95° counted 5325 → 5334 of 7019;
/// 90° one more (5335, not measured on the other rows); on an earlier main (helper thick7) 100°
/// with a 5° rise gained 5 for 8 and 110° none. No 801 row (2 or 3 px thicker, turned) lost a
/// character to a split 乚 hook.
pub const TIP_TURN_MIN_DEG: f64 = 95.0;

/// Least rise (degrees above the horizontal, rightwards) of the piece into the turn for
/// [`find_tip_turn`]: a 提 rises to the right.
pub const TIP_TURN_MIN_RISE_DEG: f64 = 0.0;

/// The sharpest turn over `l2` px (pixel `i`, turn in degrees, `l2`) at a pixel of `p` from
/// `lo2` to `n - hi2` (the caller checks `n > lo2 + hi2`) where the chain has the shape
/// `shape` read either way and turns more than `min_turn_deg` ([`find_corner`]'s shaped
/// rounded corners).
fn shaped_corner(
    p: &[[i32; 2]],
    l2: usize,
    lo2: usize,
    hi2: usize,
    shape: fn([i32; 2], [i32; 2], [i32; 2]) -> bool,
    min_turn_deg: f64,
) -> Option<(usize, f64, usize)> {
    let mut best: Option<(usize, f64, usize)> = None;
    for i in lo2..p.len() - hi2 {
        let (a, b, c) = (p[i - l2], p[i], p[i + l2]);
        if !(shape(a, b, c) || shape(c, b, a)) {
            continue;
        }
        let t = turn_deg(a, b, c);
        if t > min_turn_deg && best.is_none_or(|x| t > x.1) {
            best = Some((i, t, l2));
        }
    }
    best
}

/// A turn back up-left near the free end of the chain `p` (work px, running towards the free
/// end at its last pixel), keeping `lo` pixels clear of its start and inside `serif` pixels of
/// its free end: the piece over `l` px into the turn runs right and rises by at least
/// [`TIP_TURN_MIN_RISE_DEG`], the piece out (up to `l` px, at least 2) runs up and left, and
/// the turn is at least [`TIP_TURN_MIN_DEG`]. The sharpest such index, its turn and span.
fn find_tip_turn(p: &[[i32; 2]], l: usize, lo: usize, serif: usize) -> Option<(usize, f64, usize)> {
    let n = p.len();
    let min_rise = TIP_TURN_MIN_RISE_DEG.to_radians().tan();
    let mut best: Option<(usize, f64, usize)> = None;
    let from = lo.max(l).max(n.saturating_sub(serif));
    for i in from..n.saturating_sub(2) {
        let (a, b, c) = (p[i - l], p[i], p[(i + l).min(n - 1)]);
        let (ix, iy) = ((b[0] - a[0]) as f64, (b[1] - a[1]) as f64);
        let (ox, oy) = ((c[0] - b[0]) as f64, (c[1] - b[1]) as f64);
        if !(ix > 0.0 && -iy >= min_rise * ix && ox < 0.0 && oy < 0.0) {
            continue;
        }
        let t = turn_deg(a, b, c);
        if t >= TIP_TURN_MIN_DEG && best.is_none_or(|x| t > x.1) {
            best = Some((i, t, l));
        }
    }
    best
}

/// Turn (degrees, over the rounded corner's span) above which a flat piece running left into
/// a steeper one running down is split at a corner ([`left_then_down`]), below
/// [`ROUNDED_CORNER_TURN_DEG`]: 斤's first 撇 meets its 竖撇 (昕 所 斬) and 厂's 撇 starts
/// under its 横 (循 厚 底) at a turn the skeleton rounds to 50–60°. Measured on the unseen
/// tuning split (count_exact, characters of 7019, as drawn / 2 px thicker) at 35 / 40 / 45 /
/// 50 / 55°: −35 / −8 / +17 / +16 / +14 as drawn, +16 / +16 at 45 / 50° 2 px thicker; 50° lost
/// the fewest (12 as drawn, 10 thicker). Below 45° 匠's 匚 and 圻's 斤 split in the wrong place.
pub const LEFT_THEN_DOWN_TURN_DEG: f64 = 50.0;

/// Steepest slope (|dy| / −dx) of the piece into the corner that [`left_then_down`] reads as
/// running left flat: about 35° off the horizontal.
const LEFT_FLAT_MAX_SLOPE: f64 = 0.7;

/// Largest lean to the right (dx / dy) of the piece out of the corner that [`left_then_down`]
/// reads as running down: about 20° right of vertical (a 撇点's 点 runs further right).
const DOWN_MAX_RIGHT_LEAN: f64 = 0.36;

/// Whether the chain `a` → `b` → `c` (work px, y down) runs flat to the left into `b` (within
/// [`LEFT_FLAT_MAX_SLOPE`]) and leaves it downwards (leaning right at most
/// [`DOWN_MAX_RIGHT_LEAN`], to the left by any amount), turning counter-clockwise on screen: a
/// 撇 flattens as it runs on and never steepens. With the caller's turn over
/// [`LEFT_THEN_DOWN_TURN_DEG`] the piece out leaves at least 15° below the horizontal and the
/// turn is always counter-clockwise; the test of the turn's sense keeps this function exact on
/// its own (a flattening turn, clockwise, is no such corner).
fn left_then_down(a: [i32; 2], b: [i32; 2], c: [i32; 2]) -> bool {
    let into = [(b[0] - a[0]) as f64, (b[1] - a[1]) as f64];
    let out = [(c[0] - b[0]) as f64, (c[1] - b[1]) as f64];
    let flat_left = into[0] < 0.0 && into[1].abs() <= LEFT_FLAT_MAX_SLOPE * -into[0];
    let down = out[1] > 0.0 && out[0] <= DOWN_MAX_RIGHT_LEAN * out[1];
    flat_left && down && into[0] * out[1] - into[1] * out[0] < 0.0
}

/// Whether the rounded corner found at `i` over `span` px of the chain `p` was found by
/// [`left_then_down`] (either way along the chain) rather than by [`down_then_left`].
fn left_then_down_at(p: &[[i32; 2]], i: usize, span: usize) -> bool {
    match (i.checked_sub(span).and_then(|k| p.get(k)), p.get(i), p.get(i + span)) {
        (Some(&a), Some(&b), Some(&c)) => left_then_down(a, b, c) || left_then_down(c, b, a),
        _ => true,
    }
}

fn refine_corner(p: &[[i32; 2]], i: usize, l: usize) -> usize {
    let lo = i.saturating_sub(l);
    let hi = (i + l).min(p.len() - 1);
    let (a, b) = (p[lo], p[hi]);
    let (dx, dy) = ((b[0] - a[0]) as f64, (b[1] - a[1]) as f64);
    let norm = (dx * dx + dy * dy).sqrt().max(1e-9);
    let mut best = (i, -1.0);
    for (k, q) in p.iter().enumerate().take(hi).skip(lo + 1) {
        let d = ((q[0] - a[0]) as f64 * dy - (q[1] - a[1]) as f64 * dx).abs() / norm;
        if d > best.1 {
            best = (k, d);
        }
    }
    best.0.clamp(1, p.len() - 2)
}

/// The element a full sort of the half widths `dist[i]` (as f64) of the pixels `on` would put
/// in the middle (the order is total); None for no pixel.
pub(crate) fn median_radius_of(on: &[usize], dist: &[f32]) -> Option<f64> {
    let mut radii: Vec<f64> = on.iter().map(|&i| dist[i] as f64).collect();
    let mid = radii.len() / 2;
    if radii.is_empty() { None } else { Some(*radii.select_nth_unstable_by(mid, f64::total_cmp).1) }
}

/// A cosine a little above cos([`CORNER_TURN_DEG`]): a turn whose cosine is above it is
/// certainly under [`CORNER_TURN_DEG`] as [`turn_deg`] computes it (the margin, 1e-9, is far
/// larger than the rounding of `acos` and the conversion to degrees).
const CORNER_COS_BOUND: f64 = 0.642_787_609_686_539_3 + 1e-9;

/// A square cosine a little above [`CORNER_COS_BOUND`]² (0.413 175 91…): margin 4 · 10⁻⁶.
const CORNER_COS2_BOUND: f64 = 0.413_18;

/// A square cosine a little above cos²([`ROUNDED_CORNER_TURN_DEG`]) = 0.25: margin 4 · 10⁻⁶.
const ROUNDED_COS2_BOUND: f64 = 0.250_004;

/// Whether the turn at `b` between `a→b` and `b→c` is certainly under the angle whose square
/// cosine is a little below `cos2_bound` ([`CORNER_COS2_BOUND`]: [`CORNER_TURN_DEG`], so
/// [`may_turn_more`] is false; [`ROUNDED_COS2_BOUND`]: [`ROUNDED_CORNER_TURN_DEG`], so
/// [`turn_deg`] is at most that), from integers without a square root: u·v > 0 and
/// (u·v)² > `cos2_bound` · |u|² · |v|² (exact products: the coordinates are small; the margin
/// is far larger than the rounding of [`may_turn_more`] and [`turn_deg`]). False says nothing.
fn surely_turns_less(a: [i32; 2], b: [i32; 2], c: [i32; 2], cos2_bound: f64) -> bool {
    let u = [(b[0] - a[0]) as i64, (b[1] - a[1]) as i64];
    let v = [(c[0] - b[0]) as i64, (c[1] - b[1]) as i64];
    let dot = u[0] * v[0] + u[1] * v[1];
    let (nu2, nv2) = (u[0] * u[0] + u[1] * u[1], v[0] * v[0] + v[1] * v[1]);
    dot > 0 && (dot * dot) as f64 > cos2_bound * (nu2 * nv2) as f64
}

/// Whether the turn at `b` between `a→b` and `b→c` may exceed the angle whose cosine is
/// `cos_bound` (false: it certainly does not), without the arc cosine of [`turn_deg`].
fn may_turn_more(a: [i32; 2], b: [i32; 2], c: [i32; 2], cos_bound: f64) -> bool {
    let u = [(b[0] - a[0]) as f64, (b[1] - a[1]) as f64];
    let v = [(c[0] - b[0]) as f64, (c[1] - b[1]) as f64];
    let nu = (u[0] * u[0] + u[1] * u[1]).sqrt();
    let nv = (v[0] * v[0] + v[1] * v[1]).sqrt();
    // A zero vector is a turn of 0.
    nu != 0.0 && nv != 0.0 && (u[0] * v[0] + u[1] * v[1]) / (nu * nv) <= cos_bound
}

/// Turn angle at `b` between `a→b` and `b→c`, degrees (0 = straight on).
pub fn turn_deg(a: [i32; 2], b: [i32; 2], c: [i32; 2]) -> f64 {
    let u = [(b[0] - a[0]) as f64, (b[1] - a[1]) as f64];
    let v = [(c[0] - b[0]) as f64, (c[1] - b[1]) as f64];
    angle_between(u, v)
}

/// Angle between two vectors, degrees in [0, 180].
pub fn angle_between(u: [f64; 2], v: [f64; 2]) -> f64 {
    let nu = (u[0] * u[0] + u[1] * u[1]).sqrt();
    let nv = (v[0] * v[0] + v[1] * v[1]).sqrt();
    if nu == 0.0 || nv == 0.0 {
        return 0.0;
    }
    ((u[0] * v[0] + u[1] * v[1]) / (nu * nv)).clamp(-1.0, 1.0).acos().to_degrees()
}

fn make_node(kind: NodeKind, pixels: Vec<[i32; 2]>, dist: &[f32], w: usize) -> Node {
    let r = pixels.iter().map(|&p| at(dist, w, p)).fold(0.0, f64::max);
    make_node_r(kind, pixels, r)
}

fn make_node_r(kind: NodeKind, pixels: Vec<[i32; 2]>, radius: f64) -> Node {
    let n = pixels.len().max(1) as f64;
    let centre = [
        pixels.iter().map(|p| p[0] as f64).sum::<f64>() / n,
        pixels.iter().map(|p| p[1] as f64).sum::<f64>() / n,
    ];
    Node { kind, pixels, centre, radius, edges: Vec::new(), alive: true }
}

#[cfg(test)]
impl SkeletonGraph {
    /// The straightforward construction the fast [`SkeletonGraph::raw`] must match: dense
    /// per-pixel tables, neighbours by bounds-checked lookups.
    fn raw_reference(skel: &Bitmap, dist: &[f32], on: &[usize]) -> Self {
        let (w, h) = (skel.width, skel.height);
        let idx = |p: [i32; 2]| p[1] as usize * w + p[0] as usize;
        let neigh = |p: [i32; 2]| {
            NEIGHBOURS.iter().map(move |&(dx, dy)| [p[0] + dx, p[1] + dy]).filter(|q| skel.get(q[0], q[1]))
        };
        let at_index = |i: usize| [(i % w) as i32, (i / w) as i32];
        let mut deg = vec![0u8; w * h];
        for &i in on {
            deg[i] = neigh(at_index(i)).count() as u8;
        }
        // Node id of each pixel (u32: half the memory to clear per glyph), NONE if none.
        const NONE: u32 = u32::MAX;
        let mut node_of = vec![NONE; w * h];
        let mut g = SkeletonGraph::default();
        // Junction clusters and ends.
        for &i in on {
            let p = at_index(i);
            if skel.data[idx(p)] == 0 || node_of[idx(p)] != NONE {
                continue;
            }
            let d = deg[idx(p)];
            if d == 2 {
                continue;
            }
            let id = g.nodes.len();
            let mut pixels = vec![p];
            node_of[idx(p)] = id as u32;
            let kind = match d {
                0 => NodeKind::Isolated,
                1 => NodeKind::End,
                _ => {
                    let mut k = 0;
                    while k < pixels.len() {
                        let q = pixels[k];
                        for r in neigh(q) {
                            if deg[idx(r)] >= 3 && node_of[idx(r)] == NONE {
                                node_of[idx(r)] = id as u32;
                                pixels.push(r);
                            }
                        }
                        k += 1;
                    }
                    NodeKind::Junction
                }
            };
            g.nodes.push(make_node(kind, pixels, dist, w));
        }
        // Chains.
        let mut visited = vec![false; w * h];
        let mut direct: Vec<(usize, usize)> = Vec::new();
        for n in 0..g.nodes.len() {
            let pix = g.nodes[n].pixels.clone();
            for q in pix {
                for r in neigh(q).collect::<Vec<_>>() {
                    let rn = node_of[idx(r)];
                    if rn == n as u32 {
                        continue;
                    }
                    if rn != NONE {
                        let key = (idx(q).min(idx(r)), idx(q).max(idx(r)));
                        if !direct.contains(&key) {
                            direct.push(key);
                            g.add_edge(n, rn as usize, vec![q, r]);
                        }
                        continue;
                    }
                    if visited[idx(r)] {
                        continue;
                    }
                    let mut chain = vec![q, r];
                    visited[idx(r)] = true;
                    let (mut prev, mut cur) = (q, r);
                    let end = loop {
                        let next = neigh(cur)
                            .find(|&s| s != prev && s != q && (node_of[idx(s)] != NONE || !visited[idx(s)]));
                        match next {
                            None => break None,
                            Some(s) => {
                                chain.push(s);
                                if node_of[idx(s)] != NONE {
                                    break Some(node_of[idx(s)] as usize);
                                }
                                visited[idx(s)] = true;
                                prev = cur;
                                cur = s;
                            }
                        }
                    };
                    match end {
                        Some(m) => g.add_edge(n, m, chain),
                        // A chain that runs back to its own start cluster through `q`.
                        None => g.add_edge(n, n, chain),
                    };
                }
            }
        }
        // Closed rings without any node: start a corner node at their first pixel.
        for &i in on {
            let p = at_index(i);
            if skel.data[idx(p)] == 0 || visited[idx(p)] || node_of[idx(p)] != NONE {
                continue;
            }
            let id = g.nodes.len();
            node_of[idx(p)] = id as u32;
            g.nodes.push(make_node(NodeKind::Corner, vec![p], dist, w));
            let mut chain = vec![p];
            let (mut prev, mut cur) = (p, p);
            while let Some(s) = neigh(cur).find(|&s| s != prev && !visited[idx(s)] && s != p) {
                visited[idx(s)] = true;
                chain.push(s);
                prev = cur;
                cur = s;
            }
            chain.push(p);
            visited[idx(p)] = true;
            g.add_edge(id, id, chain);
        }
        g
    }
}

#[cfg(test)]
mod speed_tests {
    use super::*;

    fn describe(g: &SkeletonGraph) -> String {
        format!("{:?}\n{:?}", g.nodes, g.edges)
    }

    /// Random thick strokes, rectangles (rings after thinning) and pixels on the border.
    fn random_skeleton(rng: &mut fastrand::Rng) -> (Bitmap, Vec<f32>) {
        let (w, h) = (rng.usize(8..90), rng.usize(8..90));
        let mut b = Bitmap::new(w, h);
        for _ in 0..rng.usize(1..6) {
            let (x0, y0) = (rng.f64() * w as f64, rng.f64() * h as f64);
            let (x1, y1) = (rng.f64() * w as f64, rng.f64() * h as f64);
            let r = rng.f64() * 4.0 + 0.5;
            let ring = rng.u8(..4) == 0;
            for y in 0..h {
                for x in 0..w {
                    let (px, py) = (x as f64, y as f64);
                    let on = if ring {
                        let inside = |m: f64| {
                            px >= x0.min(x1) - m
                                && px <= x0.max(x1) + m
                                && py >= y0.min(y1) - m
                                && py <= y0.max(y1) + m
                        };
                        inside(r) && !inside(-r)
                    } else {
                        let (dx, dy) = (x1 - x0, y1 - y0);
                        let t = (((px - x0) * dx + (py - y0) * dy) / (dx * dx + dy * dy).max(1e-9))
                            .clamp(0.0, 1.0);
                        (px - x0 - t * dx).hypot(py - y0 - t * dy) <= r
                    };
                    if on {
                        b.set(x, y, true);
                    }
                }
            }
        }
        let dist = crate::glyph::distance_transform(&b);
        let mut skel = crate::glyph::thin(&b);
        // Lone pixels and pixels on the frame.
        for _ in 0..rng.usize(0..4) {
            let (x, y) = (rng.usize(0..w), rng.usize(0..h));
            let (x, y) = match rng.u8(..3) {
                0 => (0, y),
                1 => (x, h - 1),
                _ => (x, y),
            };
            skel.set(x, y, true);
        }
        (skel, dist)
    }

    #[test]
    fn raw_graph_matches_the_reference() {
        let mut rng = fastrand::Rng::with_seed(17);
        let mut kinds = [0usize; 4];
        for k in 0..400 {
            let (skel, dist) = random_skeleton(&mut rng);
            let on = skel.ink_indices();
            let fast = SkeletonGraph::raw(&skel, &dist, &on);
            let slow = SkeletonGraph::raw_reference(&skel, &dist, &on);
            assert_eq!(describe(&fast), describe(&slow), "shape {k}");
            for n in &fast.nodes {
                kinds[n.kind as usize] += 1;
            }
        }
        // Ends, junctions, ring corners and lone pixels were all seen.
        assert!(kinds.iter().all(|&c| c > 0), "{kinds:?}");
    }

    /// An 8-connected chain: `arm` px right along y = 0, a quarter circle of `radius` px turning
    /// down, then `arm` px down (work px, y down; consecutive duplicates dropped).
    fn rounded_l(arm: i32, radius: f64) -> Vec<[i32; 2]> {
        let mut p: Vec<[i32; 2]> = (0..arm).map(|x| [x, 0]).collect();
        let steps = (radius * 4.0) as i32;
        for k in 0..=steps {
            let a = std::f64::consts::FRAC_PI_2 * k as f64 / steps as f64;
            let q = [arm + (radius * a.sin()).round() as i32, (radius * (1.0 - a.cos())).round() as i32];
            if p.last() != Some(&q) {
                p.push(q);
            }
        }
        let [x, y] = *p.last().unwrap();
        p.extend((1..=arm).map(|k| [x, y + k]));
        p
    }

    #[test]
    fn a_rounded_corner_is_found_over_the_wider_span_only_when_no_sharp_one_is() {
        // Radius 6: over 4 px either side the chain turns about 40° (under 50°), over 8 px
        // about 80° (over 60°): a rounded corner, found over the wider span near the arc's middle.
        let p = rounded_l(20, 6.0);
        let (i, t, span) = find_corner(&p, 4, 4, 4).expect("a rounded corner");
        assert_eq!(span, 8, "{t}");
        assert!(t > ROUNDED_CORNER_TURN_DEG, "{t}");
        assert!((p[i][0] - 24).abs() <= 2 && (p[i][1] - 2).abs() <= 2, "{:?}", p[i]);
        // A sharp corner (radius 1) turns over 50° over the short span: found there.
        let sharp = rounded_l(20, 1.0);
        assert_eq!(find_corner(&sharp, 4, 4, 4).map(|c| c.2), Some(4));
        // A wide bend (radius 30) is no corner over either span.
        assert_eq!(find_corner(&rounded_l(20, 30.0), 4, 4, 4), None);
        // Too short to keep the wider span clear of the ends: no rounded corner.
        assert_eq!(find_corner(&rounded_l(3, 6.0), 4, 4, 4), None);
    }

    /// A chain (work px, y down): `arm` px from `start` heading `deg` degrees (0 = right, 90 =
    /// down), an arc of `radius` px turning `turn` degrees (positive: clockwise on screen), then
    /// `arm` px on; consecutive duplicates dropped.
    fn bent_chain(start: [f64; 2], deg: f64, arm: usize, radius: f64, turn: f64) -> Vec<[i32; 2]> {
        let mut pts: Vec<[i32; 2]> = Vec::new();
        let (mut x, mut y, mut h) = (start[0], start[1], deg.to_radians());
        let arc_steps = (radius * turn.abs().to_radians() * 4.0).ceil() as usize;
        let step = 0.25;
        let mut push = |x: f64, y: f64| {
            let q = [x.round() as i32, y.round() as i32];
            if pts.last() != Some(&q) {
                pts.push(q);
            }
        };
        for _ in 0..arm * 4 {
            push(x, y);
            (x, y) = (x + step * h.cos(), y + step * h.sin());
        }
        for _ in 0..arc_steps {
            push(x, y);
            h += turn.to_radians() / arc_steps as f64;
            (x, y) = (x + step * h.cos(), y + step * h.sin());
        }
        for _ in 0..arm * 4 {
            push(x, y);
            (x, y) = (x + step * h.cos(), y + step * h.sin());
        }
        pts
    }

    #[test]
    fn left_then_down_reads_a_flat_piece_left_turning_down_counter_clockwise() {
        // Flat left, then straight down or down-left: yes.
        assert!(left_then_down([20, 0], [10, 0], [10, 10]));
        assert!(left_then_down([20, 0], [10, 0], [0, 10]));
        // Left dipping, then flatter (a 撇 flattening: clockwise): no.
        assert!(!left_then_down([20, -5], [10, 0], [0, 1]));
        // Running right in, too steep in, or leaving down to the right (a 撇点's 点): no.
        assert!(!left_then_down([0, 0], [10, 0], [10, 10]));
        assert!(!left_then_down([20, -10], [10, 0], [10, 10]));
        assert!(!left_then_down([20, 0], [10, 0], [20, 10]));
    }

    #[test]
    fn down_then_left_reads_a_piece_down_turning_flat_left_clockwise() {
        // Straight down (or leaning a little), then flat left or falling a little: yes.
        assert!(down_then_left([10, 0], [10, 10], [0, 10]));
        assert!(down_then_left([12, 0], [10, 10], [0, 13]));
        assert!(down_then_left([10, 0], [10, 10], [0, 9]));
        // A hook rises to the left, a 竖撇 leaves steeply down-left: no.
        assert!(!down_then_left([10, 0], [10, 10], [0, 5]));
        assert!(!down_then_left([10, 0], [10, 10], [5, 20]));
        // Leaving to the right (竖折, 竖弯), or running in slanted (a 撇's head): no.
        assert!(!down_then_left([10, 0], [10, 10], [20, 10]));
        assert!(!down_then_left([0, 0], [10, 10], [0, 10]));
        // Running up into the corner: no.
        assert!(!down_then_left([10, 20], [10, 10], [0, 10]));
    }

    #[test]
    fn a_piece_down_rounded_into_a_flat_one_left_is_a_corner_from_50_degrees() {
        // 口's bottom-right corner on thick ink: the 横折's 竖 rounded 57° clockwise into the
        // bottom 横 read backwards, falling leftwards: under 50° over the short span, under
        // 60° over the wide one, but no stroke turns so: split, whichever way the chain runs.
        let p = bent_chain([10.0, 0.0], 90.0, 24, 9.0, 57.0);
        let (_, t, span) = find_corner(&p, 4, 4, 4).expect("a down-then-left corner");
        assert!(span == 8 && t > DOWN_THEN_LEFT_TURN_DEG && t < ROUNDED_CORNER_TURN_DEG, "{t} {span}");
        let rev: Vec<[i32; 2]> = p.iter().rev().copied().collect();
        let (_, t, span) = find_corner(&rev, 4, 4, 4).expect("the same corner read backwards");
        assert!(span == 8 && t > DOWN_THEN_LEFT_TURN_DEG && t < ROUNDED_CORNER_TURN_DEG, "{t} {span}");
        // The same turn counter-clockwise (a 竖弯 rounded off to the right) is no corner.
        let shu_wan = bent_chain([10.0, 0.0], 90.0, 24, 9.0, -57.0);
        assert_ne!(find_corner(&shu_wan, 4, 4, 4).map(|c| c.2), Some(8));
        // Nor a 撇 whose head runs 25° off vertical and flattens to the left.
        let pie = bent_chain([10.0, 0.0], 115.0, 24, 9.0, 57.0);
        assert_ne!(find_corner(&pie, 4, 4, 4).map(|c| c.2), Some(8));
    }

    #[test]
    fn a_flat_piece_running_left_into_a_steeper_one_is_a_rounded_corner_from_50_degrees() {
        // 斤's top: a flat 撇 running left, rounded 55° counter-clockwise into a steeper piece
        // running down-left: under 50° over the short span, under 60° over the wide one, but
        // no stroke steepens so: split, whichever way the chain runs.
        let p = bent_chain([60.0, 10.0], 170.0, 24, 9.0, -57.0);
        let (_, t, span) = find_corner(&p, 4, 4, 4).expect("a left-then-down corner");
        assert!(span == 8 && t > LEFT_THEN_DOWN_TURN_DEG && t < ROUNDED_CORNER_TURN_DEG, "{t} {span}");
        let rev: Vec<[i32; 2]> = p.iter().rev().copied().collect();
        let (_, t, span) = find_corner(&rev, 4, 4, 4).expect("the same corner read backwards");
        assert!(span == 8 && t > LEFT_THEN_DOWN_TURN_DEG && t < ROUNDED_CORNER_TURN_DEG, "{t} {span}");
        // The same turn clockwise (a 撇 that flattens, or a 横折 rounded off) is no corner.
        // (Only the wide span's rules are read here: pixel rounding may still pass the short one.)
        let flattening = bent_chain([60.0, 10.0], 125.0, 24, 9.0, 57.0);
        assert_ne!(find_corner(&flattening, 4, 4, 4).map(|c| c.2), Some(8));
        let heng_zhe = bent_chain([0.0, 10.0], 10.0, 24, 9.0, 57.0);
        assert_ne!(find_corner(&heng_zhe, 4, 4, 4).map(|c| c.2), Some(8));
    }

    #[test]
    fn rounded_corner_pre_check_skips_only_turns_under_the_limit() {
        const { assert!(ROUNDED_COS2_BOUND > 0.25 + 3e-6) };
        // Every integer turn over arms of up to 16 px (the widest span, 2 · 8): when the
        // pre-check skips a turn, turn_deg does not exceed the rounded-corner limit.
        let r = 16;
        for ux in -r..=r {
            for uy in -r..=r {
                for vx in -r..=r {
                    for vy in -r..=r {
                        let (a, b, c) = ([0, 0], [ux, uy], [ux + vx, uy + vy]);
                        if surely_turns_less(a, b, c, ROUNDED_COS2_BOUND) {
                            assert!(turn_deg(a, b, c) <= ROUNDED_CORNER_TURN_DEG, "{a:?} {b:?} {c:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_junction_left_bare_by_the_ring_cut_is_a_dot() {
        // A blob (爫's middle 点) thinned to two tiny loops on one junction: both are cut, and
        // the junction stays as a lone dot at the pixel nearest its centre.
        let node = |kind, pixels: Vec<[i32; 2]>, centre, edges| Node {
            kind,
            pixels,
            centre,
            radius: 4.0,
            edges,
            alive: true,
        };
        let ring = |pixels| Edge { a: 0, b: 0, pixels, alive: true };
        let mut g = SkeletonGraph {
            nodes: vec![node(
                NodeKind::Junction,
                vec![[10, 10], [11, 10], [11, 11]],
                [11.0, 10.6],
                vec![0, 1],
            )],
            edges: vec![ring(vec![[10, 10], [10, 9], [11, 10]]), ring(vec![[11, 11], [12, 12], [11, 10]])],
            median_radius: 4.0,
            work_width: 32,
            pen_radius: 4.0,
            ..SkeletonGraph::default()
        };
        let mut log = Vec::new();
        assert!(g.cut_rings(&mut log));
        assert_eq!(g.nodes[0].kind, NodeKind::Isolated);
        assert_eq!(g.nodes[0].pixels, vec![[11, 11]]);
        assert!(log.iter().any(|d| d.rule == "ring_dot"));
    }

    #[test]
    fn corner_cosine_bound_matches_the_angle() {
        assert!((CORNER_COS_BOUND - 1e-9 - CORNER_TURN_DEG.to_radians().cos()).abs() < 1e-15);
        const { assert!(CORNER_COS2_BOUND > CORNER_COS_BOUND * CORNER_COS_BOUND + 3e-6) };
        // Every integer turn in a 17×17 neighbourhood: when the bound says no, turn_deg agrees.
        let r = 8;
        for ux in -r..=r {
            for uy in -r..=r {
                for vx in -r..=r {
                    for vy in -r..=r {
                        let (a, b, c) = ([0, 0], [ux, uy], [ux + vx, uy + vy]);
                        if !may_turn_more(a, b, c, CORNER_COS_BOUND) {
                            assert!(turn_deg(a, b, c) <= CORNER_TURN_DEG, "{a:?} {b:?} {c:?}");
                        }
                        // The integer pre-check only ever skips what may_turn_more rules out.
                        if surely_turns_less(a, b, c, CORNER_COS2_BOUND) {
                            assert!(!may_turn_more(a, b, c, CORNER_COS_BOUND), "{a:?} {b:?} {c:?}");
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
pub(super) mod width_tests {
    use super::*;

    /// A brush stroke: a segment from `a` to `b` whose half width runs from `ra` to `rb`, px.
    pub(in crate::strokes) type Piece = ([f64; 2], [f64; 2], f64, f64);

    /// The glyph of `pieces` (union of their discs) made `extra` px thicker on each side, as
    /// `scribe bench strokes --weight-px` does: every disc grows by `extra`. 256 × 256 px.
    pub(in crate::strokes) fn glyph(pieces: &[Piece], extra: f64) -> Bitmap {
        let mut b = Bitmap::new(256, 256);
        for y in 0..256 {
            for x in 0..256 {
                let p = [x as f64, y as f64];
                let on = pieces.iter().any(|&(a, c, ra, rc)| {
                    let (dx, dy) = (c[0] - a[0], c[1] - a[1]);
                    // Nearest disc: sample the segment finely (the test needs no exact geometry).
                    (0..=200).any(|k| {
                        let t = k as f64 / 200.0;
                        let q = [a[0] + t * dx, a[1] + t * dy];
                        (p[0] - q[0]).hypot(p[1] - q[1]) <= ra + t * (rc - ra) + extra
                    })
                });
                if on {
                    b.set(x, y, true);
                }
            }
        }
        b
    }

    /// The skeleton graph of [`glyph`]`(pieces, extra)` with the default configuration, and its log.
    pub(in crate::strokes) fn graph_of(pieces: &[Piece], extra: f64) -> (SkeletonGraph, Vec<Decision>) {
        let b = glyph(pieces, extra);
        let dist = crate::glyph::distance_transform(&b);
        let skel = crate::glyph::thin(&b);
        let mut log = Vec::new();
        let g = SkeletonGraph::build(&skel, &dist, &ExtractionConfig::default(), &mut log);
        (g, log)
    }

    /// (alive junctions' edge counts, alive end nodes).
    fn shape(g: &SkeletonGraph) -> (Vec<usize>, usize) {
        let alive = |k: NodeKind| g.nodes.iter().filter(move |n| n.alive && n.kind == k);
        (alive(NodeKind::Junction).map(|n| n.edges.len()).collect(), alive(NodeKind::End).count())
    }

    /// A 横 crossed by a 竖 whose top overshoots it (革's 廿), and a short 横 below: tapered
    /// brush ends.
    fn overshooting_t() -> Vec<Piece> {
        vec![
            ([150.0, 200.0], [200.0, 200.0], 3.0, 5.0),
            ([30.0, 120.0], [128.0, 120.0], 3.0, 6.0),
            ([128.0, 120.0], [226.0, 120.0], 6.0, 3.0),
            ([128.0, 90.0], [128.0, 106.0], 3.0, 6.0),
            ([128.0, 106.0], [128.0, 230.0], 6.0, 3.0),
        ]
    }

    /// The graph of `pieces` has `want` (junction degrees, edge count) at +0, +2 and +4 px.
    fn assert_shape_at_every_width(pieces: &[Piece], want: (Vec<usize>, usize)) {
        for extra in [0.0, 2.0, 4.0] {
            let (g, log) = graph_of(pieces, extra);
            assert_eq!(shape(&g), want, "+{extra} px: {:?}", log.iter().map(|d| &d.text).collect::<Vec<_>>());
        }
    }

    #[test]
    fn a_thick_overshoot_stays_a_stroke_end() {
        assert_shape_at_every_width(&overshooting_t(), (vec![4], 6));
    }

    /// Two diagonal strokes crossing (乂): thinning splits the crossing into two T-junctions,
    /// farther apart the thicker the strokes; they are merged into one at every width.
    #[test]
    fn a_thick_x_crossing_is_one_junction() {
        let x = vec![
            ([50.0, 50.0], [128.0, 128.0], 3.0, 5.0),
            ([128.0, 128.0], [206.0, 206.0], 5.0, 3.0),
            ([206.0, 50.0], [128.0, 128.0], 3.0, 5.0),
            ([128.0, 128.0], [50.0, 206.0], 5.0, 3.0),
        ];
        assert_shape_at_every_width(&x, (vec![4], 4));
    }

    #[test]
    fn a_thinner_pen_keeps_the_usual_pen_radius() {
        let (usual, _) = graph_of(&overshooting_t(), 0.0);
        let (thin, _) = graph_of(&overshooting_t(), -1.5);
        assert!(
            thin.excess_radius < usual.excess_radius - 1.0,
            "{} {}",
            usual.excess_radius,
            thin.excess_radius
        );
        assert!(thin.median_radius < usual.median_radius - 1.0);
        assert!((thin.pen_radius - usual.pen_radius).abs() < 1.0, "{} {}", usual.pen_radius, thin.pen_radius);
        assert!(usual.pen_radius >= usual.median_radius);
    }

    #[test]
    fn the_excess_follows_the_added_width() {
        let (thin, _) = graph_of(&overshooting_t(), 0.0);
        let (thick, log) = graph_of(&overshooting_t(), 4.0);
        assert!(thin.excess_radius < 1.5, "{}", thin.excess_radius);
        assert!(
            (thick.excess_radius - thin.excess_radius - 4.0).abs() < 1.5,
            "{} {}",
            thin.excess_radius,
            thick.excess_radius
        );
        assert!(log.iter().any(|d| d.rule == "width_excess"));
    }
}

#[cfg(test)]
mod dissolve_tests {
    use super::*;

    /// The joined chain as `dissolve` built it before it was built in one vector: both edges
    /// oriented by copies, the bridge through the node centre, then `dedup`.
    fn old_join(g: &SkeletonGraph, n: usize) -> Vec<[i32; 2]> {
        let (e1, e2) = (g.nodes[n].edges[0], g.nodes[n].edges[1]);
        let a = g.other(e1, n);
        let mut p1 = g.oriented(e1, a);
        let p2 = g.oriented(e2, n);
        let c = g.nodes[n].centre;
        let ci = [c[0].round() as i32, c[1].round() as i32];
        if let (Some(&last), Some(&first)) = (p1.last(), p2.first()) {
            let mut bridge = line_steps(last, ci);
            bridge.extend(line_steps(ci, first));
            bridge.pop();
            p1.extend(bridge.into_iter().filter(|&q| q != last));
        }
        p1.extend(p2);
        p1.dedup();
        p1
    }

    /// A random walk of `len` 8-neighbour steps from `p`.
    fn walk(rng: &mut fastrand::Rng, mut p: [i32; 2], len: usize) -> Vec<[i32; 2]> {
        let mut out = vec![p];
        for _ in 0..len {
            let (dx, dy) = NEIGHBOURS[rng.usize(..8)];
            p = [p[0] + dx, p[1] + dy];
            out.push(p);
        }
        out
    }

    /// Both edges stored either way round, the node centre off their ends: the same chain.
    #[test]
    fn dissolve_joins_as_the_copying_version_did() {
        let mut rng = fastrand::Rng::with_seed(0xd155);
        for case in 0..400 {
            let mut g = SkeletonGraph::default();
            let mid = [rng.i32(20..40), rng.i32(20..40)];
            let (la, lb) = (rng.usize(1..12), rng.usize(1..12));
            let (a_px, b_px) = (walk(&mut rng, mid, la), walk(&mut rng, mid, lb));
            let (a, b) = (*a_px.last().unwrap(), *b_px.last().unwrap());
            g.nodes.push(make_node_r(NodeKind::End, vec![a], 1.0));
            g.nodes.push(make_node_r(NodeKind::End, vec![b], 1.0));
            let mut centre = make_node_r(NodeKind::Corner, vec![mid], 1.0);
            centre.centre = [mid[0] as f64 + rng.f64() * 4.0 - 2.0, mid[1] as f64 + rng.f64() * 4.0 - 2.0];
            g.nodes.push(centre);
            // Edge 0 joins node 0 and the middle node, edge 1 the middle node and node 1, each
            // stored from either end.
            let mut e0: Vec<[i32; 2]> = a_px.iter().rev().copied().collect();
            let (mut from0, mut to0) = (0, 2);
            if rng.bool() {
                e0.reverse();
                (from0, to0) = (2, 0);
            }
            let mut e1 = b_px.clone();
            let (mut from1, mut to1) = (2, 1);
            if rng.bool() {
                e1.reverse();
                (from1, to1) = (1, 2);
            }
            g.add_edge(from0, to0, e0);
            g.add_edge(from1, to1, e1);
            if rng.bool() {
                g.nodes[2].edges.reverse();
            }
            let want = old_join(&g, 2);
            g.dissolve(2);
            let joined = g.edges.iter().rfind(|e| e.alive).expect("the joined edge");
            assert_eq!(joined.pixels, want, "case {case}");
        }
    }
}
