//! Pen width: a glyph written (or scanned) with a thicker pen than the usual brush is eroded
//! back towards the usual width, one written with a thinner pen dilated back to it, and
//! thinned again, before the skeleton graph is built. Coordinates and lengths: work px.
//!
//! A glyph thickened by d px keeps its centre lines, but Zhang–Suen thinning of the wider ink
//! spreads junction clusters, cuts wide corners into diagonals and shortens overshoots against
//! the half widths; the graph's width-relative limits then prune, merge and split the wrong
//! places. Eroding by about d gives the thinning ink of the usual width again (where strokes
//! touched, they stay joined: that part is lost with the ink).

use super::{Bitmap, distance_transform, runs::Runs, thin::thin_with_ink};

/// Usual median half width at the skeleton's line ends, as a fraction of the work size: the
/// graph's [`crate::strokes::graph::END_RADIUS_FRAC`] (3.5 px at 256 px). The dilation of a thin
/// pen brings the ends back to it, and so does the erosion of a thick one whose body is about
/// the usual width ([`THICK_EXCESS_FRAC`]).
pub const USUAL_END_RADIUS_FRAC: f64 = crate::strokes::graph::END_RADIUS_FRAC;

/// The usual pen's mean half width (px at 256 px work size) for a skeleton of `L` px (at 256 px)
/// with `n` line ends: `c0 + c1 · ln L + c2 · ln n`, the mean half width being the mean of the
/// median line-end half width and the skeleton's 10th, 25th and 50th percentile half widths
/// ([`PenWidth::mean_radius_px`]). A glyph with more and longer strokes is written with a
/// thinner brush: least squares over the 640 glyphs of the 801's tuning split as drawn (every
/// 5th held out). What is left varies little from glyph to glyph (standard deviation 0.42 px on
/// the 801, 0.41 px on 8773 other characters, 0.43 px on the UKai font), and grows by the pen's
/// added width, per side: by 1.04, 2.03 and 2.99 px (medians) for the 801 drawn 1, 2 and 3 px
/// thicker.
pub const USUAL_MEAN_RADIUS_COEF: [f64; 3] = [14.06, -0.994, -0.864];

/// Median line-end half width (fraction of the work size; 5.5 px at 256 px) from which a glyph
/// counts as written with a thick pen. Reached by 5 % of the 801 reference glyphs as drawn and
/// by 99 % of them 3 px thicker per side.
pub const THICK_END_RADIUS_FRAC: f64 = 5.5 / 256.0;

/// The skeleton's 10th-percentile half width (fraction of the work size; 5.5 px at 256 px) a
/// thick pen also needs: a thickened glyph has no thin part left (brush tips, hair lines),
/// while a reference glyph with blunt ends still has. Both limits together hold for 1.6 % of
/// the glyphs as drawn and 99 % of the glyphs 3 px thicker.
pub const THICK_LOW_RADIUS_FRAC: f64 = 5.5 / 256.0;

/// A thick pen's glyph ([`THICK_END_RADIUS_FRAC`], [`THICK_LOW_RADIUS_FRAC`]) whose mean half
/// width exceeds the usual one for its skeleton ([`USUAL_MEAN_RADIUS_COEF`]) by at least this
/// much (fraction of the work size; 1.25 px at 256 px: three standard deviations of that excess
/// on the glyphs as drawn) is eroded by that excess, rounded; under it (blunt ends, no thin
/// part, but a body about as wide as usual for its skeleton) by the end radius's excess over
/// [`USUAL_END_RADIUS_FRAC`], floored. The excess reaches it for 5 of the 801 glyphs as drawn
/// (22 of the 8773 other characters), 30 % of them drawn 1 px thicker, 94 % 2 px thicker and
/// 99 % 3 px thicker. Measured (count_exact, against the end radius's excess plus 1 px for every
/// thick pen): +2 px 0.717 → 0.742, +3 px 0.629 → 0.637, +1 px 0.777 → 0.778.
pub const THICK_EXCESS_FRAC: f64 = 1.25 / 256.0;

/// Half width (px) the thinnest part of the skeleton keeps after the erosion (its 2nd-percentile
/// radius less the erosion), so that the erosion does not take strokes apart (the thinnest 2 %
/// of the skeleton may still lose pixels).
pub const KEEP_RADIUS_PX: f64 = 1.5;

/// A glyph whose median line-end half width is at least this far (fraction of the work size;
/// 1 px at 256 px) below the usual ([`USUAL_END_RADIUS_FRAC`]), and whose body is thin too
/// ([`THIN_LOW_RADIUS_FRAC`]), was written with a thinner pen: its ink is dilated before
/// thinning, by its body's shortfall under the usual pen ([`THIN_MIN_DILATION_FRAC`]; until
/// session 19 by the ends' deficit, rounded). Thin ink keeps its centre lines but its skeleton loses
/// the brush's entry and hook shapes and its widths tell a 提 or a thick end less well;
/// dilating it back gives about the opening of the glyph at the usual pen, so strokes that
/// were apart stay apart. 2 px thinner per side the 801's median end radius is 1.5 px (3.5 px
/// as drawn). Measured at −2 px (count_exact): 0.777 → 0.793 with this limit and the low-radius
/// one, 0.784 with a 1.5 px limit alone; dilating 0.5 px more than the deficit scored 0.773.
pub const THIN_END_DEFICIT_FRAC: f64 = 1.0 / 256.0;

/// The skeleton's 10th-percentile half width (fraction of the work size; 2.25 px at 256 px) a
/// thin pen must not exceed as well: a reference glyph with sharp brush tips (a low end radius)
/// still has its strokes' bodies at the usual width, a thinned glyph has not. None of the 801
/// reference glyphs as drawn has both (the end limit alone held for 107 of them, and dilating
/// those cost count 0.845 → 0.826), 72 % of them 2 px thinner have.
pub const THIN_LOW_RADIUS_FRAC: f64 = 2.25 / 256.0;

