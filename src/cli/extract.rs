//! `scribe extract IMAGE [--json] [--png OUT.png] [--edits EDITS.yaml]`: strokes of a glyph image.

use std::path::PathBuf;

use clap::Args as ClapArgs;
use image::{Rgb, RgbImage};

use super::Context;
use crate::command::{CommandError, CommandResult};
use crate::strokes::edit::EditList;
use crate::strokes::{self, Extraction, Stroke};

/// Arguments of `scribe extract`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Glyph image (PNG, JPEG, BMP, TIFF, WebP, GIF, PNM): dark ink on a light background.
    pub image: PathBuf,
    /// Print the strokes as JSON (image px, writing order and direction) instead of a summary.
    #[arg(long)]
    pub json: bool,
    /// Draw the strokes (numbered, coloured, start dots, direction arrows) over the faded glyph.
    #[arg(long, value_name = "OUT.png")]
    pub png: Option<PathBuf>,
    /// Apply these corrections (YAML edit list) on top of the automatic result.
    #[arg(long, value_name = "EDITS.yaml")]
    pub edits: Option<PathBuf>,
}

/// Runs `scribe extract`.
pub fn run(args: &Args, ctx: &Context) -> CommandResult {
    let cfg = &ctx.profile.extraction;
    let img = crate::glyph::load_file(&args.image, cfg.max_pixels).map_err(CommandError::input)?;
    let mut ex = strokes::extract_image(&img, cfg).map_err(CommandError::input)?;
    if let Some(p) = &args.edits {
        let list = EditList::load(p).map_err(CommandError::input)?;
        ex.strokes = list.apply(&ex).map_err(CommandError::input)?;
    }
    if let Some(out) = &args.png {
        let canvas = draw(&img.to_luma8(), &ex);
        canvas.save(out).map_err(CommandError::runtime)?;
    }
    let text = if args.json {
        ex.to_json_string().map_err(CommandError::runtime)? + "\n"
    } else {
        summary(&ex, &args.image.display().to_string())
    };
    // A closed pipe (`| head`) is not an error worth a panic.
    let mut out = std::io::stdout().lock();
    match std::io::Write::write_all(&mut out, text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(CommandError::runtime(e)),
        _ => Ok(()),
    }
}

/// The human summary of an extraction.
pub fn summary(ex: &Extraction, name: &str) -> String {
    let mut s = format!(
        "{name}: {}x{} px, {} strokes from {} basic strokes\n",
        ex.image_width,
        ex.image_height,
        ex.strokes.len(),
        ex.basic_strokes.len()
    );
    for (i, st) in ex.strokes.iter().enumerate() {
        let (a, b) = (
            st.points_px.first().copied().unwrap_or_default(),
            st.points_px.last().copied().unwrap_or_default(),
        );
        let w = if st.width_px.is_empty() {
            0.0
        } else {
            st.width_px.iter().sum::<f64>() / st.width_px.len() as f64
        };
        s.push_str(&format!(
            "  {:>2}. {:<6} ({:.0}, {:.0}) → ({:.0}, {:.0}), {:.0} px long, width {:.1} px, basic {}\n",
            i + 1,
            st.kind,
            a[0],
            a[1],
            b[0],
            b[1],
            st.length_px(),
            w,
            st.basic.iter().map(|r| format!("B{}", r.basic)).collect::<Vec<_>>().join("+")
        ));
    }
    s
}

const PALETTE: [[u8; 3]; 10] = [
    [230, 25, 75],
    [60, 180, 75],
    [0, 130, 200],
    [245, 130, 48],
    [145, 30, 180],
    [70, 200, 200],
    [240, 50, 230],
    [128, 128, 0],
    [0, 0, 128],
    [170, 110, 40],
];

/// 3×5 digit glyphs, rows top to bottom, 3 bits each (MSB left).
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

