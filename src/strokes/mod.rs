//! Strokes from a skeleton: basic-stroke tracing with the direction vector (paper §III-A),
//! connection into strokes (§III-B), writing order, the decision log, operator edits, scoring.
//!
//! Pipeline of [`extract_image`]: [`crate::glyph::prepare`] (binary, skeleton, distance at work
//! size) → [`graph::SkeletonGraph`] (junction clusters merged, spurs pruned, small rings cut,
//! corners split) → [`trace::trace`] (basic strokes, D = (v, h) by Table I, computed as the step) →
//! [`connect::connect`] (折, hooks, dots; writing direction) → [`order::order`] (writing order)
//! → [`refine::refine`] (stroke ends moved to where a writer's centre line ends).
//! Every decision is recorded in [`Decision`]s. Output points are in the INPUT image's pixel
//! frame (x right, y down), one point per pixel or so, in writing direction.

pub mod connect;
pub mod decision;
pub mod degrade;
pub mod edit;
pub mod font;
pub mod graph;
pub mod neck;
pub mod order;
pub mod reference;
pub mod refine;
pub mod score;
pub mod trace;

use std::path::Path;

use image::{DynamicImage, GrayImage};
use serde::{Deserialize, Serialize};

pub use decision::{Decision, Stage, Text};
pub use trace::{BasicStroke, StopReason};

use crate::glyph::{self, GlyphError, Similarity};
use crate::profile::ExtractionConfig;

/// Why a stroke extraction failed.
#[derive(Debug, thiserror::Error)]
pub enum ExtractError {
    /// The image could not be loaded or has no usable glyph.
    #[error(transparent)]
    Glyph(#[from] GlyphError),
    /// The glyph has ink but its skeleton gave no stroke.
    #[error("no stroke found in the glyph")]
    NoStrokes,
}

/// One basic stroke as used in a stroke: its id and whether it runs backwards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct BasicRef {
    /// Index into [`Extraction::basic_strokes`].
    pub basic: usize,
    /// Whether its traced pixels are used in reverse order.
    pub reversed: bool,
}

/// A stroke, as written: points in writing direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stroke {
    /// Centre line, input image px (x right, y down), about one point per pixel, pen-down first.
    pub points_px: Vec<[f64; 2]>,
    /// Local stroke width at each point, input image px.
    pub width_px: Vec<f64>,
    /// The basic strokes it is made of, in writing order (empty after some edits).
    pub basic: Vec<BasicRef>,
    /// Short description of its shape: `dot`, `line`, `折`, `钩`, `折钩`, `edited`.
    pub kind: String,
}

impl Stroke {
    /// Length along the centre line, image px.
    pub fn length_px(&self) -> f64 {
        polyline_length(&self.points_px)
    }
}

/// The result of an extraction, with everything the console shows about how it was reached.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Extraction {
    /// Input image width, px.
    pub image_width: u32,
    /// Input image height, px.
    pub image_height: u32,
    /// Strokes in writing order.
    pub strokes: Vec<Stroke>,
    /// The traced basic strokes (§III-A), in tracing order.
    pub basic_strokes: Vec<BasicStroke>,
    /// Every decision: tracing, connection, direction, order.
    pub decisions: Vec<Decision>,
    /// Maps work px (the binary and skeleton images) to input image px.
    pub image_from_work: Similarity,
    /// Ink bounding box in the input image, `[x0, y0, x1, y1]` px.
    pub ink_bbox_px: [u32; 4],
    /// Binary glyph at work size (ink black on white).
    #[serde(skip)]
    pub binary: Option<GrayImage>,
    /// Skeleton at work size (ink black on white).
    #[serde(skip)]
    pub skeleton: Option<GrayImage>,
}

impl Extraction {
    /// Bounding box of all stroke points, `[x_min, y_min, x_max, y_max]`, input image px.
    pub fn bbox_px(&self) -> [f64; 4] {
        let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        for p in self.strokes.iter().flat_map(|s| s.points_px.iter()) {
            b[0] = b[0].min(p[0]);
            b[1] = b[1].min(p[1]);
            b[2] = b[2].max(p[0]);
            b[3] = b[3].max(p[1]);
        }
        if !b[0].is_finite() {
            return [0.0; 4];
        }
        b
    }

