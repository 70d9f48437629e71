//! Profiling harness (a development aid, not the benchmark): renders every reference character
//! at 256 px once, then runs `extract_image` over all of them REPEATS times and prints the mean
//! time per glyph, so that a profiler (`perf record -g`) sees the extraction only, without the
//! rendering, scoring and digest work of `scribe bench strokes`. With `--distance`, times only
//! the distance transform, on each glyph's work-size binary image. Prints the mean over all
//! passes and the fastest pass (the least disturbed on a shared host).
//! `cargo run --release --example extract_prof -- DATA_DIR [REPEATS] [--distance]`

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
    let mut args: Vec<String> = std::env::args().collect();
    let distance_only = args.iter().any(|a| a == "--distance");
    args.retain(|a| a != "--distance");
    let Some(dir) = args.get(1) else {
        eprintln!("usage: extract_prof DATA_DIR [REPEATS] [--distance]");
        std::process::exit(2);
    };
    let repeats: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let dir = Path::new(dir);
    let cfg = ExtractionConfig::default();
    let chars = list_chars(dir).unwrap_or_default();
    let imgs: Vec<DynamicImage> = chars
        .iter()
        .filter_map(|&c| load_char(dir, c).ok())
        .map(|rc| DynamicImage::ImageLuma8(render_char(&rc, 256)))
        .collect();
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