fn disc(img: &mut RgbImage, c: [f64; 2], r: f64, col: [u8; 3]) {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let ri = r.ceil() as i64;
    for dy in -ri..=ri {
        for dx in -ri..=ri {
            if (dx * dx + dy * dy) as f64 <= r * r {
                let (x, y) = (c[0].round() as i64 + dx, c[1].round() as i64 + dy);
                if x >= 0 && y >= 0 && x < w && y < h {
                    img.put_pixel(x as u32, y as u32, Rgb(col));
                }
            }
        }
    }
}

fn line(img: &mut RgbImage, a: [f64; 2], b: [f64; 2], r: f64, col: [u8; 3]) {
    let n = (strokes::dist(a, b).ceil() as usize).max(1);
    for k in 0..=n {
        let t = k as f64 / n as f64;
        disc(img, [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])], r, col);
    }
}

fn number(img: &mut RgbImage, at: [f64; 2], n: usize, cell: f64, col: [u8; 3]) {
    let text = n.to_string();
    for (k, ch) in text.chars().enumerate() {
        let d = ch.to_digit(10).unwrap_or(0) as usize;
        for (row, bits) in DIGITS[d].iter().enumerate() {
            for c in 0..3 {
                if bits >> (2 - c) & 1 == 1 {
                    let x = at[0] + (k as f64 * 4.0 + c as f64) * cell;
                    let y = at[1] + row as f64 * cell;
                    for yy in 0..cell.ceil() as i64 {
                        for xx in 0..cell.ceil() as i64 {
                            let (px, py) = (x as i64 + xx, y as i64 + yy);
                            if px >= 0 && py >= 0 && (px as u32) < img.width() && (py as u32) < img.height() {
                                img.put_pixel(px as u32, py as u32, Rgb(col));
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Draws `strokes` over a faded copy of the gray image (scaled up so the longer side is at least
/// 512 px): coloured centre lines, a start dot, an arrow head at the end and the order number.
pub fn draw_strokes(gray: &image::GrayImage, strokes: &[Stroke]) -> RgbImage {
    let long = gray.width().max(gray.height()).max(1) as f64;
    let k = (512.0 / long).clamp(1.0, 8.0);
    let (w, h) = ((gray.width() as f64 * k) as u32, (gray.height() as f64 * k) as u32);
    let mut img = RgbImage::from_fn(w.max(1), h.max(1), |x, y| {
        let g = gray.get_pixel(
            ((x as f64 / k) as u32).min(gray.width() - 1),
            ((y as f64 / k) as u32).min(gray.height() - 1),
        )[0];
        let f = 200 + (g as u32 * 55 / 255) as u8;
        Rgb([f, f, f])
    });
    let r = (long * k / 300.0).max(1.0);
    for (i, s) in strokes.iter().enumerate() {
        let col = PALETTE[i % PALETTE.len()];
        let p: Vec<[f64; 2]> = s.points_px.iter().map(|q| [q[0] * k, q[1] * k]).collect();
        for wnd in p.windows(2) {
            line(&mut img, wnd[0], wnd[1], r, col);
        }
        if let Some(&start) = p.first() {
            disc(&mut img, start, 3.0 * r, col);
            number(&mut img, [start[0] + 4.0 * r, start[1] - 8.0 * r], i + 1, 1.6 * r, [0, 0, 0]);
        }
        if p.len() >= 2 {
            let end = p[p.len() - 1];
            let back = p[p.len().saturating_sub(8).min(p.len() - 2)];
            let (dx, dy) = (end[0] - back[0], end[1] - back[1]);
            let n = (dx * dx + dy * dy).sqrt().max(1e-9);
            let (ux, uy) = (dx / n, dy / n);
            let l = 8.0 * r;
            for sgn in [-1.0, 1.0] {
                let (c, s_) = ((150f64).to_radians().cos(), sgn * (150f64).to_radians().sin());
                let v = [ux * c - uy * s_, ux * s_ + uy * c];
                line(&mut img, end, [end[0] + l * v[0], end[1] + l * v[1]], r, col);
            }
        }
    }
    img
}

fn draw(gray: &image::GrayImage, ex: &Extraction) -> RgbImage {
    draw_strokes(gray, &ex.strokes)
}
