//! `scribe fit INPUT [--edits E.yaml] [-o SKILL.yaml]`: fit one DMP per stroke of a character
//! (strokes in image px, writing order and direction: a STROKES.json as printed by
//! `scribe extract --json`, or a glyph image run through the extraction with optional edits),
//! print each stroke's reproduction errors, and save the skill. The glyph (ink box for images,
//! centre-line box for STROKES.json) is scaled uniformly into the profile's writing box.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::Context;
use crate::command::{CommandError, CommandResult};
use crate::dmp::Skill;

/// Arguments of `scribe fit`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// STROKES.json (from `scribe extract --json`), or a glyph image (strokes extracted here).
    pub input: PathBuf,
    /// Operator edits (YAML edit list) applied to the extracted strokes first; image input only.
    #[arg(long, value_name = "E.yaml")]
    pub edits: Option<PathBuf>,
    /// Where to write the skill (YAML); without it, only the errors are printed.
    #[arg(short, long, value_name = "SKILL.yaml")]
    pub output: Option<PathBuf>,
}

/// STROKES.json: image size and strokes in image px (writing order and direction).
#[derive(Debug, Deserialize)]
pub struct StrokesFile {
    /// Image size, px.
    pub image: ImageSize,
    /// The strokes.
    pub strokes: Vec<StrokeJson>,
    /// The character, when known.
    #[serde(default)]
    pub character: Option<String>,
}

/// Image size, px.
#[derive(Debug, Deserialize)]
pub struct ImageSize {
    /// Width, px.
    pub width: f64,
    /// Height, px.
    pub height: f64,
}

/// One stroke: centreline points (image px) and ink widths (px, one per point, optional).
#[derive(Debug, Deserialize)]
pub struct StrokeJson {
    /// Centreline points [x, y], image px.
    pub points: Vec<[f64; 2]>,
    /// Ink width per point, px.
    #[serde(default)]
    pub width: Vec<f64>,
}

/// Reads and parses STROKES.json, with the failing field's path in the error.
pub fn read_strokes(path: &Path) -> Result<StrokesFile, CommandError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CommandError::input(format!("cannot read {}: {e}", path.display())))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de)
        .map_err(|e| CommandError::input(format!("{}: {} (at `{}`)", path.display(), e.inner(), e.path())))
}

/// The bounding box [x0, y0, x1, y1] of all stroke points, px (None without points).
pub fn strokes_bbox(strokes: &[Vec<[f64; 2]>]) -> Option<[f64; 4]> {
    let mut it = strokes.iter().flatten();
    let first = it.next()?;
    Some(it.fold([first[0], first[1], first[0], first[1]], |b, p| {
        [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])]
    }))
}

/// Strokes (image px), widths (px), glyph box [x0, y0, x1, y1] (px) and character of an input.
type Input = (Vec<Vec<[f64; 2]>>, Vec<Vec<f64>>, [f64; 4], Option<String>);

/// Strokes (image px), widths (px) and the glyph box of the input: STROKES.json as is, or an
/// image through stroke extraction (with `--edits` applied to the extraction).
fn load_input(args: &Args, ctx: &Context) -> Result<Input, CommandError> {
    let is_json =
        args.input.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if !is_json {
        let mut ex = crate::strokes::extract_file(&args.input, &ctx.profile.extraction)
            .map_err(|e| CommandError::input(format!("{}: {e}", args.input.display())))?;
        if let Some(p) = &args.edits {
            let list = crate::strokes::edit::EditList::load(p).map_err(CommandError::input)?;
            ex.strokes = list.apply(&ex).map_err(CommandError::input)?;
        }
        let strokes = ex.strokes.iter().map(|s| s.points_px.clone()).collect();
        let widths = ex.strokes.iter().map(|s| s.width_px.clone()).collect();
        let b = ex.ink_bbox_px;
        return Ok((strokes, widths, [b[0] as f64, b[1] as f64, b[2] as f64, b[3] as f64], None));
    }
    if let Some(e) = &args.edits {
        return Err(CommandError::input(format!(
            "{}: --edits refers to an extraction's basic strokes, so it applies to image input; \
             for a STROKES.json apply the edits with `scribe extract IMAGE --edits E.yaml --json`",
            e.display()
        )));
    }
    let file = read_strokes(&args.input)?;
    if !(file.image.width.is_finite()
        && file.image.width > 0.0
        && file.image.height.is_finite()
        && file.image.height > 0.0)
    {
        return Err(CommandError::input(format!("{}: image size must be > 0 px", args.input.display())));
    }
    let strokes: Vec<Vec<[f64; 2]>> = file.strokes.iter().map(|s| s.points.clone()).collect();
    let widths: Vec<Vec<f64>> = file.strokes.iter().map(|s| s.width.clone()).collect();
    let bbox = strokes_bbox(&strokes)
        .ok_or_else(|| CommandError::input(format!("{}: no stroke points", args.input.display())))?;
    Ok((strokes, widths, bbox, file.character))
}

/// Runs `scribe fit`.
pub fn run(args: &Args, ctx: &Context) -> CommandResult {
    let (strokes, widths, bbox, character) = load_input(args, ctx)?;
    let mut skill = Skill::from_strokes_px(&strokes, &widths, bbox, &ctx.profile)
        .map_err(|e| CommandError::input(format!("{}: {e}", args.input.display())))?;
    skill.character = character;

    println!(
        "{}: {} strokes, glyph box [{:.1}, {:.1}, {:.1}, {:.1}] px, profile {}",
        args.input.display(),
        skill.strokes.len(),
        bbox[0],
        bbox[1],
        bbox[2],
        bbox[3],
        ctx.profile_name
    );
    println!(
        "gains: alpha_y {} beta_y {} alpha_x {} basis {} overlap {} ridge {:e} {:?}, {} mm/s",
        skill.gains.alpha_y,
        skill.gains.beta_y,
        skill.gains.alpha_x,
        skill.gains.basis_count,
        skill.gains.width_overlap,
        skill.gains.ridge,
        skill.gains.integrator,
        skill.gains.writing_speed_mm_s
    );
    println!(
        "{:>6} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "stroke", "length mm", "time s", "RMSE mm", "max mm", "end mm"
    );
    for (i, s) in skill.strokes.iter().enumerate() {
        let (rmse, max, end) = s.reproduction_errors().map_err(CommandError::runtime)?;
        println!(
            "{:>6} {:>10.2} {:>10.3} {:>10.4} {:>10.4} {:>10.4}",
            i + 1,
            s.length_mm(),
            s.duration_s,
            rmse,
            max,
            end
        );
    }
    let pen_up: f64 = skill.transitions.iter().map(|t| t.duration_s).sum();
    println!(
        "total {:.2} s ({:.2} s pen up in {} transitions)",
        skill.duration_s(),
        pen_up,
        skill.transitions.len()
    );
    if let Some(out) = &args.output {
        skill.save_yaml(out).map_err(CommandError::runtime)?;
        println!("wrote {}", out.display());
    }
    Ok(())
}