/// A glyph whose ends are thin ([`THIN_END_DEFICIT_FRAC`]) but whose strokes are heavy enough
/// that their thinnest tenth stays over [`THIN_LOW_RADIUS_FRAC`] was still written with a thinner
/// pen if its mean half width is at least this much (fraction of the work size; 1.25 px at 256
/// px) under the usual pen's for its skeleton ([`USUAL_MEAN_RADIUS_COEF`],
/// [`PenWidth::excess_px`]): the mirror of the thick pen's [`THICK_EXCESS_FRAC`], three standard
/// deviations of the excess on the glyphs as drawn (0.00 ± 0.41 px on the 8773 unseen
/// characters; −1.92 ± 0.36 px on them 2 px thinner). The end limit stays: ink of one even width
/// (a drawn bar, a sans font) reads thin against the brush's regression however it was written.
/// On the unseen tuning split (bench index not 4 mod 5) 2 px thinner, 1107 of its 7019 glyphs
/// have thin ends and a thinnest tenth of 2.5 px, just over the low limit.
pub const THIN_EXCESS_FRAC: f64 = 1.25 / 256.0;

/// Such a glyph ([`THIN_EXCESS_FRAC`]) is dilated by this much (fraction of the work size; 1 px
/// at 256 px), less than its ends' deficit: by the deficit rounded (2 px at −2 px, as the other
/// thin glyphs) the unseen 8773 at −2 px gained a little more but the 801 at −2 and −1 px lost 4
/// and 5 characters; by 1 px the unseen −2 px row gains 0.815 → 0.820 and the 801's −1 / −2 px
/// rows keep their counts within a character.
pub const THIN_EXCESS_DILATION_FRAC: f64 = 1.0 / 256.0;

/// Least dilation of a thin pen's glyph with thin ends and a thin tenth ([`thin_at_ends`]),
/// fraction of the work size (1 px at 256 px): such a glyph is dilated by its body's shortfall
/// under the usual pen for its skeleton ([`PenWidth::excess_px`], the thick pen's
/// [`THICK_EXCESS_FRAC`] mirrored), rounded, but by at least this, as its ends and tenth already
/// show a thinner pen. The body's shortfall tells the pen's lost width better than the ends'
/// deficit, which varies with the brush's tips: 2 px thinner per side the excess is −1.92 ±
/// 0.36 px on the 8773 unseen characters, while their line ends (3.5 px usual) spread so that
/// the ends' deficit rounds to 1 px for 24 % and 3 px for 20 % of the glyphs it dilated on the
/// unseen tuning split. Measured (count, characters; the ends' deficit rounded before, with
/// [`THIN_DILATION_NEAR_ENDS_FRAC`]): the 801 2 px thinner 653 → 665 (held-out fifth 130 →
/// 137), 1 px thinner 659 → 660, the unseen 8773 2 px thinner 7247 → 7264 (tuning split 5805 →
/// 5828, held-out fifth 1442 → 1436); every other row unchanged in count. Dilating every such
/// glyph by exactly 2 px (the thinning applied) scores the same (7266, 663): the loss on the
/// unseen held-out fifth is churn of the exact dilation, not of the estimate.
pub const THIN_MIN_DILATION_FRAC: f64 = 1.0 / 256.0;

/// The dilation by the body's shortfall ([`THIN_MIN_DILATION_FRAC`]) stays within this much
/// (fraction of the work size; 1 px at 256 px) of the ends' deficit under
/// [`USUAL_END_RADIUS_FRAC`]: the usual pen's regression ([`USUAL_MEAN_RADIUS_COEF`]) is fitted
/// on brush glyphs and reads ink of one even width with few strokes (three drawn bars: 4.75 px
/// short) far thinner than its ends do (2 px).
pub const THIN_DILATION_NEAR_ENDS_FRAC: f64 = 1.0 / 256.0;

/// Fewest skeleton line ends for a pen estimate: a frame (口) has too few to tell the pen (the
/// graph's [`crate::strokes::graph::EXCESS_MIN_ENDS`]).
pub const MIN_ENDS: usize = crate::strokes::graph::EXCESS_MIN_ENDS;

/// What the pen measurement found, work px.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PenWidth {
    /// Median half width at the skeleton's line ends (0 with fewer than [`MIN_ENDS`] ends).
    pub end_radius_px: f64,
    /// 10th-percentile half width over the skeleton.
    pub low_radius_px: f64,
    /// Mean of the median line-end half width and the skeleton's 10th, 25th and 50th percentile
    /// half widths.
    pub mean_radius_px: f64,
    /// The usual pen's mean half width for a skeleton of this length and number of line ends
    /// ([`usual_mean_radius_px`]).
    pub usual_radius_px: f64,
    /// How far the ink was eroded before the final thinning (0: not eroded, the usual pen).
    pub eroded_px: f64,
    /// Whether that erosion was the excess width ([`PenWidth::excess_px`] at least
    /// [`THICK_EXCESS_FRAC`]) rather than the end radius's excess over the usual one.
    pub eroded_by_excess: bool,
    /// How far the ink was dilated before the final thinning (0: not dilated; > 0 for a thin
    /// pen, see [`THIN_END_DEFICIT_FRAC`]).
    pub dilated_px: f64,
    /// Whether that dilation was for a body thinner than usual ([`THIN_EXCESS_FRAC`]) rather
    /// than for thin ends and a thin tenth.
    pub dilated_by_excess: bool,
}

impl PenWidth {
    /// How much wider than the usual pen (px, work px; negative: thinner) the ink is on each
    /// side: the mean half width less the usual one for this skeleton.
    pub fn excess_px(&self) -> f64 {
        self.mean_radius_px - self.usual_radius_px
    }

    /// How much wider (px, work px; negative: narrower) the ink was made on each side before
    /// the final thinning: the dilation less the erosion.
    pub fn grown_px(&self) -> f64 {
        self.dilated_px - self.eroded_px
    }

    /// How much wider than the usual pen (work px; negative: narrower) the ink is on each side
    /// after the pen rules grew or eroded it: [`Self::excess_px`] plus [`Self::grown_px`].
    pub fn excess_left_px(&self) -> f64 {
        self.excess_px() + self.grown_px()
    }
}

/// Measures the pen on `skeleton` (one-pixel skeleton, work px, at work size `work_px`) with
/// `distance` (half widths): the pen and the skeleton's 2nd-percentile half width; None when
/// the skeleton has fewer than [`MIN_ENDS`] line ends.
pub fn measure(skeleton: &Bitmap, distance: &[f32], work_px: f64) -> Option<(PenWidth, f64)> {
    measure_at(skeleton, &skeleton.ink_indices(), distance, work_px).map(|(pen, low2, _)| (pen, low2))
}

