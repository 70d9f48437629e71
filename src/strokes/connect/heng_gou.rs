//! The 横钩's pressed corner (宀 in 安 定 空 完, 冖, 欠): two passes before the greedy joins
//! find the short knob the skeleton makes at that corner, join the 横 to its hook where the
//! corner forks, and take the knob as part of the corner (marked in `knob`), not a stroke.

use super::{EndRef, chord_of, end_node, ends_at, find, is_free_tip, out_dir};
use crate::lazy_text;
use crate::strokes::decision::{Decision, Stage};
use crate::strokes::graph::{NodeKind, SkeletonGraph, angle_between};
use crate::strokes::trace::BasicStroke;

/// Longest piece, as a fraction of the median basic stroke length, that reads as a 横钩's
/// pressed corner knob or its hook where the skeleton forks at the corner (宀 in 安 定 空).
const KNOB_MAX_RATIO: f64 = 0.75;

/// Steepest descent of the piece that brings a 横 into its pressed corner (dy/dx, work px, y
/// down): the 横's shoulder dips into the corner by up to about 63°.
const KNOB_SHOULDER_MAX_SLOPE: f64 = 2.0;

/// Steepest rise of that piece (−dy/dx, work px, y down): a 横 rises into the corner by at
/// most about 27°.
const KNOB_SHOULDER_MAX_RISE: f64 = 0.5;

/// Steepest rise of the knob leaving the corner to the right (−dy/dx, work px, y down): about
/// 20°; it runs flat or dips to the corner's point.
const KNOB_MAX_RISE: f64 = 0.36;

/// Longest piece, as a fraction of the median basic stroke length, that is read across the
/// corner behind it as the end of the 横 arriving at a pressed corner's fork: on ink 2 px
/// thicker the 横's dip into the corner splits off as a stub of about 10 work px (罕 守 吹), too
/// steep on its own for [`KNOB_SHOULDER_MAX_SLOPE`].
const KNOB_STUB_MAX_RATIO: f64 = 0.4;

/// Whether a piece arriving at a corner in direction `into` (its chord, work px, y down) is a
/// 横 running right into it: rising at most [`KNOB_SHOULDER_MAX_RISE`], dipping at most
/// [`KNOB_SHOULDER_MAX_SLOPE`].
fn runs_right_into_corner(into: [f64; 2]) -> bool {
    into[0] > 0.0
        && into[1] > -KNOB_SHOULDER_MAX_RISE * into[0]
        && into[1] < KNOB_SHOULDER_MAX_SLOPE * into[0]
}

/// The piece ends at node `n` that do not belong to basic stroke `basic`.
fn other_ends_at(basics: &[BasicStroke], n: usize, basic: usize) -> Vec<EndRef> {
    ends_at(basics, n).into_iter().filter(|e| e.basic != basic).collect()
}

/// Direction (work px, y down) in which the piece ending `a` arrives at a 横钩's pressed
/// corner fork: its chord, or, for a stub shorter than [`KNOB_STUB_MAX_RATIO`] of the
/// `median` length whose far end is a corner with one other piece, the chord of the two
/// pieces together (the 横 and its dip into the corner).
fn shoulder_into(g: &SkeletonGraph, basics: &[BasicStroke], a: EndRef, median: f64) -> [f64; 2] {
    let ca = chord_of(basics, a);
    let b = &basics[a.basic];
    let far = end_node(b, !a.last);
    if b.length >= KNOB_STUB_MAX_RATIO * median || g.nodes[far].kind != NodeKind::Corner {
        return ca;
    }
    match other_ends_at(basics, far, a.basic).as_slice() {
        [p] => {
            let cp = chord_of(basics, *p);
            [ca[0] + cp[0], ca[1] + cp[1]]
        }
        _ => ca,
    }
}

/// Largest angle, degrees, between the chords of a 横钩's hook and of its knob arriving at
/// the corner where the skeleton folds back from the hook's tip into the knob (宀 in 安 完:
/// the skeleton turns about 178° there).
const FOLD_MAX_DEG: f64 = 45.0;

