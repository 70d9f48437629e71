//! The stroke benchmark scorer, exactly as strokes-benchmark.md §4.2: both sides in image px
//! (y down), every stroke resampled by arc length to 32 points, cost
//! `c(p, g) = min(mean‖pᵢ − gᵢ‖, mean‖rev(p)ᵢ − gᵢ‖)`, Hungarian matching (kuhn_munkres on
//! centi-pixel integers, padded square with a miss cost), a pair counts when `c ≤ τ`.

use pathfinding::kuhn_munkres::kuhn_munkres_min;
use pathfinding::matrix::Matrix;
use serde::Serialize;

use super::{dist, polyline_length};

/// Points per resampled stroke.
pub const N_RESAMPLE: usize = 32;

/// Resamples a polyline to `n` points equally spaced by arc length (a single point is repeated).
pub fn resample_n(p: &[[f64; 2]], n: usize) -> Vec<[f64; 2]> {
    if p.is_empty() {
        return vec![[0.0, 0.0]; n];
    }
    let len = polyline_length(p);
    if p.len() == 1 || len == 0.0 {
        return vec![p[0]; n];
    }
    let mut out = Vec::with_capacity(n);
    let mut j = 0;
    let mut acc = 0.0;
    for k in 0..n {
        let s = len * k as f64 / (n - 1) as f64;
        while j + 2 < p.len() && acc + dist(p[j], p[j + 1]) < s {
            acc += dist(p[j], p[j + 1]);
            j += 1;
        }
        let seg = dist(p[j], p[j + 1]);
        let t = if seg > 0.0 { ((s - acc) / seg).clamp(0.0, 1.0) } else { 0.0 };
        out.push([p[j][0] + t * (p[j + 1][0] - p[j][0]), p[j][1] + t * (p[j + 1][1] - p[j][1])]);
    }
    out
}

fn mean_dist(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| dist(*p, *q)).sum::<f64>() / a.len() as f64
}

/// The score of one character.
#[derive(Debug, Clone, Default, Serialize)]
pub struct CharScore {
    /// Predicted strokes.
    pub n_pred: usize,
    /// Reference strokes.
    pub n_gt: usize,
    /// Matched pairs (cost ≤ τ).
    pub matched: usize,
    /// Matched pairs with the predicted direction right (forward cost ≤ reverse cost).
    pub direction_ok: usize,
    /// Ordered pairs of matched strokes.
    pub order_pairs: usize,
    /// Of those, pairs in the reference's order.
    pub order_ok: usize,
    /// Mean distance of each matched pair, px.
    pub distances: Vec<f64>,
    /// Start-point error of each matched pair, px.
    pub start_errors: Vec<f64>,
    /// Count equal, all matched, order exact, every direction right.
    pub perfect: bool,
    /// Order of matched strokes exactly the reference's.
    pub order_exact: bool,
}