/// [`measure`] given the skeleton's [`Bitmap::ink_indices`] `on`; also the 2nd percentile and
/// the median of the half widths at the skeleton's pixels.
fn measure_at(
    skeleton: &Bitmap,
    on: &[usize],
    distance: &[f32],
    work_px: f64,
) -> Option<(PenWidth, f64, f64)> {
    let mut ends: Vec<f64> = Vec::new();
    for &i in on {
        if neighbour_count(skeleton, i) == 1 {
            ends.push(distance[i] as f64);
        }
    }
    if ends.len() < MIN_ENDS {
        return None;
    }
    let mut all: Vec<f64> = on.iter().map(|&i| distance[i] as f64).collect();
    let (ne, na) = (ends.len(), all.len());
    let end_radius_px = nth(&mut ends, ne / 2);
    let [p50, p25, low_radius_px, low2] = quantiles_down(&mut all);
    let pen = PenWidth {
        end_radius_px,
        low_radius_px,
        mean_radius_px: (end_radius_px + low_radius_px + p25 + p50) / 4.0,
        usual_radius_px: usual_mean_radius_px(na, ne, work_px),
        eroded_px: 0.0,
        eroded_by_excess: false,
        dilated_px: 0.0,
        dilated_by_excess: false,
    };
    Some((pen, low2, p50))
}

/// The usual pen's mean half width ([`PenWidth::mean_radius_px`], work px) for a skeleton of
/// `length` pixels with `ends` line ends at work size `work_px` ([`USUAL_MEAN_RADIUS_COEF`],
/// scaled from 256 px; 0 for a work size that is not a positive number). Fitted on the 801's
/// glyphs; far outside their skeleton sizes it is extrapolated, and only the erosion's end and
/// low-radius limits and its cap at the thinnest part bound what follows from it.
pub fn usual_mean_radius_px(length: usize, ends: usize, work_px: f64) -> f64 {
    if !(work_px.is_finite() && work_px > 0.0) {
        return 0.0;
    }
    let k = work_px / 256.0;
    let [c0, c1, c2] = USUAL_MEAN_RADIUS_COEF;
    k * (c0 + c1 * (length.max(1) as f64 / k).ln() + c2 * (ends.max(1) as f64).ln())
}

/// How many of the eight neighbours of pixel `i` (`y · width + x`) are ink; outside the image
/// counts as background. Away from the border the three rows are read as slices.
fn neighbour_count(b: &Bitmap, i: usize) -> u32 {
    let w = b.width;
    let (x, y) = (i % w, i / w);
    if x >= 1 && y >= 1 && x + 1 < w && y + 1 < b.height {
        let row = |r: usize| &b.data[r - 1..r + 2];
        let (up, mid, down) = (row(i - w), row(i), row(i + w));
        let ink = |v: &[u8]| v.iter().map(|&p| (p != 0) as u32).sum::<u32>();
        return ink(up) + ink(down) + (mid[0] != 0) as u32 + (mid[2] != 0) as u32;
    }
    let (x, y) = (x as i32, y as i32);
    super::thin::NEIGHBOURS.iter().map(|&(dx, dy)| b.get(x + dx, y + dy) as u32).sum()
}

/// The elements a full sort of `v` (not empty, length n) would put at n/2, n/4, n/10 and
/// n/50, selected from the median down: each selection leaves the smaller values in front of
/// its rank, so the next (lower) rank is selected among those alone.
fn quantiles_down(v: &mut [f64]) -> [f64; 4] {
    let n = v.len();
    let p50 = nth(v, n / 2);
    let p25 = nth(&mut v[..(n / 2).max(1)], n / 4);
    let p10 = nth(&mut v[..(n / 4).max(1)], n / 10);
    let p2 = nth(&mut v[..(n / 10).max(1)], n / 50);
    [p50, p25, p10, p2]
}

/// The element a full sort would put at `k` (`v` is not empty).
fn nth(v: &mut [f64], k: usize) -> f64 {
    *v.select_nth_unstable_by(k.min(v.len() - 1), f64::total_cmp).1
}

/// The erosion (whole px) for a glyph measured as `pen` (`low2`: its skeleton's 2nd-percentile
/// half width) at work size `work_px`: 0 unless both [`THICK_END_RADIUS_FRAC`] and
/// [`THICK_LOW_RADIUS_FRAC`] are reached; then its excess width ([`PenWidth::excess_px`])
/// rounded when that reaches [`THICK_EXCESS_FRAC`], else the end radius's excess over
/// [`USUAL_END_RADIUS_FRAC`] floored; at most what leaves the thinnest part [`KEEP_RADIUS_PX`].
///
/// Measured, and kept so: the two branches are not monotone (an excess of 1.25–1.5 px erodes
/// by 1 px where the end radius alone could give 2); taking the larger of the two cost +1 px
/// count 0.790 → 0.787, +2 px 0.755 → 0.750 and 512 px 0.828 → 0.825 on session 14's build.
/// 0 for a work size that is not a positive number.
pub fn erosion_px(pen: &PenWidth, low2: f64, work_px: f64) -> f64 {
    if !(work_px.is_finite() && work_px > 0.0) {
        return 0.0;
    }
    if pen.end_radius_px < THICK_END_RADIUS_FRAC * work_px
        || pen.low_radius_px < THICK_LOW_RADIUS_FRAC * work_px
    {
        return 0.0;
    }
    let e = if erodes_by_excess(pen, work_px) {
        pen.excess_px().round()
    } else {
        (pen.end_radius_px - USUAL_END_RADIUS_FRAC * work_px).floor()
    };
    e.min((low2 - KEEP_RADIUS_PX).floor()).max(0.0)
}

/// Whether a thick pen's erosion ([`erosion_px`]) is its excess width: that excess reaches
/// [`THICK_EXCESS_FRAC`] of the work size `work_px`.
fn erodes_by_excess(pen: &PenWidth, work_px: f64) -> bool {
    pen.excess_px() >= THICK_EXCESS_FRAC * work_px
}

/// The dilation (whole px) for a glyph measured as `pen` at work size `work_px`: if its median
/// end radius is at least [`THIN_END_DEFICIT_FRAC`] below [`USUAL_END_RADIUS_FRAC`] and its low
/// radius at most [`THIN_LOW_RADIUS_FRAC`], its mean half width's shortfall under the usual
/// pen's ([`PenWidth::excess_px`]), rounded, at least [`THIN_MIN_DILATION_FRAC`] rounded; else,
/// if its mean half width is at least [`THIN_EXCESS_FRAC`] under the usual pen's
/// ([`thin_by_excess`]), [`THIN_EXCESS_DILATION_FRAC`] rounded; else 0.
pub fn dilation_px(pen: &PenWidth, work_px: f64) -> f64 {
    if thin_at_ends(pen, work_px) {
        let ends = USUAL_END_RADIUS_FRAC * work_px - pen.end_radius_px;
        let near = (THIN_DILATION_NEAR_ENDS_FRAC * work_px).max(0.0);
        // max / min, not clamp: no panic on a non-finite measure.
        (-pen.excess_px())
            .max(ends - near)
            .min(ends + near)
            .round()
            .max((THIN_MIN_DILATION_FRAC * work_px).round())
    } else if thin_by_excess(pen, work_px) {
        (THIN_EXCESS_DILATION_FRAC * work_px).round()
    } else {
        0.0
    }
}