    /// The `scribe extract --json` document, keys in this order: `image` (`width`, `height`),
    /// `strokes` (`points`, `width`), `basic_strokes`, `decisions`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self.json_doc()).unwrap_or(serde_json::Value::Null)
    }

    /// The `--json` text with the keys in the documented order.
    pub fn to_json_string(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string(&self.json_doc())
    }

    fn json_doc(&self) -> JsonDoc<'_> {
        JsonDoc {
            image: JsonImage { width: self.image_width, height: self.image_height },
            strokes: self
                .strokes
                .iter()
                .map(|s| JsonStroke { points: &s.points_px, width: &s.width_px })
                .collect(),
            basic_strokes: &self.basic_strokes,
            decisions: &self.decisions,
        }
    }
}

#[derive(Serialize)]
struct JsonImage {
    width: u32,
    height: u32,
}

#[derive(Serialize)]
struct JsonStroke<'a> {
    points: &'a [[f64; 2]],
    width: &'a [f64],
}

#[derive(Serialize)]
struct JsonDoc<'a> {
    image: JsonImage,
    strokes: Vec<JsonStroke<'a>>,
    basic_strokes: &'a [BasicStroke],
    decisions: &'a [Decision],
}

/// Extracts ordered, directed strokes from a glyph image (dark ink on a light background).
pub fn extract_image(img: &DynamicImage, cfg: &ExtractionConfig) -> Result<Extraction, ExtractError> {
    let g = glyph::prepare(img, cfg)?;
    extract_owned_glyph(g, cfg)
}

/// [`extract_glyph`] with the images, from a glyph it owns: the binary and skeleton images are
/// converted in place rather than copied.
pub fn extract_owned_glyph(g: glyph::Glyph, cfg: &ExtractionConfig) -> Result<Extraction, ExtractError> {
    let mut ex = extract_glyph(&g, cfg, false)?;
    ex.binary = Some(g.binary.into_gray());
    ex.skeleton = Some(g.skeleton.into_gray());
    Ok(ex)
}

/// Loads an image file (header checked first) and extracts its strokes.
pub fn extract_file(path: &Path, cfg: &ExtractionConfig) -> Result<Extraction, ExtractError> {
    let img = glyph::load_file(path, cfg.max_pixels)?;
    extract_image(&img, cfg)
}

/// Extraction from a prepared glyph; `images` keeps the binary and skeleton images.
pub fn extract_glyph(
    g: &glyph::Glyph,
    cfg: &ExtractionConfig,
    images: bool,
) -> Result<Extraction, ExtractError> {
    let mut decisions = vec![deskew_decision(g)];
    decisions.extend(smooth_decision(g));
    decisions.extend(pen_decision(g));
    let graph = build_graph(g, cfg, &mut decisions);
    // Tracing, connection and order run in the upright frame (their direction classes are
    // absolute); the points go back to the input image's frame at the end.
    let mut basics = trace::trace(&graph, &g.distance, &g.upright_from_work, &mut decisions);
    if basics.is_empty() {
        return Err(ExtractError::NoStrokes);
    }
    let strokes = connect::connect(&graph, &g.distance, &basics, cfg, &mut decisions);
    let strokes = order::order(strokes, &basics, cfg, &mut decisions);
    let mut strokes = refine::refine(strokes, &refine_input(g, &graph, &basics), &mut decisions);
    restore_pen_width(-2.0 * g.pen.grown_px() * g.upright_from_work.scale, &mut strokes, &mut basics);
    to_input_frame(&g.image_from_upright, &mut strokes, &mut basics, &mut decisions);
    Ok(Extraction {
        image_width: g.image_width,
        image_height: g.image_height,
        strokes,
        basic_strokes: basics,
        decisions,
        image_from_work: g.image_from_work,
        ink_bbox_px: g.ink_bbox_px,
        binary: images.then(|| g.binary.to_gray()),
        skeleton: images.then(|| g.skeleton.to_gray()),
    })
}

