//! Stroke-extraction failure classes over a reference set (a development aid, not a benchmark):
//! `cargo run --release --example strokes_diag -- DATA_DIR [chars] [--list CLASS] [--pairs 'order h<h']
//! [--weight-px N] [--size S] [--jitter-deg A [--jitter-seed K]]` (`--weight-px`: strokes N px thicker on
//! each side, < 0 thinner, as in the bench; `--size`: render size, px, 256 by default, τ = 0.05·S and the
//! 5 px tolerances scaled with it; `--jitter-deg`: each glyph and its medians turned by the bench's
//! seeded angle within ±A degrees, the same angle `scribe bench strokes --jitter-deg A` draws)
//! (`--pairs` prints each inversion of that class: the two reference strokes' ends, image px).
//! Matches predicted to reference strokes as the scorer does and classifies every miss: a
//! reference stroke cut into pieces (`split`), a predicted stroke spanning several reference
//! strokes (`merged`), and the order inversions by the shapes of the two strokes.

use std::collections::BTreeMap;
use std::path::Path;

use image::DynamicImage;
use pathfinding::kuhn_munkres::kuhn_munkres_min;
use pathfinding::matrix::Matrix;
use scribe::profile::ExtractionConfig;
use scribe::strokes::degrade::change_weight;
use scribe::strokes::reference::{
    jitter_rotation_deg, list_chars, load_char, render_char_rotated, rotate_px,
};
use scribe::strokes::score::resample_n;
use scribe::strokes::{dist, extract_image, polyline_length};

fn mean_d(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter().zip(b).map(|(p, q)| dist(*p, *q)).sum::<f64>() / a.len() as f64
}

fn cost(p: &[[f64; 2]], g: &[[f64; 2]]) -> (f64, bool) {
    let r: Vec<_> = p.iter().rev().copied().collect();
    let (f, b) = (mean_d(p, g), mean_d(&r, g));
    (f.min(b), f <= b)
}

fn seg_d(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
    dist(p, [a[0] + t * dx, a[1] + t * dy])
}

fn near(p: [f64; 2], g: &[[f64; 2]]) -> f64 {
    g.windows(2).map(|w| seg_d(p, w[0], w[1])).fold(f64::INFINITY, f64::min)
}

