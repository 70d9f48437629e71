//! Profiling harness (a development aid, not the benchmark): renders every reference character
//! at 256 px once, then runs `extract_image` over all of them REPEATS times and prints the mean
//! time per glyph, so that a profiler (`perf record -g`) sees the extraction only, without the
//! rendering, scoring and digest work of `scribe bench strokes`. With `--distance`, times only
//! the distance transform, on each glyph's work-size binary image. Prints the mean over all
//! passes and the fastest pass (the least disturbed on a shared host). With `--stroke-stages`,
//! times the stroke stages (graph, trace, connect, order, refine) alone: each glyph is prepared
//! once, each stage runs REPEATS times on the same input and its fastest run counts (a run
//! disturbed by another process on a shared host does not), printed as the mean, over the glyphs
//! that give strokes, of each glyph's fastest run, ms; the repeats see warm caches, so the figures suit comparing two builds, not the
//! benchmark's throughput.
//! `cargo run --release --example extract_prof -- DATA_DIR [REPEATS] [--distance | --stroke-stages]`

use std::path::Path;
use std::time::Instant;

use image::DynamicImage;
use scribe::profile::ExtractionConfig;
use scribe::strokes::extract_image;
use scribe::strokes::reference::{list_chars, load_char, render_char};

/// The binary's allocator, so that the profile matches `scribe bench strokes`.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    const USAGE: &str = "usage: extract_prof DATA_DIR [REPEATS] [--distance | --stroke-stages]";
    let usage = |why: &str| -> ! {
        eprintln!("extract_prof: {why}\n{USAGE}");
        std::process::exit(2);
    };
    let mut args: Vec<String> = std::env::args().collect();
    let distance_only = args.iter().any(|a| a == "--distance");
    let stroke_stages = args.iter().any(|a| a == "--stroke-stages");
    if distance_only && stroke_stages {
        usage("--distance and --stroke-stages exclude each other");
    }
    args.retain(|a| a != "--distance" && a != "--stroke-stages");
    if let Some(bad) = args.iter().skip(1).find(|a| a.starts_with("--")) {
        usage(&format!("unknown option {bad}"));
    }
    let Some(dir) = args.get(1) else { usage("no DATA_DIR") };
    let repeats: usize = match args.get(2) {
        None => 5,
        Some(s) => match s.parse() {
            Ok(n) if n > 0 => n,
            _ => usage(&format!("REPEATS must be a positive whole number, got {s}")),
        },
    };
    let dir = Path::new(dir);
    let cfg = ExtractionConfig::default();
    let chars = match list_chars(dir) {
        Ok(c) if !c.is_empty() => c,
        Ok(_) => usage(&format!("no characters in {}", dir.display())),
        Err(e) => usage(&e.to_string()),
    };
    let imgs: Vec<DynamicImage> = chars
        .iter()
        .filter_map(|&c| load_char(dir, c).ok())
        .map(|rc| DynamicImage::ImageLuma8(render_char(&rc, 256)))
        .collect();
    if stroke_stages {
        time_stroke_stages(&imgs, &cfg, repeats.max(1));
        return;
    }
    if distance_only {
        let bins: Vec<_> =
            imgs.iter().filter_map(|i| scribe::glyph::prepare(i, &cfg).ok()).map(|g| g.binary).collect();
        let t0 = Instant::now();
        for _ in 0..repeats {
            for b in &bins {
                std::hint::black_box(scribe::glyph::distance_transform(b));
            }
        }
        let s = t0.elapsed().as_secs_f64();
        println!("distance: {:.4} ms per glyph", 1000.0 * s / (repeats * bins.len()) as f64);
        return;
    }
    let t0 = Instant::now();
    let mut n = 0usize;
    // The fastest pass over all glyphs: on a shared host, the pass least disturbed.
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let tp = Instant::now();
        for img in &imgs {
            std::hint::black_box(extract_image(img, &cfg).is_ok());
            n += 1;
        }
        best = best.min(tp.elapsed().as_secs_f64());
    }
    let s = t0.elapsed().as_secs_f64();
    let per = imgs.len().max(1) as f64;
    println!(
        "{n} extractions, {:.4} ms per glyph, {:.0} glyphs/s; fastest pass {:.4} ms per glyph, {:.0} glyphs/s",
        1000.0 * s / n as f64,
        n as f64 / s,
        1000.0 * best / per,
        per / best
    );
}

/// Seconds of the fastest of `repeats` runs of `f` on a fresh copy of its input (`make`, not
/// timed); the last output.
fn fastest<I, O>(repeats: usize, make: impl Fn() -> I, f: impl Fn(I) -> O) -> (f64, O) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..repeats {
        let input = make();
        let t = Instant::now();
        let o = std::hint::black_box(f(input));
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(o);
    }
    (best, out.expect("at least one repeat"))
}

/// `--stroke-stages`: the fastest of `repeats` runs of each stroke stage per glyph, summed.
fn time_stroke_stages(imgs: &[DynamicImage], cfg: &ExtractionConfig, repeats: usize) {
    use scribe::strokes::{connect, order, refine, refine_input, trace};
    let mut sum = [0.0f64; 5];
    let mut n = 0usize;
    for img in imgs {
        let Ok(g) = scribe::glyph::prepare(img, cfg) else { continue };
        let mut log0 = vec![scribe::strokes::deskew_decision(&g)];
        log0.extend(scribe::strokes::smooth_decision(&g));
        log0.extend(scribe::strokes::pen_decision(&g));
        let (tg, (graph, log)) = fastest(
            repeats,
            || log0.clone(),
            |mut log| {
                let gr = scribe::strokes::build_graph(&g, cfg, &mut log);
                (gr, log)
            },
        );
        let (tt, (basics, log)) = fastest(
            repeats,
            || log.clone(),
            |mut log| (trace::trace(&graph, &g.distance, &g.upright_from_work, &mut log), log),
        );
        if basics.is_empty() {
            continue;
        }
        let (tc, (strokes, log)) = fastest(
            repeats,
            || log.clone(),
            |mut log| (connect::connect(&graph, &g.distance, &basics, cfg, &mut log), log),
        );
        let (to, (strokes, log)) = fastest(
            repeats,
            || (strokes.clone(), log.clone()),
            |(s, mut log)| (order::order(s, &basics, cfg, &mut log), log),
        );
        let input = refine_input(&g, &graph, &basics);
        let (tr, _) = fastest(
            repeats,
            || (strokes.clone(), log.clone()),
            |(s, mut log)| (refine::refine(s, &input, &mut log), log),
        );
        for (acc, t) in sum.iter_mut().zip([tg, tt, tc, to, tr]) {
            *acc += t;
        }
        n += 1;
    }
    let per = |s: f64| 1000.0 * s / n.max(1) as f64;
    println!(
        "{n} glyphs, fastest of {repeats} per stage, ms per glyph: graph {:.4} trace {:.4} connect {:.4} order {:.4} refine {:.4} sum {:.4}",
        per(sum[0]),
        per(sum[1]),
        per(sum[2]),
        per(sum[3]),
        per(sum[4]),
        per(sum.iter().sum())
    );
}