/// Whether a glyph measured as `pen` at work size `work_px` has thin ends: its median end
/// radius at least [`THIN_END_DEFICIT_FRAC`] under [`USUAL_END_RADIUS_FRAC`].
fn thin_ends(pen: &PenWidth, work_px: f64) -> bool {
    USUAL_END_RADIUS_FRAC * work_px - pen.end_radius_px >= THIN_END_DEFICIT_FRAC * work_px
}

/// Whether a glyph measured as `pen` at work size `work_px` has thin ends ([`thin_ends`]) and a
/// thin tenth ([`THIN_LOW_RADIUS_FRAC`]).
fn thin_at_ends(pen: &PenWidth, work_px: f64) -> bool {
    thin_ends(pen, work_px) && pen.low_radius_px <= THIN_LOW_RADIUS_FRAC * work_px
}

/// Whether a glyph measured as `pen` at work size `work_px` has thin ends ([`thin_ends`]) and is
/// thinner than the usual pen for its skeleton by at least [`THIN_EXCESS_FRAC`] (false for a
/// work size that is not a positive number).
fn thin_by_excess(pen: &PenWidth, work_px: f64) -> bool {
    work_px.is_finite()
        && work_px > 0.0
        && thin_ends(pen, work_px)
        && pen.excess_px() <= -THIN_EXCESS_FRAC * work_px
}

/// `binary` with every background pixel within `e` px (chamfer, as [`erode`] measures) of
/// the ink added, nearest first, except where it would join two 8-connected components: a
/// pixel is added only when the ink around it (its 8 neighbours, those added before it
/// included) is all of one component, so strokes that were apart, however close, keep a line
/// of paper between them (a pixel reached only past such a line stays paper too). Ties are
/// taken in raster order, so a gap narrower than twice `e` is filled from its upper or left
/// side first (a 4 px gap at `e` = 2: 2 px from the left stroke, 1 from the right). The image
/// is padded with paper for the distances, so ink at the border grows as anywhere else (up to
/// the border, not past it).
pub fn dilate(binary: &Bitmap, e: f64) -> Bitmap {
    let (w, h) = (binary.width, binary.height);
    // Paper more than `e` px wide around the image: the distance transform's outside (no
    // paper) is then farther than `e` from every pixel of the image.
    // (No distance in the image exceeds w + h: a larger `e` adds nothing more.)
    let m = (e.max(0.0).min((w + h) as f64).ceil() as usize) + 1;
    let pw = w + 2 * m;
    let mut padded = Bitmap::new(pw, h + 2 * m);
    for y in 0..h {
        padded.data[(y + m) * pw + m..(y + m) * pw + m + w].copy_from_slice(&binary.data[y * w..(y + 1) * w]);
    }
    let mut paper = padded.clone();
    for v in paper.data.iter_mut() {
        *v = (*v == 0) as u8;
    }
    let d = distance_transform(&paper);
    let mut near: Vec<usize> = Vec::new();
    for y in m..m + h {
        near.extend((y * pw + m..y * pw + m + w).filter(|&i| padded.data[i] == 0 && (d[i] as f64) <= e));
    }
    // Nearest first, ties in raster order (a stable sort), so a pixel's labelled neighbours are
    // the ones it grows from.
    near.sort_by(|&i, &j| d[i].total_cmp(&d[j]));
    let mut label = Runs::ink(&padded).component_labels(true);
    let row = pw as isize;
    let offsets = [-row - 1, -row, -row + 1, -1, 1, row - 1, row, row + 1];
    for i in near {
        let mut only = 0u32;
        for &o in &offsets {
            // In bounds: `i` is at least `m` >= 1 px inside the padded image.
            let l = label[(i as isize + o) as usize];
            if l != 0 && l != only {
                if only != 0 {
                    only = 0;
                    break;
                }
                only = l;
            }
        }
        if only != 0 {
            label[i] = only;
            padded.data[i] = 1;
        }
    }
    let mut out = Bitmap::new(w, h);
    for y in 0..h {
        out.data[y * w..(y + 1) * w].copy_from_slice(&padded.data[(y + m) * pw + m..(y + m) * pw + m + w]);
    }
    out
}

/// `binary` less its pixels within `e` px of the background (by `distance`).
pub fn erode(binary: &Bitmap, distance: &[f32], e: f64) -> Bitmap {
    let mut out = binary.clone();
    for (v, &d) in out.data.iter_mut().zip(distance) {
        if *v != 0 && (d as f64) <= e {
            *v = 0;
        }
    }
    out
}

/// The glyph as thinned for the graph: `(binary, distance, skeleton)` unchanged for the usual
/// pen, for a thick one eroded by [`erosion_px`], for a thin one dilated by [`dilation_px`],
/// with its distance map recomputed and thinned again; with the pen as measured before
/// (`eroded_px` or `dilated_px` > 0 when changed).
pub fn normalise(
    binary: Bitmap,
    distance: Vec<f32>,
    skeleton: Bitmap,
    work_px: f64,
) -> (Bitmap, Vec<f32>, Bitmap, PenWidth) {
    let on = skeleton.ink_indices();
    let (b, d, s, _, pen, _) = normalise_at(binary, distance, skeleton, on, work_px);
    (b, d, s, pen)
}

/// The result of [`normalise_at`]: binary image, distance map, skeleton, its ink indices, the
/// pen, and the median half width at the skeleton's pixels when measured on this skeleton.
type Normalised = (Bitmap, Vec<f32>, Bitmap, Vec<usize>, PenWidth, Option<f64>);