/// The skeleton graph of a prepared glyph ([`graph::SkeletonGraph::build_with_pen_median`],
/// given the pen rules' median skeleton radius when they measured one), told
/// whether the glyph's ink is thicker than the usual pen's ([`graph::SkeletonGraph::thick_ink`]:
/// its [`glyph::pen::PenWidth::excess_px`] at least [`trace::TAPER_MIN_EXCESS_FRAC`] of the work
/// size) and, if so, by how much it still is after the pen rules
/// ([`graph::SkeletonGraph::thick_excess`]), and how much narrower than the usual pen it still
/// is ([`graph::SkeletonGraph::width_deficit`]).
pub fn build_graph(
    g: &glyph::Glyph,
    cfg: &ExtractionConfig,
    log: &mut Vec<Decision>,
) -> graph::SkeletonGraph {
    let thick_ink = g.pen.excess_px() >= trace::TAPER_MIN_EXCESS_FRAC * cfg.work_size_px as f64;
    let left = if thick_ink { g.pen.excess_left_px() } else { 0.0 };
    let mut graph = graph::SkeletonGraph::build_with_pen_median(
        &g.skeleton,
        &g.skeleton_ink,
        &g.distance,
        [left, g.pen.eroded_px],
        g.skeleton_median_radius_px,
        cfg,
        log,
    );
    graph.thick_ink = thick_ink;
    // A dilated glyph's body may still be short of the usual pen: its mean half width's
    // shortfall left after the dilation.
    let body_short = if g.pen.dilated_px > 0.0 { (-g.pen.excess_left_px()).max(0.0) } else { 0.0 };
    graph.width_deficit = (graph.pen_radius - graph.median_radius).max(body_short);
    graph
}

/// What [`refine::refine`] needs from a prepared glyph and its traced graph (strokes in the
/// upright frame, as tracing gives them).
pub fn refine_input<'a>(
    g: &'a glyph::Glyph,
    graph: &'a graph::SkeletonGraph,
    basics: &'a [BasicStroke],
) -> refine::RefineInput<'a> {
    refine::RefineInput {
        binary: &g.binary,
        distance: &g.distance,
        frame_from_work: g.upright_from_work,
        graph,
        basics,
    }
}

/// The decision that records the glyph's estimated skew and the rotation undone.
pub fn deskew_decision(g: &glyph::Glyph) -> Decision {
    let d = g.deskew;
    let (rule, text) = if d.corrected_deg != 0.0 {
        (
            "deskew",
            crate::lazy_text!(
                "the glyph is turned {:.1}° {} (from its horizontal and vertical edges): set upright \
                 before thinning, points mapped back to the image",
                d.corrected_deg.abs(),
                if d.corrected_deg > 0.0 { "clockwise" } else { "counter-clockwise" }
            ),
        )
    } else {
        (
            "skew",
            crate::lazy_text!(
                "estimated skew {:+.1}° (from its horizontal and vertical edges): upright enough, not turned",
                d.skew.rotation_deg
            ),
        )
    };
    Decision::new(Stage::Prepare, rule, Vec::new(), text).angle(d.skew.rotation_deg)
}

/// The decision that records the smoothing of a small glyph's outline before thinning (none for
/// a glyph that was not smoothed, [`glyph::Glyph::smoothed_scale`] None); its `distance_px`
/// is the smoothing's standard deviation, input image px.
pub fn smooth_decision(g: &glyph::Glyph) -> Option<Decision> {
    let scale = g.smoothed_scale?;
    let [x0, y0, x1, y1] = g.ink_bbox_px;
    let side = (x1 - x0).max(y1 - y0);
    let (up, sigma) = (1.0 / scale, glyph::smooth::SMOOTH_SIGMA_PX);
    Some(
        Decision::new(
            Stage::Prepare,
            "smooth_small",
            Vec::new(),
            crate::lazy_text!(
                "the glyph is small (ink box {side} px, scaled up {up:.1}× to the work size): its outline was smoothed over σ {sigma:.1} input px before thinning, ink only taken off, so that the pixel steps do not thin to spurs and kinks and the gaps between strokes stay open"
            ),
        )
        .distance(sigma),
    )
}

/// The decision that records a thick pen's erosion or a thin pen's dilation before thinning
/// (none for the usual pen); its sentence gives work px, its `distance_px` the erosion or
/// dilation in input image px.
pub fn pen_decision(g: &glyph::Glyph) -> Option<Decision> {
    let p = g.pen;
    let (rule, done, by_px, kept) = if p.dilated_px > 0.0 {
        ("thin_pen", "dilated", p.dilated_px, "corners, hooks and widths")
    } else if p.eroded_px > 0.0 {
        ("thick_pen", "eroded", p.eroded_px, "junctions, corners and overshoots")
    } else {
        return None;
    };
    let thin = p.dilated_px > 0.0;
    let (end, low, excess) = (p.end_radius_px, p.low_radius_px, p.excess_px());
    let by_excess = if thin { p.dilated_by_excess } else { p.eroded_by_excess };
    // A thick pen's erosion is its excess width, or else its ends' excess (then said so); a
    // thin pen's dilation its body's shortfall (at least 1 px per 256 px), or else a fixed 1 px
    // per 256 px for a thin body on a heavy thinnest tenth.
    let how = match (thin, by_excess) {
        (false, false) => ", the ends' excess over the usual 3.5 px per 256 px of work size,",
        (true, true) => {
            ", 1 px per 256 px of work size (thin ends and a thin body on a heavy thinnest tenth),"
        }
        (true, false) => ", its body's shortfall rounded (at least 1 px per 256 px of work size),",
        _ => "",
    };
    let text = crate::lazy_text!(
        "the stroke ends are {end:.1} px half wide and the thinnest tenth of the skeleton {low:.1} px{}: \
         the ink was {done} by {by_px:.0} px{how} before thinning, so that {kept} thin as with the usual pen \
         (widths are reported for the ink as written)",
        pen_kind(thin, by_excess, excess)
    );
    Some(Decision::new(Stage::Prepare, rule, Vec::new(), text).distance(by_px * g.upright_from_work.scale))
}

