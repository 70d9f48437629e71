//! `scribe bench strokes --data DIR [--size 256] [--json] [--limit N]`: renders every reference
//! character's outlines, extracts its strokes and scores them against the reference medians
//! (strokes-benchmark.md §4.2), overall, per stroke-count bucket and for a held-out split
//! (every 5th character, never used for tuning); measures extraction throughput on one thread.
//! The clocks (wall, and the thread's CPU time, which other processes on the machine do not
//! inflate) run around `extract_image` only (image → strokes), not around loading or rendering
//! the reference glyph or scoring. `--stages` adds a second, separately timed pass that calls the
//! pipeline's steps one by one and prints the mean time of each. The output digest (FNV-1a over
//! every character's `--json` document, binary and skeleton images) shows that a faster build
//! gives byte-identical results.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args as ClapArgs;
use image::DynamicImage;

use super::Context;
use super::bench::thread_cpu_s;
use crate::command::{CommandError, CommandResult};
use crate::glyph::{self, PrepareTimes, lap};
use crate::profile::ExtractionConfig;
use crate::strokes::degrade::{change_weight, scan_like};
use crate::strokes::font::GlyphFont;
use crate::strokes::reference::{jitter_rotation_deg, list_chars, load_char, render_char_rotated, rotate_px};
use crate::strokes::score::{CharScore, Summary, score_char, summarize};
use crate::strokes::{connect, order, refine, trace};

/// Arguments of `scribe bench strokes`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Reference data folder (chars/<hex>.json, set.txt), e.g. ../shared/data/hanzi.
    #[arg(long)]
    pub data: PathBuf,
    /// Render size S, px (τ = 0.05·S).
    #[arg(long, default_value_t = 256)]
    pub size: u32,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Only the first N characters.
    #[arg(long)]
    pub limit: Option<usize>,
    /// Also print each character's line.
    #[arg(long)]
    pub verbose: bool,
    /// Only these characters (e.g. `--chars 中十永`); with `--verbose` every decision is printed.
    #[arg(long)]
    pub chars: Option<String>,
    /// Write each character's extracted strokes as `<DIR>/<hex>.png` (see `scribe extract --png`).
    #[arg(long, value_name = "DIR")]
    pub dump: Option<PathBuf>,
    /// Also time each pipeline step (a second pass, not counted in the throughput).
    #[arg(long)]
    pub stages: bool,
    /// Robustness: rotate each glyph (and its reference medians) by this many degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub rotate_deg: f64,
    /// Robustness: also rotate each glyph by its own angle drawn uniformly from ±this many
    /// degrees (seeded by the character and `--jitter-seed`), on top of `--rotate-deg`: the same
    /// glyphs on a slightly different pixel grid, which shows how much a figure owes to the exact
    /// raster it was developed on. The angles come from `fastrand`'s generator (the version
    /// pinned in Cargo.lock); added to `--rotate-deg`, they may pass ±180°, which is harmless.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub jitter_deg: f64,
    /// Seed of `--jitter-deg` (another seed, another draw of angles; no effect without it).
    #[arg(long, default_value_t = 0)]
    pub jitter_seed: u64,
    /// Robustness: strokes this many px thicker on each side (negative: thinner).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub weight_px: i32,
    /// Robustness: scan-like image (grey ink on unevenly lit paper) with Gaussian noise of this
    /// many grey levels (seeded per character); 0 = clean black on white.
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Render each character from this TrueType/OpenType font (`.ttf`, `.otf`, `.ttc`) instead
    /// of the reference outlines, e.g. /usr/share/fonts/truetype/arphic-gkai00mp/gkai00mp.ttf
    /// (AR PL KaitiM GB); characters the font lacks are skipped and counted.
    #[arg(long, value_name = "FILE")]
    pub font: Option<PathBuf>,
    /// Face of a font collection (`--font x.ttc`).
    #[arg(long, default_value_t = 0)]
    pub font_index: u32,
    /// Skip the characters listed in this file (e.g. ../shared/data/hanzi/set.txt, to score only
    /// characters outside the development set).
    #[arg(long, value_name = "FILE")]
    pub exclude: Option<PathBuf>,
}

/// The rotation of character `ch`, degrees clockwise on screen: `--rotate-deg` plus, with
/// `--jitter-deg`, the character's own seeded draw from ±`jitter_deg`.
fn rotation_deg(args: &Args, ch: char) -> f64 {
    if args.jitter_deg == 0.0 {
        return args.rotate_deg;
    }
    args.rotate_deg + jitter_rotation_deg(ch, args.jitter_deg, args.jitter_seed)
}