/// Shape of a stroke: dot, h, v, pie (撇), na (捺), ti (提), or turning shapes by the turn count;
/// `px_per_256`: the render size over 256 (a dot is shorter than 22 px of a 256 px render).
fn shape(g: &[[f64; 2]], px_per_256: f64) -> String {
    let len = polyline_length(g);
    if len < 22.0 * px_per_256 {
        return "dot".into();
    }
    let r = resample_n(g, 16);
    let mut turns = 0;
    let mut first_turn = None;
    let mut i = 0;
    while i + 4 < r.len() {
        let u = [r[i + 2][0] - r[i][0], r[i + 2][1] - r[i][1]];
        let v = [r[i + 4][0] - r[i + 2][0], r[i + 4][1] - r[i + 2][1]];
        let c = (u[0] * v[0] + u[1] * v[1]) / ((u[0].hypot(u[1]) * v[0].hypot(v[1])).max(1e-9));
        if c < 0.5 {
            turns += 1;
            first_turn.get_or_insert(i);
            i += 4;
        } else {
            i += 1;
        }
    }
    let a = g[0];
    let b = g[g.len() - 1];
    let base = |a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        if dy.abs() < 0.36 * dx.abs() {
            "h"
        } else if dx.abs() < 0.36 * dy.abs() {
            "v"
        } else if dx < 0.0 && dy > 0.0 {
            "pie"
        } else if dx > 0.0 && dy > 0.0 {
            "na"
        } else {
            "ti"
        }
    };
    if turns == 0 {
        base(a, b).into()
    } else {
        let k = first_turn.unwrap_or(0) + 2;
        format!("{}折{}", base(r[0], r[k]), turns)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let data = Path::new(args.get(1).map(String::as_str).unwrap_or("/work/shared/data/hanzi"));
    let mut chars = list_chars(data)?;
    let mut list: Option<String> = None;
    let mut pairs_of: Option<String> = None;
    let mut weight_px = 0i32;
    let mut size = 256u32;
    let (mut jitter_deg, mut jitter_seed) = (0.0f64, 0u64);
    let mut i = 2;
    while i < args.len() {
        if args[i] == "--size" {
            size = args
                .get(i + 1)
                .and_then(|v| v.parse().ok())
                .filter(|&s| s >= 8)
                .ok_or("--size needs a whole number of px, at least 8")?;
            i += 2;
        } else if args[i] == "--weight-px" {
            weight_px =
                args.get(i + 1).and_then(|v| v.parse().ok()).ok_or("--weight-px needs a whole number")?;
            i += 2;
        } else if args[i] == "--jitter-deg" {
            jitter_deg = args
                .get(i + 1)
                .and_then(|v| v.parse().ok())
                .filter(|a: &f64| (0.0..=45.0).contains(a))
                .ok_or("--jitter-deg needs degrees in [0, 45]")?;
            i += 2;
        } else if args[i] == "--jitter-seed" {
            jitter_seed =
                args.get(i + 1).and_then(|v| v.parse().ok()).ok_or("--jitter-seed needs a whole number")?;
            i += 2;
        } else if args[i] == "--pairs" {
            pairs_of = args.get(i + 1).cloned();
            i += 2;
        } else if args[i] == "--list" {
            list = args.get(i + 1).cloned();
            i += 2;
        } else {
            chars = args[i].chars().collect();
            i += 1;
        }
    }
    let cfg = ExtractionConfig::default();
    let (s, tau) = (size, 0.05 * size as f64);
    // The 5 px tolerances below are of a 256 px render.
    let tol = 5.0 * size as f64 / 256.0;
    let mut classes: BTreeMap<String, Vec<char>> = BTreeMap::new();
    let mut add = |k: String, ch: char| {
        classes.entry(k).or_default().push(ch);
    };
    for &ch in &chars {
        let rc = load_char(data, ch)?;
        let deg = jitter_rotation_deg(ch, jitter_deg, jitter_seed);
        let img = DynamicImage::ImageLuma8(change_weight(&render_char_rotated(&rc, s, deg), weight_px));
        let gt: Vec<Vec<[f64; 2]>> = rc.medians_px(s).iter().map(|m| rotate_px(m, s, deg)).collect();
        let pred: Vec<Vec<[f64; 2]>> = match extract_image(&img, &cfg) {
            Ok(ex) => ex.strokes.into_iter().map(|s| s.points_px).collect(),
            Err(_) => Vec::new(),
        };
        let rp: Vec<_> = pred.iter().map(|p| resample_n(p, 32)).collect();
        let rg: Vec<_> = gt.iter().map(|g| resample_n(g, 32)).collect();
        let (np, ng) = (rp.len(), rg.len());
        let n = np.max(ng);
        let mut m = Matrix::new(n, n, (tau * 100.0) as i64 + 1);
        for i in 0..np {
            for j in 0..ng {
                m[(i, j)] = (cost(&rp[i], &rg[j]).0 * 100.0).round() as i64;
            }
        }
        let (_, assign) = kuhn_munkres_min(&m);
        let mut g_of_p = vec![None; np];
        let mut p_of_g = vec![None; ng];
        for (i, &j) in assign.iter().enumerate() {
            if i < np && j < ng && cost(&rp[i], &rg[j]).0 <= tau {
                g_of_p[i] = Some(j);
                p_of_g[j] = Some(i);
            }
        }
        let diff = np as i64 - ng as i64;
        add(format!("count {diff:+}"), ch);
        let shapes: Vec<String> = gt.iter().map(|g| shape(g, size as f64 / 256.0)).collect();
        // Unmatched reference strokes: split into pieces?
        for j in 0..ng {
            if p_of_g[j].is_some() {
                continue;
            }
            let pieces: Vec<usize> = (0..np)
                .filter(|&i| {
                    let close = rp[i].iter().filter(|&&q| near(q, &gt[j]) < tol).count();
                    close as f64 >= 0.75 * 32.0
                })
                .collect();
            let covers = (0..np).any(|i| {
                g_of_p[i].is_none() && {
                    let close = rg[j].iter().filter(|&&q| near(q, &pred[i]) < tol).count();
                    close as f64 >= 0.8 * 32.0
                }
            });
            let k = if pieces.len() >= 2 {
                format!("split {}", shapes[j])
            } else if covers {
                format!("within-merged {}", shapes[j])
            } else if pieces.len() == 1 {
                format!("part-only {}", shapes[j])
            } else {
                format!("miss-other {}", shapes[j])
            };
            add(k, ch);
        }
        // Unmatched predicted strokes spanning several reference strokes.
        for i in 0..np {
            if g_of_p[i].is_some() {
                continue;
            }
            let mut hits: BTreeMap<usize, usize> = BTreeMap::new();
            for &q in &rp[i] {
                let (jb, d) = (0..ng)
                    .map(|j| (j, near(q, &gt[j])))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap_or((0, f64::INFINITY));
                if d < tol {
                    *hits.entry(jb).or_default() += 1;
                }
            }
            let big: Vec<usize> = hits.iter().filter(|e| *e.1 >= 5).map(|e| *e.0).collect();
            let k = if big.len() >= 2 {
                format!("merged {}", big.iter().map(|&j| shapes[j].as_str()).collect::<Vec<_>>().join("+"))
            } else if big.len() == 1 {
                format!("fragment-of {}", shapes[big[0]])
            } else {
                "spurious".to_string()
            };
            add(k, ch);
        }
        // Order inversions among matched.
        let mut pairs: Vec<(usize, usize)> = (0..ng).filter_map(|j| p_of_g[j].map(|i| (j, i))).collect();
        pairs.sort();
        for a in 0..pairs.len() {
            for b in a + 1..pairs.len() {
                if pairs[a].1 > pairs[b].1 {
                    let k = format!("order {}<{}", shapes[pairs[a].0], shapes[pairs[b].0]);
                    if pairs_of.as_deref().is_some_and(|c| k == c) {
                        let (ga, gb) = (&gt[pairs[a].0], &gt[pairs[b].0]);
                        let (ea, eb) = (ga[ga.len() - 1], gb[gb.len() - 1]);
                        println!(
                            "{ch} ref #{} ({:.0},{:.0})->({:.0},{:.0}) before #{} ({:.0},{:.0})->({:.0},{:.0}); written S{} after S{}",
                            pairs[a].0,
                            ga[0][0],
                            ga[0][1],
                            ea[0],
                            ea[1],
                            pairs[b].0,
                            gb[0][0],
                            gb[0][1],
                            eb[0],
                            eb[1],
                            pairs[a].1,
                            pairs[b].1
                        );
                    }
                    add(k, ch);
                }
            }
        }
        // Direction errors.
        for j in 0..ng {
            if let Some(i) = p_of_g[j]
                && !cost(&rp[i], &rg[j]).1
            {
                add(format!("direction {}", shapes[j]), ch);
            }
        }
    }
    if let Some(l) = list {
        for (k, v) in &classes {
            if k.starts_with(&l) {
                let mut u = v.clone();
                u.dedup();
                println!("{k}: {}", u.iter().collect::<String>());
            }
        }
        return Ok(());
    }
    let mut v: Vec<_> = classes.iter().collect();
    v.sort_by_key(|e| std::cmp::Reverse(e.1.len()));
    for (k, cs) in v.iter().take(70) {
        let mut u: Vec<char> = cs.to_vec();
        u.dedup();
        let sample: String = u.iter().take(24).collect();
        println!("{:>5} {:>4} chars  {k:<24} {sample}", cs.len(), u.len());
    }
    Ok(())
}