/// The clause of [`pen_decision`]'s sentence that names the pen: thin by `excess_px` (work px,
/// negative) under the usual width for its skeleton, thick by `excess_px` over it, or thick at
/// its ends only.
fn pen_kind(thin: bool, by_excess: bool, excess_px: f64) -> String {
    if thin {
        format!(
            ", and the ink is {:.1} px narrower on each side than the usual pen's for a skeleton this long \
             with this many line ends (work px; a thin pen)",
            -excess_px
        )
    } else if by_excess {
        format!(
            ", and the ink is {excess_px:.1} px wider on each side than the usual pen's for a skeleton this long \
             with this many line ends (work px; a thick pen)"
        )
    } else {
        format!(
            " (work px; a thick pen at its ends, its body {excess_px:.1} px from the usual pen's for a skeleton this long)"
        )
    }
}

/// Adds `add_px` (input image px: twice the pen erosion, or minus twice the pen dilation) to
/// every stroke and basic-stroke width, which were measured on the eroded or dilated ink, so
/// that they are the ink's as written (never below 0); nothing for 0.
pub fn restore_pen_width(add_px: f64, strokes: &mut [Stroke], basics: &mut [BasicStroke]) {
    if add_px == 0.0 {
        return;
    }
    for w in strokes.iter_mut().flat_map(|s| s.width_px.iter_mut()) {
        *w = (*w + add_px).max(0.0);
    }
    for w in basics.iter_mut().flat_map(|b| b.width_px.iter_mut()) {
        *w = (*w + add_px).max(0.0);
    }
}

/// Maps every output point (strokes, basic strokes, decision locations) from the upright frame
/// to input image px by `image_from_upright`; nothing to do (and nothing done) for the identity.
pub fn to_input_frame(
    image_from_upright: &Similarity,
    strokes: &mut [Stroke],
    basics: &mut [BasicStroke],
    decisions: &mut [Decision],
) {
    if *image_from_upright == Similarity::IDENTITY {
        return;
    }
    let t = image_from_upright;
    for p in strokes.iter_mut().flat_map(|s| s.points_px.iter_mut()) {
        *p = t.apply(*p);
    }
    for p in basics.iter_mut().flat_map(|b| b.points_px.iter_mut()) {
        *p = t.apply(*p);
    }
    for p in decisions.iter_mut().filter_map(|d| d.at_px.as_mut()) {
        *p = t.apply(*p);
    }
}

/// Length of a polyline, in its own units.
pub fn polyline_length(p: &[[f64; 2]]) -> f64 {
    p.windows(2).map(|w| dist(w[0], w[1])).sum()
}

/// Euclidean distance.
#[inline]
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Resamples a polyline (with a value per point) to a spacing of about `step` along its length;
/// keeps both ends.
pub fn resample_step(p: &[[f64; 2]], vals: &[f64], step: f64) -> (Vec<[f64; 2]>, Vec<f64>) {
    if p.len() < 2 {
        return (p.to_vec(), vals.to_vec());
    }
    // The cumulative lengths; the last is the polyline's length (the same sums in the same
    // order as `polyline_length`).
    let mut cum = Vec::with_capacity(p.len());
    cum.push(0.0);
    let mut len = 0.0;
    for w in p.windows(2) {
        len += dist(w[0], w[1]);
        cum.push(len);
    }
    let n = ((len / step).round() as usize).max(1);
    crate::polyline::resample_arc(p, vals, &cum, n)
}

#[cfg(test)]
mod tests;
