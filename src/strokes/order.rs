//! Writing order. The paper's rule is the base: strokes are taken top-to-bottom, left-to-right by
//! their start point (key `y + 0.5·x`, image px). With `order_rules` the standard rules are
//! added as constraints: a flat horizontal is written before a stroke that crosses it
//! (十, 中, 丰), and of two strokes starting at the same point the one that turns (横折 of a
//! frame) comes after the other (口). Constraints are resolved by a topological sort that, among
//! the strokes whose predecessors are written, takes the smallest key (a cycle falls back to the
//! key).

use super::decision::{Decision, Stage};
use super::trace::BasicStroke;
use super::{Stroke, dist};
use crate::profile::ExtractionConfig;

fn key(s: &Stroke) -> f64 {
    let p = s.points_px.first().copied().unwrap_or([0.0, 0.0]);
    p[1] + 0.5 * p[0]
}

/// Mean width of a stroke, px.
fn width(s: &Stroke) -> f64 {
    if s.width_px.is_empty() { 1.0 } else { s.width_px.iter().sum::<f64>() / s.width_px.len() as f64 }
}

/// Where `a` and `b` cross (segment intersection), with the index along each.
fn crossing(a: &Stroke, b: &Stroke) -> Option<(usize, usize)> {
    let step = 3;
    let pa: Vec<(usize, [f64; 2])> = a.points_px.iter().copied().enumerate().step_by(step).collect();
    let pb: Vec<(usize, [f64; 2])> = b.points_px.iter().copied().enumerate().step_by(step).collect();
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

fn is_flat(d: [f64; 2]) -> bool {
    d[0].abs() > 0.0 && d[1].abs() < 0.3 * d[0].abs()
}

fn interior(s: &Stroke, i: usize, margin: f64) -> bool {
    let n = s.points_px.len();
    let before = super::polyline_length(&s.points_px[..=i.min(n - 1)]);
    let after = super::polyline_length(&s.points_px[i.min(n - 1)..]);
    before > margin && after > margin
}

/// Whether a stroke's first piece is a flat horizontal followed by a turn (横折).
fn turns(s: &Stroke) -> bool {
    s.kind.contains('折') || (s.basic.len() > 1 && s.kind != "line")
}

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
                let w = 0.5 * (width(a) + width(b));
                if let Some((ia, ib)) = crossing(a, b) {
                    let reach = (1.5 * w).max(8.0) as usize;
                    let da = local_dir(a, ia, reach);
                    let db = local_dir(b, ib, reach);
                    let (fa, fb) = (is_flat(da), is_flat(db));
                    if fa && !fb && interior(b, ib, w) && interior(a, ia, 0.5 * w) {
                        before[j].push((i, "horizontal_before_crossing"));
                        continue;
                    } else if fb && !fa && interior(a, ia, w) && interior(b, ib, 0.5 * w) {
                        before[i].push((j, "horizontal_before_crossing"));
                        continue;
                    }
                }
                let (sa, sb) = (a.points_px[0], b.points_px[0]);
                if dist(sa, sb) < 1.5 * w {
                    match (turns(a), turns(b)) {
                        (true, false) => before[i].push((j, "frame_side_before_turn")),
                        (false, true) => before[j].push((i, "frame_side_before_turn")),
                        _ => {}
                    }
                }
            }
        }
    }
    let keys: Vec<f64> = strokes.iter().map(key).collect();
    let mut done = vec![false; n];
    let mut out_idx = Vec::with_capacity(n);
    for step in 0..n {
        let ready = (0..n).filter(|&i| !done[i] && before[i].iter().all(|&(p, _)| done[p]));
        let pick = ready.min_by(|&a, &b| keys[a].total_cmp(&keys[b]));
        let (i, forced) = match pick {
            Some(i) => (i, false),
            None => {
                let Some(i) = (0..n).filter(|&i| !done[i]).min_by(|&a, &b| keys[a].total_cmp(&keys[b]))
                else {
                    break;
                };
                (i, true)
            }
        };
        done[i] = true;
        out_idx.push(i);
        let rules: Vec<String> = before[i].iter().map(|&(p, r)| format!("after S{p} ({r})")).collect();
        let p0 = strokes[i].points_px.first().copied().unwrap_or([0.0, 0.0]);
        let text = if forced {
            format!(
                "#{}: S{i}, the top-left-most left (rules in a cycle, key y + 0.5x = {:.0})",
                step + 1,
                keys[i]
            )
        } else if rules.is_empty() {
            format!(
                "#{}: S{i}, top-to-bottom/left-to-right by its start ({:.0}, {:.0})",
                step + 1,
                p0[0],
                p0[1]
            )
        } else {
            format!(
                "#{}: S{i}, {} then by its start ({:.0}, {:.0})",
                step + 1,
                rules.join(", "),
                p0[0],
                p0[1]
            )
        };
        log.push(
            Decision::new(
                Stage::Order,
                if forced {
                    "order_cycle"
                } else if rules.is_empty() {
                    "top_down_left_right"
                } else {
                    "order_rules"
                },
                vec![format!("S{i}")],
                text,
            )
            .at(p0),
        );
    }
    let mut slots: Vec<Option<Stroke>> = strokes.into_iter().map(Some).collect();
    out_idx.into_iter().filter_map(|i| slots[i].take()).collect()
}