/// Largest sideways lean of that hook (|dx|/dy, work px, y down): it drops from the 横's
/// corner within about 45° of straight down.
const FOLD_HOOK_MAX_LEAN: f64 = 1.0;

/// Joins, where the skeleton forks at a 横钩's pressed corner into the 横, a short knob running
/// on to the corner's point and the hook leaving down-left, the 横 to its hook (in the
/// union-find `parent` and the end links `link`, with the joint's turn in degrees) and marks
/// the knob in `knob`. `median`: the median basic stroke length, work px; `reach`: the span
/// (work px) over which an end's direction is read.
#[allow(clippy::too_many_arguments)]
pub(super) fn fork_corners(
    g: &SkeletonGraph,
    basics: &[BasicStroke],
    median: f64,
    reach: f64,
    parent: &mut [usize],
    link: &mut [[Option<(EndRef, f64)>; 2]],
    knob: &mut [bool],
    log: &mut Vec<Decision>,
) {
    // A 横钩's pressed corner (宀 in 安 定 空): the skeleton forks where the 横 arrives, into a
    // short knob running on to the corner's point and the hook leaving down-left; the 横 takes
    // the hook and the knob is part of its corner, not a stroke.
    'junction: for n in 0..g.nodes.len() {
        if !g.nodes[n].alive || g.nodes[n].kind != NodeKind::Junction {
            continue;
        }
        if g.nodes[n].edges.iter().filter(|&&e| g.edges[e].alive).count() != 3 {
            continue;
        }
        let ends = ends_at(basics, n);
        if ends.len() != 3 || ends.iter().any(|e| link[e.basic][e.last as usize].is_some()) {
            continue;
        }
        let short = |e: EndRef| basics[e.basic].length < KNOB_MAX_RATIO * median;
        let free_far = |e: EndRef| is_free_tip(g, &basics[e.basic], !e.last);
        for i in 0..3 {
            let (a, k, h) = (ends[i], ends[(i + 1) % 3], ends[(i + 2) % 3]);
            for (k, h) in [(k, h), (h, k)] {
                if a.basic == k.basic || a.basic == h.basic || k.basic == h.basic {
                    continue;
                }
                // Chords point into the junction: the knob and the hook leave it the other way.
                let (into, ck, ch) =
                    (shoulder_into(g, basics, a, median), chord_of(basics, k), chord_of(basics, h));
                let (ko, ho) = ([-ck[0], -ck[1]], [-ch[0], -ch[1]]);
                let into_flat = runs_right_into_corner(into);
                let knob_right = ko[0] > 0.0 && ko[1] > -KNOB_MAX_RISE * ko[0];
                let hook_down_left = ho[0] < 0.0 && ho[1] > 0.0;
                if !(into_flat
                    && knob_right
                    && hook_down_left
                    && short(k)
                    && short(h)
                    && free_far(k)
                    && free_far(h)
                    && !free_far(a))
                {
                    continue;
                }
                let (ra, rh) = (find(parent, a.basic), find(parent, h.basic));
                if ra == rh {
                    continue;
                }
                let oa = out_dir(&basics[a.basic], a.last, reach);
                let oh = out_dir(&basics[h.basic], h.last, reach);
                let turn = angle_between(oa, [-oh[0], -oh[1]]);
                parent[ra] = rh;
                link[a.basic][a.last as usize] = Some((h, turn));
                link[h.basic][h.last as usize] = Some((a, turn));
                knob[k.basic] = true;
                log.push(
                    Decision::new(
                        Stage::Connect,
                        "heng_gou_knob",
                        vec![format!("B{}", a.basic), format!("B{}", h.basic), format!("B{}", k.basic)],
                        lazy_text!(
                            "B{} runs right into junction N{n}, where short B{} runs on to the right to a free point and short B{} leaves down-left to a free tip: a 横钩's pressed corner, the 横 joined to its hook (turn {turn:.0}°) and B{} taken as its corner, not a stroke",
                            a.basic, k.basic, h.basic, k.basic
                        ),
                    )
                    .angle(turn),
                );
                // One corner per junction: its three ends are taken.
                continue 'junction;
            }
        }
    }
}