/// [`normalise`] given the skeleton's [`Bitmap::ink_indices`] `on`; also returns the indices
/// of the skeleton it gives (`on` itself when nothing was eroded) and, when the glyph is left
/// as it is, the median half width over `on` the measurement selected
/// ([`super::Glyph::skeleton_median_radius_px`]).
pub(super) fn normalise_at(
    binary: Bitmap,
    distance: Vec<f32>,
    skeleton: Bitmap,
    on: Vec<usize>,
    work_px: f64,
) -> Normalised {
    let Some((mut pen, low2, p50)) = measure_at(&skeleton, &on, &distance, work_px) else {
        return (binary, distance, skeleton, on, PenWidth::default(), None);
    };
    let e = erosion_px(&pen, low2, work_px);
    let grow = if e > 0.0 { 0.0 } else { dilation_px(&pen, work_px) };
    let b = if e > 0.0 {
        pen.eroded_px = e;
        pen.eroded_by_excess = erodes_by_excess(&pen, work_px);
        erode(&binary, &distance, e)
    } else if grow > 0.0 {
        pen.dilated_px = grow;
        pen.dilated_by_excess = !thin_at_ends(&pen, work_px);
        dilate(&binary, grow)
    } else {
        return (binary, distance, skeleton, on, pen, Some(p50));
    };
    let d = distance_transform(&b);
    let (s, s_on) = thin_with_ink(&b);
    (b, d, s, s_on, pen, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quantiles selected from the median down are those of a full sort, also with many
    /// equal values (the half widths are a few chamfer steps) and at small lengths.
    #[test]
    fn quantiles_down_match_a_full_sort() {
        let mut rng = fastrand::Rng::with_seed(0x9e4);
        for case in 0..3000 {
            let n = if case < 200 { case % 60 + 1 } else { rng.usize(1..3000) };
            let levels = rng.u32(1..40);
            let v: Vec<f64> = (0..n).map(|_| (rng.u32(0..levels) as f32 / 3.0 - 0.5) as f64).collect();
            let mut sorted = v.clone();
            sorted.sort_by(f64::total_cmp);
            let want = [n / 2, n / 4, n / 10, n / 50].map(|k| sorted[k]);
            let got = quantiles_down(&mut v.clone());
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "case {case}, n {n}");
        }
    }

    /// Three separate vertical bars of half width `r` (px) with rounded ends, 256 × 256.
    fn bars(r: i32) -> Bitmap {
        let mut b = Bitmap::new(256, 256);
        for cx in [60i32, 128, 196] {
            for y in 0..256i32 {
                for x in 0..256i32 {
                    let dy = if y < 40 {
                        40 - y
                    } else if y > 216 {
                        y - 216
                    } else {
                        0
                    };
                    let dx = x - cx;
                    if dx * dx + dy * dy <= r * r {
                        b.set(x as usize, y as usize, true);
                    }
                }
            }
        }
        b
    }

    /// The skeleton's line ends (pixels with one 8-neighbour) in a 256 × 256 work image.
    fn line_ends(s: &Bitmap) -> usize {
        (0..256 * 256)
            .filter(|&i| s.data[i] != 0)
            .filter(|&i| {
                let (x, y) = ((i % 256) as i32, (i / 256) as i32);
                super::super::thin::NEIGHBOURS.iter().filter(|(dx, dy)| s.get(x + dx, y + dy)).count() == 1
            })
            .count()
    }

    fn prepared(b: Bitmap) -> (Bitmap, Vec<f32>, Bitmap, PenWidth) {
        let d = distance_transform(&b);
        let s = crate::glyph::thin(&b);
        normalise(b, d, s, 256.0)
    }

    #[test]
    fn neighbour_count_matches_the_pixel_test() {
        let mut rng = fastrand::Rng::with_seed(3);
        for _ in 0..100 {
            let (w, h) = (rng.usize(1..40), rng.usize(1..40));
            let mut b = Bitmap::new(w, h);
            for v in b.data.iter_mut() {
                *v = (rng.u8(..3) == 0) as u8;
            }
            for i in 0..w * h {
                let (x, y) = ((i % w) as i32, (i / w) as i32);
                let slow: u32 =
                    crate::glyph::thin::NEIGHBOURS.iter().map(|&(dx, dy)| b.get(x + dx, y + dy) as u32).sum();
                assert_eq!(neighbour_count(&b, i), slow, "{w}x{h} at ({x}, {y})");
            }
        }
    }

    #[test]
    fn a_usual_pen_is_not_eroded() {
        let b = bars(4);
        let (b2, _, _, pen) = prepared(b.clone());
        assert_eq!(pen.eroded_px, 0.0);
        assert_eq!(b2, b);
    }

    #[test]
    fn a_thick_pen_is_eroded_back_and_keeps_every_stroke() {
        // Bars 4 px wider on each side read 4 px more excess width; what is over the usual width
        // for such a skeleton (about 3 px) is eroded, rounded, back to about the usual width.
        let (_, _, _, usual) = prepared(bars(5));
        assert_eq!(usual.eroded_px, 0.0, "{usual:?}");
        let (b, d, s, pen) = prepared(bars(9));
        assert!((pen.excess_px() - usual.excess_px() - 4.0).abs() <= 0.5, "{pen:?} {usual:?}");
        assert_eq!(pen.eroded_px, pen.excess_px().round(), "{pen:?}");
        assert!(pen.eroded_px >= 2.0 && pen.eroded_by_excess, "{pen:?}");
        // The erosion leaves the bars 9 - eroded px half wide, all three still there.
        let across = (0..256i32).filter(|&x| b.get(x, 128)).count();
        let half = 9 - pen.eroded_px as usize;
        assert!(across.abs_diff(3 * (2 * half + 1)) <= 3 * 2, "{across} px across");
        let max_d = d.iter().copied().fold(0.0f32, f32::max);
        assert!(max_d as f64 <= half as f64 + 0.5, "half width {max_d}");
        assert_eq!(line_ends(&s), 6, "three bars, two ends each");
    }

    #[test]
    fn no_work_size_means_no_usual_width_and_no_erosion() {
        let thick =
            PenWidth { end_radius_px: 9.0, low_radius_px: 9.0, mean_radius_px: 9.0, ..PenWidth::default() };
        for w in [0.0, -256.0, f64::NAN, f64::INFINITY] {
            assert_eq!(usual_mean_radius_px(1200, 18, w), 0.0, "{w}");
            assert_eq!(erosion_px(&thick, 9.0, w), 0.0, "{w}");
        }
        assert!(erosion_px(&thick, 9.0, 256.0) > 0.0);
    }

    #[test]
    fn the_usual_pen_is_thinner_for_more_and_longer_strokes_and_scales_with_the_work_size() {
        let r = usual_mean_radius_px(1200, 18, 256.0);
        assert!((4.0..5.0).contains(&r), "{r}");
        assert!(usual_mean_radius_px(1800, 18, 256.0) < r && usual_mean_radius_px(1200, 30, 256.0) < r);
        assert!((usual_mean_radius_px(2400, 18, 512.0) - 2.0 * r).abs() < 1e-9);
        assert!(usual_mean_radius_px(0, 0, 256.0).is_finite());
    }

    #[test]
    fn a_thin_pen_is_dilated_back_and_keeps_its_strokes_apart() {
        // Bars 3 px wide, the first two 7 px apart (edge to edge): dilated back towards the
        // usual pen they are as wide as the dilation makes them and still apart.
        let mut b = Bitmap::new(256, 256);
        for (cx, y0, y1) in [(60usize, 40usize, 216usize), (70, 40, 216), (196, 30, 226)] {
            for y in y0..=y1 {
                for x in cx - 1..=cx + 1 {
                    b.set(x, y, true);
                }
            }
        }
        let (b2, d, s, pen) = prepared(b.clone());
        assert!(pen.dilated_px >= 2.0 && pen.dilated_px <= 3.0 && pen.eroded_px == 0.0, "{pen:?}");
        assert_eq!(pen.grown_px(), pen.dilated_px);
        let mid: Vec<usize> = (0..256).filter(|&x| b2.get(x as i32, 128)).collect();
        assert_eq!(mid.len(), 3 * (3 + 2 * pen.dilated_px as usize), "{mid:?}");
        assert!(!b2.get(65, 128), "the two close bars stay apart");
        assert!(b.data.iter().zip(&b2.data).all(|(&o, &n)| o == 0 || n != 0), "no ink lost");
        let max_d = d.iter().copied().fold(0.0f32, f32::max);
        assert!(max_d as f64 >= 1.0 + pen.dilated_px, "half width {max_d}");
        assert_eq!(line_ends(&s), 6, "three bars, two ends each");
    }

    #[test]
    fn the_dilation_never_joins_strokes_that_were_apart() {
        // Bars 3 px wide, 3 px apart edge to edge, and an L whose arms come within 2 px of each
        // other's ends: a 2 px dilation would close both gaps; it keeps them open instead.
        let mut b = Bitmap::new(64, 64);
        for y in 10..50 {
            for x in [10usize, 11, 12, 16, 17, 18] {
                b.set(x, y, true);
            }
        }
        for i in 0..20 {
            b.set(30, 10 + i, true);
            b.set(33 + i, 32, true);
        }
        let ink = |b: &Bitmap| crate::glyph::runs::Runs::ink(b);
        let before = ink(&b).component_labels(true);
        let grown = dilate(&b, 2.0);
        let after = ink(&grown).component_labels(true);
        let count = |l: &[u32]| {
            let mut v: Vec<u32> = l.iter().copied().filter(|&x| x != 0).collect();
            v.sort_unstable();
            v.dedup();
            v.len()
        };
        assert_eq!(count(&before), 4);
        assert_eq!(count(&after), 4, "components joined by the dilation");
        // Each bar grows 2 px on its outer side; between them one column of paper stays.
        let row: Vec<usize> = (0..64).filter(|&x| grown.get(x as i32, 45)).collect();
        assert_eq!(row, [8, 9, 10, 11, 12, 13, 15, 16, 17, 18, 19, 20]);
        // The L's arms grow (their 2 px rims are added) but stay apart.
        assert!(grown.get(28, 20) && grown.get(40, 34), "the arms grow");
        assert!(b.data.iter().zip(&grown.data).all(|(&o, &n)| o == 0 || n != 0), "no ink lost");
    }

    #[test]
    fn the_dilation_reaches_the_border() {
        // A bar 1 px from the left border and touching the bottom one grows to the border on
        // both sides, with nothing added along the rest of the border.
        let mut b = Bitmap::new(32, 32);
        for y in 10..32 {
            b.set(1, y, true);
        }
        let grown = dilate(&b, 2.0);
        assert!(grown.get(0, 20) && grown.get(3, 20) && !grown.get(4, 20));
        assert!(grown.get(0, 31) && grown.get(3, 31) && grown.get(1, 8) && !grown.get(1, 7));
        assert!((0..32).all(|x| !grown.get(x, 0)) && (0..32).all(|y| !grown.get(31, y)));
        assert_eq!(dilate(&Bitmap::new(0, 0), 2.0), Bitmap::new(0, 0));
        assert_eq!(dilate(&b, 0.0), b);
    }

    #[test]
    fn only_a_pen_clearly_thinner_than_usual_is_dilated() {
        // A body 2 px under the usual pen's mean half width.
        let pen = |end| PenWidth {
            end_radius_px: end,
            low_radius_px: 2.0,
            mean_radius_px: 2.0,
            usual_radius_px: 4.0,
            ..PenWidth::default()
        };
        // Sharp brush tips on strokes of the usual width: not a thin pen.
        let tipped = PenWidth { low_radius_px: 3.5, mean_radius_px: 4.0, ..pen(1.5) };
        assert_eq!(dilation_px(&tipped, 256.0), 0.0);
        assert_eq!(dilation_px(&pen(3.5), 256.0), 0.0);
        assert_eq!(dilation_px(&pen(2.83), 256.0), 0.0);
        assert_eq!(dilation_px(&pen(2.5), 256.0), 2.0);
        assert_eq!(dilation_px(&pen(1.5), 256.0), 2.0);
        // At 512 px the limits double.
        let at512 = PenWidth { low_radius_px: 4.0, mean_radius_px: 4.0, usual_radius_px: 8.0, ..pen(5.0) };
        assert_eq!(dilation_px(&at512, 512.0), 4.0);
        assert_eq!(dilation_px(&pen(5.5), 256.0), 0.0);
    }

    #[test]
    fn a_thin_pen_is_dilated_by_its_bodys_shortfall_not_its_ends_deficit() {
        // Thin ends and a thin tenth: a thin pen. Its ends' deficit under the usual 3.5 px
        // varies with the brush's tips (1 px for 2.5 px ends, 2.67 px for 0.83 px ends); the
        // body's shortfall under the usual pen for its skeleton is what the dilation restores.
        let pen = |end, mean| PenWidth {
            end_radius_px: end,
            low_radius_px: 2.0,
            mean_radius_px: mean,
            usual_radius_px: 4.0,
            ..PenWidth::default()
        };
        assert_eq!(dilation_px(&pen(2.5, 2.0), 256.0), 2.0);
        assert_eq!(dilation_px(&pen(0.83, 2.0), 256.0), 2.0);
        assert_eq!(dilation_px(&pen(1.5, 1.4), 256.0), 3.0);
        assert_eq!(dilation_px(&pen(1.5, 2.9), 256.0), 1.0);
        // ... but within 1 px of the ends' deficit (2 px here): even-width ink reads far thinner
        // against the brush's regression than its ends do.
        assert_eq!(dilation_px(&pen(1.5, 0.0), 256.0), 3.0);
        assert_eq!(dilation_px(&pen(2.5, 0.0), 256.0), 2.0);
        // A body about as wide as usual gets 1 px less than the ends' deficit, and never less
        // than 1 px: the ends and tenth show a thinner pen.
        assert_eq!(dilation_px(&pen(1.5, 3.8), 256.0), 1.0);
        assert_eq!(dilation_px(&pen(2.5, 4.5), 256.0), 1.0);
    }

    #[test]
    fn a_body_thinner_than_usual_is_dilated_by_one_px() {
        // Thin ends (1 px short of the usual 3.5 px) on a heavy thinnest tenth: the low limit
        // does not hold, the mean half width 1.25 px or more under the usual one does.
        let pen = |mean, usual| PenWidth {
            end_radius_px: 2.5,
            low_radius_px: 3.0,
            mean_radius_px: mean,
            usual_radius_px: usual,
            ..PenWidth::default()
        };
        assert!(thin_by_excess(&pen(2.0, 4.0), 256.0));
        assert_eq!(dilation_px(&pen(2.0, 4.0), 256.0), 1.0);
        assert_eq!(dilation_px(&pen(2.75, 4.0), 256.0), 1.0);
        assert_eq!(dilation_px(&pen(2.8, 4.0), 256.0), 0.0);
        assert_eq!(dilation_px(&pen(4.0, 4.0), 256.0), 0.0);
        // Ends of the usual width (ink of one even width): not a thin pen, however thin.
        assert_eq!(dilation_px(&PenWidth { end_radius_px: 3.0, ..pen(2.0, 4.0) }, 256.0), 0.0);
        // A thin tenth too: dilated by the ends' deficit as before.
        let ends = PenWidth { end_radius_px: 1.5, low_radius_px: 2.0, ..pen(2.0, 4.0) };
        assert_eq!(dilation_px(&ends, 256.0), 2.0);
        // At 512 px the limits and the dilation double.
        let at512 = |mean| PenWidth { end_radius_px: 5.0, low_radius_px: 6.0, ..pen(mean, 8.0) };
        assert_eq!(dilation_px(&at512(5.0), 512.0), 2.0);
        assert_eq!(dilation_px(&at512(6.0), 512.0), 0.0);
        assert!(!thin_by_excess(&pen(2.0, 4.0), 0.0));
    }

    #[test]
    fn the_erosion_never_takes_the_thinnest_part() {
        let pen = PenWidth {
            end_radius_px: 9.0,
            low_radius_px: 6.0,
            mean_radius_px: 9.0,
            usual_radius_px: 3.0,
            ..PenWidth::default()
        };
        // The thinnest 2 % of the skeleton is 3 px half wide: at most 1 px comes off.
        assert_eq!(erosion_px(&pen, 3.0, 256.0), 1.0);
        assert_eq!(erosion_px(&pen, 9.0, 256.0), 6.0);
        // A glyph with thin parts left (brush tips) is the usual pen with blunt ends.
        let tipped = PenWidth { low_radius_px: 3.0, ..pen };
        assert_eq!(erosion_px(&tipped, 3.0, 256.0), 0.0);
    }

    #[test]
    fn a_thick_pen_is_eroded_by_its_excess_over_the_usual_width_rounded() {
        // Blunt ends and no thin part (6 px half wide at 256 px), the mean half width `excess`
        // px over the usual one for the skeleton.
        let pen = |end: f64, excess: f64| PenWidth {
            end_radius_px: end,
            low_radius_px: end,
            mean_radius_px: 4.5 + excess,
            usual_radius_px: 4.5,
            ..PenWidth::default()
        };
        assert_eq!(erosion_px(&pen(6.0, 1.3), 9.0, 256.0), 1.0);
        assert_eq!(erosion_px(&pen(6.0, 1.6), 9.0, 256.0), 2.0);
        assert_eq!(erosion_px(&pen(6.0, 2.4), 9.0, 256.0), 2.0);
        assert_eq!(erosion_px(&pen(8.0, 3.1), 9.0, 256.0), 3.0);
        // No clear excess over the usual width: the end radius's excess over 3.5 px, floored.
        assert_eq!(erosion_px(&pen(6.0, 1.0), 9.0, 256.0), 2.0);
        assert_eq!(erosion_px(&pen(5.6, 0.0), 9.0, 256.0), 2.0);
        // Ends or thinnest parts under 5.5 px: the usual pen.
        assert_eq!(erosion_px(&pen(5.4, 3.0), 9.0, 256.0), 0.0);
        assert_eq!(erosion_px(&PenWidth { low_radius_px: 5.4, ..pen(6.0, 3.0) }, 9.0, 256.0), 0.0);
        // At 512 px every limit doubles (11 px ends, a clear excess from 2.5 px).
        assert_eq!(erosion_px(&pen(6.0, 3.0), 18.0, 512.0), 0.0);
        assert_eq!(erosion_px(&pen(12.0, 2.6), 18.0, 512.0), 3.0);
        assert_eq!(erosion_px(&pen(12.0, 2.4), 18.0, 512.0), 5.0);
    }

    /// The fixture `ch` drawn `weight_px` px thicker per side (negative: thinner) at 256 px and
    /// extracted: asserts a `rule` decision changing the ink by at least `min_px` (input px)
    /// and all its strokes found and matched; returns the reference and the extraction.
    fn all_strokes_at(
        ch: char,
        weight_px: i32,
        rule: &str,
        min_px: f64,
    ) -> (crate::strokes::reference::RefChar, crate::strokes::Extraction) {
        use crate::strokes::reference::{load_char, render_char};
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hanzi");
        let rc = load_char(&dir, ch).unwrap();
        let img = crate::strokes::degrade::change_weight(&render_char(&rc, 256), weight_px);
        let ex = crate::strokes::extract_image(
            &image::DynamicImage::ImageLuma8(img),
            &crate::profile::ExtractionConfig::default(),
        )
        .unwrap();
        let pen = ex.decisions.iter().find(|d| d.rule == rule).unwrap_or_else(|| panic!("{ch}: no {rule}"));
        assert!(pen.distance_px.is_some_and(|e| e >= min_px), "{pen:?}");
        let pred: Vec<Vec<[f64; 2]>> = ex.strokes.iter().map(|s| s.points_px.clone()).collect();
        let s = crate::strokes::score::score_char(&pred, &rc.medians_px(256), 12.8);
        assert_eq!((s.n_pred, s.matched), (s.n_gt, s.n_gt), "{ch}: {s:?}");
        (rc, ex)
    }

    /// The median half width the pen rules pass to the graph is the graph's own selection over
    /// the prepared glyph's skeleton, bit for bit, on every fixture at several weights (None
    /// exactly when the pen changed the ink, or measured nothing).
    #[test]
    fn skeleton_median_from_the_pen_is_the_graphs_selection() {
        use crate::strokes::reference::{list_chars, load_char, render_char};
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/hanzi");
        let cfg = crate::profile::ExtractionConfig::default();
        let (mut some, mut none) = (0, 0);
        for ch in list_chars(&dir).unwrap() {
            let rc = load_char(&dir, ch).unwrap();
            for weight_px in [-2, 0, 3] {
                let img = crate::strokes::degrade::change_weight(&render_char(&rc, 256), weight_px);
                let g = super::super::prepare(&image::DynamicImage::ImageLuma8(img), &cfg).unwrap();
                let changed = g.pen.eroded_px > 0.0 || g.pen.dilated_px > 0.0;
                match g.skeleton_median_radius_px {
                    Some(m) => {
                        assert!(!changed, "{ch} {weight_px}");
                        let want = crate::strokes::graph::median_radius_of(&g.skeleton_ink, &g.distance);
                        assert_eq!(Some(m.to_bits()), want.map(f64::to_bits), "{ch} {weight_px}");
                        some += 1;
                    }
                    None => none += 1,
                }
            }
        }
        assert!(some > 0 && none > 0, "{some} measured, {none} not");
    }

    /// 永 drawn 2 px thinner per side is dilated back (decision `thin_pen`) and keeps its 5
    /// strokes; its widths are reported for the thin ink (under the dilated ink's).
    #[test]
    fn yong_two_px_thinner_is_dilated_and_keeps_its_five_strokes() {
        let (rc, ex) = all_strokes_at('永', -2, "thin_pen", 0.5);
        // Widths are the ink's as written: narrower than the same glyph's at its usual weight.
        let median_width = |ex: &crate::strokes::Extraction| {
            let mut w: Vec<f64> = ex.strokes.iter().flat_map(|s| s.width_px.iter().copied()).collect();
            w.sort_by(f64::total_cmp);
            w[w.len() / 2]
        };
        let usual = image::DynamicImage::ImageLuma8(crate::strokes::reference::render_char(&rc, 256));
        let usual =
            crate::strokes::extract_image(&usual, &crate::profile::ExtractionConfig::default()).unwrap();
        let (thin_w, usual_w) = (median_width(&ex), median_width(&usual));
        assert!(
            thin_w < usual_w - 1.5,
            "median width {thin_w:.1} px against {usual_w:.1} px at the usual weight"
        );
    }

    /// 巩 drawn 2 px thinner per side has thin ends but a thinnest tenth over 2.25 px, so the end
    /// limits do not take it for a thin pen, while its mean half width is over 1.25 px under the
    /// usual pen's for its skeleton: it is dilated by 1 px (decision `thin_pen`) and
    /// its 6 strokes are found (not dilated: one stroke too many).
    #[test]
    fn gong_two_px_thinner_is_dilated_by_its_thin_body_and_keeps_its_six_strokes() {
        let (_, ex) = all_strokes_at('巩', -2, "thin_pen", 0.5);
        let pen = ex.decisions.iter().find(|d| d.rule == "thin_pen").and_then(|d| d.distance_px);
        assert!(pen.is_some_and(|e| e <= 1.5), "dilated by {pen:?} input px");
    }

    /// 拯 drawn 2 px thinner per side keeps line ends 2.5 px half wide (1 px short of the usual
    /// 3.5 px: its brush ends are blunt) while its body is about 2 px under the usual pen's: it is
    /// dilated by the body's 2 px (decision `thin_pen`), not the ends' 1 px, and its 9 strokes
    /// are found (by 1 px: 10 strokes, 8 matched).
    #[test]
    fn zheng_two_px_thinner_is_dilated_by_its_bodys_shortfall_and_keeps_its_nine_strokes() {
        let (_, ex) = all_strokes_at('拯', -2, "thin_pen", 1.5);
        let pen = ex.decisions.iter().find(|d| d.rule == "thin_pen").and_then(|d| d.distance_px);
        assert!(pen.is_some_and(|e| e <= 2.5), "dilated by {pen:?} input px");
    }

    /// 碱 drawn 2 px thinner per side has line ends only 0.8 px half wide (sharp brush tips), so
    /// the ends' deficit would dilate it by 3 px; its body is about 2 px under the usual pen's and
    /// it is dilated by 2 px (decision `thin_pen`): its 14 strokes are found (by 3 px: 15, 13
    /// matched).
    #[test]
    fn jian_two_px_thinner_is_dilated_by_its_bodys_shortfall_and_keeps_its_fourteen_strokes() {
        let (_, ex) = all_strokes_at('碱', -2, "thin_pen", 1.5);
        let pen = ex.decisions.iter().find(|d| d.rule == "thin_pen").and_then(|d| d.distance_px);
        assert!(pen.is_some_and(|e| e <= 2.5), "dilated by {pen:?} input px");
    }

    /// 的 drawn 2 px thicker per side is eroded by its 2 px excess, not more (decision
    /// `thick_pen`), and its 8 strokes are found (not eroded: 7 strokes, 6 matched).
    #[test]
    fn de_two_px_thicker_is_eroded_by_two_px_and_keeps_its_eight_strokes() {
        let (_, ex) = all_strokes_at('的', 2, "thick_pen", 1.5);
        let pen = ex.decisions.iter().find(|d| d.rule == "thick_pen").and_then(|d| d.distance_px);
        assert!(pen.is_some_and(|e| e <= 2.5), "eroded by {pen:?} input px");
        // Widths are of the ink as written: at least the 2 px added on each side.
        let w = ex.strokes.iter().flat_map(|s| s.width_px.iter()).fold(f64::INFINITY, |a, &b| a.min(b));
        assert!(w >= 4.0, "narrowest width {w:.1} px");
    }
}