/// Scores predicted strokes against reference strokes (both image px, writing order and
/// direction) with threshold `tau` px.
pub fn score_char(pred: &[Vec<[f64; 2]>], gt: &[Vec<[f64; 2]>], tau: f64) -> CharScore {
    let rp: Vec<Vec<[f64; 2]>> = pred.iter().map(|p| resample_n(p, N_RESAMPLE)).collect();
    let rg: Vec<Vec<[f64; 2]>> = gt.iter().map(|g| resample_n(g, N_RESAMPLE)).collect();
    let (np, ng) = (rp.len(), rg.len());
    let mut s = CharScore { n_pred: np, n_gt: ng, ..Default::default() };
    if np == 0 || ng == 0 {
        s.perfect = np == ng;
        s.order_exact = true;
        return s;
    }
    // cost[i][j], forward and reverse.
    let mut fwd = vec![vec![0.0; ng]; np];
    let mut rev = vec![vec![0.0; ng]; np];
    for i in 0..np {
        let r: Vec<[f64; 2]> = rp[i].iter().rev().copied().collect();
        for j in 0..ng {
            fwd[i][j] = mean_dist(&rp[i], &rg[j]);
            rev[i][j] = mean_dist(&r, &rg[j]);
        }
    }
    let n = np.max(ng);
    let miss = (tau * 100.0).round() as i64 + 1;
    let mut m = Matrix::new(n, n, miss);
    for i in 0..np {
        for j in 0..ng {
            m[(i, j)] = (fwd[i][j].min(rev[i][j]) * 100.0).round() as i64;
        }
    }
    let (_, assign) = kuhn_munkres_min(&m);
    // pairs (gt index, pred index)
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for (i, &j) in assign.iter().enumerate() {
        if i < np && j < ng {
            let c = fwd[i][j].min(rev[i][j]);
            if c <= tau {
                pairs.push((j, i));
                s.distances.push(c);
                if fwd[i][j] <= rev[i][j] {
                    s.direction_ok += 1;
                }
                s.start_errors.push(dist(rp[i][0], rg[j][0]));
            }
        }
    }
    s.matched = pairs.len();
    pairs.sort();
    for a in 0..pairs.len() {
        for b in a + 1..pairs.len() {
            s.order_pairs += 1;
            if pairs[a].1 < pairs[b].1 {
                s.order_ok += 1;
            }
        }
    }
    s.order_exact = s.order_ok == s.order_pairs;
    s.perfect = np == ng && s.matched == ng && s.order_exact && s.direction_ok == s.matched;
    s
}

/// Aggregate metrics over many characters.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    /// Characters scored.
    pub chars: usize,
    /// Share of characters with the right stroke count.
    pub count_exact: f64,
    /// Matched / predicted strokes.
    pub precision: f64,
    /// Matched / reference strokes.
    pub recall: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
    /// Matched strokes with the right direction / matched.
    pub direction_acc: f64,
    /// Ordered pairs of matched strokes in reference order / all such pairs (pooled).
    pub order_pair_acc: f64,
    /// Share of characters whose matched strokes are in exactly the reference order.
    pub order_exact: f64,
    /// Share of perfect characters.
    pub char_perfect: f64,
    /// Mean distance of matched strokes, px.
    pub dist_mean_px: f64,
    /// 95th percentile of it, px.
    pub dist_p95_px: f64,
    /// Mean start-point error of matched strokes, px.
    pub start_err_mean_px: f64,
}

/// Pools character scores.
pub fn summarize(scores: &[&CharScore]) -> Summary {
    let chars = scores.len();
    if chars == 0 {
        return Summary::default();
    }
    let sum = |f: &dyn Fn(&CharScore) -> usize| scores.iter().map(|s| f(s)).sum::<usize>() as f64;
    let (np, ng, m) = (sum(&|s| s.n_pred), sum(&|s| s.n_gt), sum(&|s| s.matched));
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    let precision = ratio(m, np);
    let recall = ratio(m, ng);
    let mut d: Vec<f64> = scores.iter().flat_map(|s| s.distances.iter().copied()).collect();
    d.sort_by(f64::total_cmp);
    let st: Vec<f64> = scores.iter().flat_map(|s| s.start_errors.iter().copied()).collect();
    Summary {
        chars,
        count_exact: ratio(scores.iter().filter(|s| s.n_pred == s.n_gt).count() as f64, chars as f64),
        precision,
        recall,
        f1: ratio(2.0 * precision * recall, precision + recall),
        direction_acc: ratio(sum(&|s| s.direction_ok), m),
        order_pair_acc: ratio(sum(&|s| s.order_ok), sum(&|s| s.order_pairs)),
        order_exact: ratio(scores.iter().filter(|s| s.order_exact).count() as f64, chars as f64),
        char_perfect: ratio(scores.iter().filter(|s| s.perfect).count() as f64, chars as f64),
        dist_mean_px: ratio(d.iter().sum(), d.len() as f64),
        dist_p95_px: d
            .get(((d.len() as f64 * 0.95) as usize).min(d.len().saturating_sub(1)))
            .copied()
            .unwrap_or(0.0),
        start_err_mean_px: ratio(st.iter().sum(), st.len() as f64),
    }
}