/// Marks in `knob` the knob where the skeleton runs down a 横钩's hook from the 横's corner
/// and folds back at its tip into a short knob up to a free tip right of the corner (no fork;
/// the 横 and the hook are joined later by the usual joins). `median`: the median basic stroke
/// length, work px.
pub(super) fn folded_corners(
    g: &SkeletonGraph,
    basics: &[BasicStroke],
    median: f64,
    knob: &mut [bool],
    log: &mut Vec<Decision>,
) {
    // The other shape of that corner: the skeleton runs from the 横's corner down the hook to
    // its tip and folds back there into the knob, up and on to the right to the corner's point
    // (宀 in 安 完): no fork, the knob a dead end behind the hook's tip.
    for n in 0..g.nodes.len() {
        if !g.nodes[n].alive || g.nodes[n].kind != NodeKind::Corner {
            continue;
        }
        let ends = ends_at(basics, n);
        let [e0, e1] = ends.as_slice() else { continue };
        for (h, k) in [(*e0, *e1), (*e1, *e0)] {
            if h.basic == k.basic || knob[h.basic] || knob[k.basic] {
                continue;
            }
            // The hook: short, from a corner where a 横 arrives running right, down to the fold.
            let c = end_node(&basics[h.basic], !h.last);
            if g.nodes[c].kind != NodeKind::Corner || basics[h.basic].length >= KNOB_MAX_RATIO * median {
                continue;
            }
            let &[a] = other_ends_at(basics, c, h.basic).as_slice() else { continue };
            let into_flat = runs_right_into_corner(chord_of(basics, a));
            let ch = chord_of(basics, h);
            let hook_down = ch[1] > 0.0 && ch[0].abs() < FOLD_HOOK_MAX_LEAN * ch[1];
            // The knob: back up from the fold (one short piece, or two meeting at a corner) to a
            // free tip right of the 横's corner.
            let ck = chord_of(basics, k);
            // A piece whose two ends meet (a ring) has no chord to read a fold from.
            let chords = ch[0].hypot(ch[1]) > 0.0 && ck[0].hypot(ck[1]) > 0.0;
            let fold_deg = angle_between(ch, ck);
            let far = end_node(&basics[k.basic], !k.last);
            let mut pieces = vec![k.basic];
            let tip_node = match g.nodes[far].kind {
                NodeKind::End => far,
                NodeKind::Corner => match other_ends_at(basics, far, k.basic).as_slice() {
                    [p] if is_free_tip(g, &basics[p.basic], !p.last) && !knob[p.basic] => {
                        pieces.push(p.basic);
                        end_node(&basics[p.basic], !p.last)
                    }
                    _ => continue,
                },
                _ => continue,
            };
            let tip = g.nodes[tip_node].centre;
            let (cc, nc) = (g.nodes[c].centre, g.nodes[n].centre);
            if !(into_flat
                && hook_down
                && chords
                && fold_deg < FOLD_MAX_DEG
                && pieces.iter().all(|&i| basics[i].length < KNOB_MAX_RATIO * median)
                && tip[0] > cc[0]
                && tip[1] < nc[1])
            {
                continue;
            }
            for &i in &pieces {
                knob[i] = true;
            }
            let names: Vec<String> = pieces.iter().map(|i| format!("B{i}")).collect();
            let knob_names = names.join("+");
            let mut ids = vec![format!("B{}", a.basic), format!("B{}", h.basic)];
            ids.extend(names);
            log.push(
                Decision::new(
                    Stage::Connect,
                    "heng_gou_fold",
                    ids,
                    lazy_text!(
                        "B{} runs right into corner N{c}, short B{} drops from it to corner N{n}, where the skeleton folds back ({fold_deg:.0}° between the two) into short {knob_names} running up to a free tip right of the corner: a 横钩's pressed corner, {knob_names} taken as its knob, not a stroke",
                        a.basic, h.basic
                    ),
                )
                .angle(fold_deg),
            );
            break;
        }
    }
}