/// The reference character rendered at `args.size` with the robustness options applied
/// (rotation by `rotate_deg`, stroke weight, scan-like noise), black ink on white unless
/// `--noise`. From `font` when given (`None` when it lacks the character).
fn degraded(
    rc: &crate::strokes::reference::RefChar,
    font: Option<&GlyphFont>,
    args: &Args,
    rotate_deg: f64,
) -> Option<image::GrayImage> {
    let img = match font {
        Some(f) => f.render(rc.ch, args.size, rotate_deg)?,
        None => render_char_rotated(rc, args.size, rotate_deg),
    };
    let img = if args.weight_px != 0 { change_weight(&img, args.weight_px) } else { img };
    Some(if args.noise > 0.0 { scan_like(&img, args.noise, rc.ch as u64) } else { img })
}

/// 64-bit FNV-1a, a stable digest of the extraction output.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// Summed time of each step of the staged pass, s.
#[derive(Default)]
struct StageTimes {
    prepare: PrepareTimes,
    graph_s: f64,
    trace_s: f64,
    connect_s: f64,
    order_s: f64,
    refine_s: f64,
    images_s: f64,
}

impl StageTimes {
    /// Runs the steps of `extract_image` one by one (as `strokes::extract_owned_glyph` does),
    /// timing each.
    fn run(&mut self, img: &DynamicImage, cfg: &ExtractionConfig) {
        let Ok(g) = glyph::prepare_timed(img, cfg, &mut self.prepare) else {
            return;
        };
        let mut t = Instant::now();
        let mut log = vec![crate::strokes::deskew_decision(&g)];
        let graph = crate::strokes::build_graph(&g, cfg, &mut log);
        self.graph_s += lap(&mut t);
        let mut basics = trace::trace(&graph, &g.distance, &g.upright_from_work, &mut log);
        self.trace_s += lap(&mut t);
        if basics.is_empty() {
            return;
        }
        let strokes = connect::connect(&graph, &g.distance, &basics, cfg, &mut log);
        self.connect_s += lap(&mut t);
        let strokes = order::order(strokes, &basics, cfg, &mut log);
        self.order_s += lap(&mut t);
        let mut strokes =
            refine::refine(strokes, &crate::strokes::refine_input(&g, &graph, &basics), &mut log);
        self.refine_s += lap(&mut t);
        crate::strokes::to_input_frame(&g.image_from_upright, &mut strokes, &mut basics, &mut log);
        std::hint::black_box((g.binary.into_gray(), g.skeleton.into_gray(), strokes));
        self.images_s += lap(&mut t);
    }

    fn steps(&self) -> Vec<(&'static str, f64)> {
        let mut v = self.prepare.steps().to_vec();
        v.extend([
            ("graph", self.graph_s),
            ("trace", self.trace_s),
            ("connect", self.connect_s),
            ("order", self.order_s),
            ("refine", self.refine_s),
            ("output images", self.images_s),
        ]);
        v
    }
}

const BUCKETS: [(usize, usize, &str); 5] =
    [(1, 3, "1-3"), (4, 6, "4-6"), (7, 9, "7-9"), (10, 13, "10-13"), (14, 99, "14+")];

/// Runs `scribe bench strokes`.
/// The robustness options in force, for the summary line ("" when none).
fn degradation_text(args: &Args, font: Option<&GlyphFont>) -> String {
    let mut parts = Vec::new();
    if let Some(f) = font {
        parts.push(format!("rendered from the font {}", f.name()));
    }
    if args.rotate_deg != 0.0 {
        parts.push(format!("rotated {}°", args.rotate_deg));
    }
    if args.jitter_deg != 0.0 {
        parts.push(format!("each rotated by a seeded ±{}° (seed {})", args.jitter_deg, args.jitter_seed));
    }
    if args.weight_px != 0 {
        parts.push(format!("stroke weight {:+} px", args.weight_px));
    }
    if args.noise > 0.0 {
        parts.push(format!("scan-like, noise σ {} grey levels", args.noise));
    }
    if parts.is_empty() { String::new() } else { format!(" ({})", parts.join(", ")) }
}

pub fn run(args: &Args, ctx: &Context) -> CommandResult {
    let cfg = &ctx.profile.extraction;
    if !(args.rotate_deg.is_finite() && args.rotate_deg.abs() <= 180.0) {
        return Err(CommandError::input(format!(
            "--rotate-deg must be within ±180, got {}",
            args.rotate_deg
        )));
    }
    if !(args.jitter_deg.is_finite() && (0.0..=45.0).contains(&args.jitter_deg)) {
        return Err(CommandError::input(format!("--jitter-deg must be in [0, 45], got {}", args.jitter_deg)));
    }
    if !(args.noise.is_finite() && (0.0..=255.0).contains(&args.noise)) {
        return Err(CommandError::input(format!(
            "--noise must be in [0, 255] grey levels, got {}",
            args.noise
        )));
    }
    if args.weight_px.abs() > 32 {
        return Err(CommandError::input(format!("--weight-px must be within ±32, got {}", args.weight_px)));
    }
    if let Some(dir) = &args.dump {
        std::fs::create_dir_all(dir)
            .map_err(|e| CommandError::input(format!("--dump {}: {e}", dir.display())))?;
    }
    let font = match &args.font {
        Some(p) => Some(GlyphFont::open(p, args.font_index).map_err(CommandError::input)?),
        None => None,
    };
    let mut chars = list_chars(&args.data).map_err(CommandError::input)?;
    if let Some(only) = &args.chars {
        chars = only.chars().filter(|c| !c.is_whitespace()).collect();
    }
    if let Some(path) = &args.exclude {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CommandError::input(format!("--exclude {}: {e}", path.display())))?;
        let skip: std::collections::HashSet<char> = text.chars().filter(|c| !c.is_whitespace()).collect();
        chars.retain(|c| !skip.contains(c));
    }
    if let Some(n) = args.limit {
        chars.truncate(n);
    }
    if chars.is_empty() {
        return Err(CommandError::input(format!("no characters in {}", args.data.display())));
    }
    let tau = 0.05 * args.size as f64;
    let mut scores: Vec<(char, usize, CharScore)> = Vec::new();
    let mut failures = 0usize;
    let mut not_in_font = 0usize;
    let mut extract_s = 0.0f64;
    let mut extract_cpu_s = 0.0f64;
    let mut digest = Fnv::new();
    let mut stages = StageTimes::default();
    let total = chars.len();
    let mut err = std::io::stderr();
    for (i, &ch) in chars.iter().enumerate() {
        let rc = load_char(&args.data, ch).map_err(CommandError::input)?;
        let rotate_deg = rotation_deg(args, ch);
        let Some(img) = degraded(&rc, font.as_ref(), args, rotate_deg) else {
            not_in_font += 1;
            if i + 1 == total {
                let _ = write!(err, "\r[{}] {}/{} chars", "#".repeat(30), total, total);
            }
            continue;
        };
        let img = DynamicImage::ImageLuma8(img);
        let gt: Vec<Vec<[f64; 2]>> =
            rc.medians_px(args.size).iter().map(|m| rotate_px(m, args.size, rotate_deg)).collect();
        let (t0, c0) = (Instant::now(), thread_cpu_s());
        let res = crate::strokes::extract_image(&img, cfg);
        extract_s += t0.elapsed().as_secs_f64();
        extract_cpu_s += thread_cpu_s() - c0;
        if args.stages {
            stages.run(&img, cfg);
        }
        digest.write(&(ch as u32).to_le_bytes());
        match &res {
            Ok(ex) => {
                digest.write(ex.to_json_string().unwrap_or_default().as_bytes());
                for im in [&ex.binary, &ex.skeleton].into_iter().flatten() {
                    digest.write(&im.width().to_le_bytes());
                    digest.write(im.as_raw());
                }
            }
            Err(e) => digest.write(e.to_string().as_bytes()),
        }
        let pred: Vec<Vec<[f64; 2]>> = match res {
            Ok(ex) => {
                if args.verbose && args.chars.is_some() {
                    for d in &ex.decisions {
                        let _ = writeln!(err, "  [{:?}] {}", d.stage, d.text);
                    }
                }
                if let Some(dir) = &args.dump {
                    let png = super::extract::draw_strokes(&img.to_luma8(), &ex.strokes);
                    let path = dir.join(format!("{:x}.png", ch as u32));
                    png.save(&path)
                        .map_err(|e| CommandError::runtime(format!("--dump {}: {e}", path.display())))?;
                }
                ex.strokes.into_iter().map(|s| s.points_px).collect()
            }
            Err(_) => {
                failures += 1;
                Vec::new()
            }
        };
        let s = score_char(&pred, &gt, tau);
        if args.verbose {
            let _ = writeln!(
                err,
                "{ch} U+{:04X} gt {} pred {} matched {} dir {} order {}/{}{}",
                ch as u32,
                s.n_gt,
                s.n_pred,
                s.matched,
                s.direction_ok,
                s.order_ok,
                s.order_pairs,
                if s.perfect { " perfect" } else { "" }
            );
        }
        scores.push((ch, i, s));
        if (i + 1) % 25 == 0 || i + 1 == total {
            let done = (i + 1) * 30 / total;
            let _ =
                write!(err, "\r[{}{}] {}/{} chars", "#".repeat(done), ".".repeat(30 - done), i + 1, total);
            let _ = err.flush();
        }
    }
    let _ = writeln!(err);
    // Characters extracted (all of them unless the font lacks some).
    let total = scores.len().max(1);
    let all: Vec<&CharScore> = scores.iter().map(|s| &s.2).collect();
    let held: Vec<&CharScore> = scores.iter().filter(|s| s.1 % 5 == 4).map(|s| &s.2).collect();
    let tune: Vec<&CharScore> = scores.iter().filter(|s| s.1 % 5 != 4).map(|s| &s.2).collect();
    let glyphs_per_s = total as f64 / extract_s.max(1e-9);
    let glyphs_per_cpu_s = total as f64 / extract_cpu_s.max(1e-9);
    let buckets: Vec<(&str, Summary)> = BUCKETS
        .iter()
        .map(|&(lo, hi, name)| {
            let v: Vec<&CharScore> = all.iter().copied().filter(|s| s.n_gt >= lo && s.n_gt <= hi).collect();
            (name, summarize(&v))
        })
        .collect();
    let s_all = summarize(&all);
    let s_held = summarize(&held);
    let s_tune = summarize(&tune);
    let digest = format!("{:016x}", digest.0);
    let stage_ms: Vec<(&str, f64)> =
        stages.steps().into_iter().map(|(n, s)| (n, 1000.0 * s / total as f64)).collect();
    if args.json {
        let mut doc = serde_json::json!({
            "size": args.size, "tau_px": tau, "chars": scores.len(), "failures": failures,
            "not_in_font": not_in_font, "font": font.as_ref().map(|f| f.name()),
            "rotate_deg": args.rotate_deg, "jitter_deg": args.jitter_deg, "jitter_seed": args.jitter_seed, "weight_px": args.weight_px, "noise": args.noise,
            "glyphs_per_s": glyphs_per_s, "glyphs_per_cpu_s": glyphs_per_cpu_s, "output_digest": digest,
            "all": s_all, "tuning_split": s_tune, "held_out": s_held,
            "buckets": buckets.iter().map(|(n, s)| serde_json::json!({"strokes": n, "summary": s})).collect::<Vec<_>>(),
        });
        if args.stages {
            doc["stage_ms"] =
                stage_ms.iter().map(|&(n, ms)| serde_json::json!({"stage": n, "ms": ms})).collect();
        }
        println!("{doc}");
        return Ok(());
    }
    println!(
        "stroke extraction: {} characters at {} px, τ = {tau:.1} px, {failures} extraction failures{}",
        scores.len(),
        args.size,
        degradation_text(args, font.as_ref())
    );
    if not_in_font > 0 {
        println!("{not_in_font} characters skipped: not in the font");
    }
    println!("{}", header());
    println!("{}", row("all", &s_all));
    println!("{}", row("tuning 4/5", &s_tune));
    println!("{}", row("held-out 1/5", &s_held));
    for (n, s) in &buckets {
        println!("{}", row(&format!("strokes {n}"), s));
    }
    if args.stages {
        println!("mean time per glyph and step (separate pass):");
        for (n, ms) in &stage_ms {
            println!("  {n:<20} {ms:>8.4} ms");
        }
        println!("  {:<20} {:>8.4} ms", "sum", stage_ms.iter().map(|s| s.1).sum::<f64>());
    }
    println!("output digest: {digest}");
    println!(
        "throughput: {glyphs_per_s:.0} glyphs/s (extraction only, one thread, {:.3} ms per glyph; \
         by thread CPU time {glyphs_per_cpu_s:.0} glyphs/s, {:.3} ms)",
        1000.0 * extract_s / total as f64,
        1000.0 * extract_cpu_s / total as f64
    );
    Ok(())
}

fn header() -> String {
    format!(
        "{:<14} {:>5} {:>7} {:>6} {:>6} {:>6} {:>7} {:>7} {:>7} {:>7} {:>6} {:>6}",
        "set", "chars", "count=", "prec", "recall", "f1", "dir", "order", "ord=", "perfect", "mean", "p95"
    )
}

fn row(name: &str, s: &Summary) -> String {
    format!(
        "{:<14} {:>5} {:>7.3} {:>6.3} {:>6.3} {:>6.3} {:>7.3} {:>7.3} {:>7.3} {:>7.3} {:>6.2} {:>6.2}",
        name,
        s.chars,
        s.count_exact,
        s.precision,
        s.recall,
        s.f1,
        s.direction_acc,
        s.order_pair_acc,
        s.order_exact,
        s.char_perfect,
        s.dist_mean_px,
        s.dist_p95_px
    )
}
