//! `scribe write (--char 中 | --image IMG [--edits E] | --skill S.yaml) [--disturb NAME]
//! [--mode board|paper] [--seed N] [--out DIR] [--auto-resume]`: a headless live writing session
//! (simulated board and camera; the profile's arm), a progress line per stroke, then the report.
//! Writes DIR/session.jsonl, DIR/report.json and DIR/written.png.

use std::path::{Path, PathBuf};

use clap::Args as ClapArgs;
use image::{Rgb, RgbImage};

use super::Context;
use crate::command::{CommandError, CommandResult};
use crate::dmp::Skill;
use crate::profile::{DisturbanceKind, Profile, SessionMode};
use crate::session::live::{SessionOptions, SessionResult, spawn};
use crate::session::plan::SegmentKind;
use crate::session::record::{Log, Report, state_text, trace};
use crate::strokes::edit::EditList;

/// Arguments of `scribe write`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Character to write, rendered and extracted: from `--font`, else from `--data`, else the
    /// built-in 中, else from an installed CJK font (AR PL UKai / KaitiM, Noto CJK).
    #[arg(long = "char", value_name = "CHAR", conflicts_with_all = ["image", "skill"])]
    pub character: Option<char>,
    /// Reference data folder for --char (chars/<hex>.json), e.g. ../shared/data/hanzi.
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Font file (`.ttf`, `.otf`, `.ttc`, first face) to render --char from.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["data", "image", "skill"], requires = "character")]
    pub font: Option<PathBuf>,
    /// Glyph image to extract and write.
    #[arg(long, value_name = "IMG", conflicts_with = "skill")]
    pub image: Option<PathBuf>,
    /// Stroke corrections (YAML edit list) applied to the extraction.
    #[arg(long, value_name = "E.yaml")]
    pub edits: Option<PathBuf>,
    /// A fitted skill (YAML from `scribe fit`).
    #[arg(long, value_name = "S.yaml")]
    pub skill: Option<PathBuf>,
    /// Disturbance script: none, rotate, translate, paper, replay (with --disturb-file).
    #[arg(long, value_name = "NAME")]
    pub disturb: Option<String>,
    /// Board poses (JSON lines, e.g. an earlier session.jsonl) for `--disturb replay`.
    #[arg(long, value_name = "FILE")]
    pub disturb_file: Option<PathBuf>,
    /// Generalisation mode: board (default) or paper.
    #[arg(long, value_name = "MODE")]
    pub mode: Option<String>,
    /// Random seed of the simulation.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder (default: <session.record_dir>/write).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Resume automatically after a tracking hold (overrides session.auto_resume).
    #[arg(long)]
    pub auto_resume: bool,
    /// Do not predict the board pose to the command time (overrides tracking.predict).
    #[arg(long)]
    pub no_predict: bool,
}

/// Errors of the write command's inputs.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// No source given.
    #[error("say what to write: --char C, --image IMG or --skill S.yaml")]
    NoSource,
    /// A bad flag value.
    #[error("{flag}: {message}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The character is not in the reference data.
    #[error(
        "--char {0}: only 中 is built in; give --data DIR with the reference characters or --font FILE ({1})"
    )]
    NoChar(char, String),
    /// The font has no glyph for the character.
    #[error("--char {0}: the font {1} has no glyph for it")]
    NotInFont(char, String),
}

/// Applies the flags to the profile.
pub fn apply_flags(args: &Args, profile: &mut Profile) -> Result<(), CommandError> {
    let s = &mut profile.session;
    if let Some(d) = &args.disturb {
        s.disturbance = match d.as_str() {
            "none" => DisturbanceKind::None,
            "rotate" => DisturbanceKind::Rotate,
            "translate" => DisturbanceKind::Translate,
            "paper" => DisturbanceKind::Paper,
            "replay" => DisturbanceKind::Replay,
            other => {
                return Err(CommandError::input(WriteError::Flag {
                    flag: "--disturb",
                    message: format!("unknown script `{other}` (none, rotate, translate, paper, replay)"),
                }));
            }
        };
    }
    if let Some(f) = &args.disturb_file {
        s.disturbance_file = Some(f.clone());
    }
    if s.disturbance == DisturbanceKind::Replay && s.disturbance_file.is_none() {
        return Err(CommandError::input(WriteError::Flag {
            flag: "--disturb replay",
            message: "needs --disturb-file FILE".into(),
        }));
    }
    if let Some(m) = &args.mode {
        s.mode = match m.as_str() {
            "board" => SessionMode::Board,
            "paper" => SessionMode::Paper,
            other => {
                return Err(CommandError::input(WriteError::Flag {
                    flag: "--mode",
                    message: format!("unknown mode `{other}` (board, paper)"),
                }));
            }
        };
    }
    if let Some(seed) = args.seed {
        s.seed = seed;
    }
    if args.auto_resume {
        s.auto_resume = true;
    }
    if args.no_predict {
        profile.tracking.predict = false;
    }
    Ok(())
}

/// A character rendered from `font`, else the reference data `data`, else the built-in 中, else
/// the first of [`crate::strokes::font::INSTALLED_CJK_FONTS`] that has it, and extracted.
pub fn skill_for_char(
    ch: char,
    data: Option<&Path>,
    font: Option<&Path>,
    profile: &Profile,
) -> Result<Skill, CommandError> {
    use crate::strokes::font::GlyphFont;
    use crate::strokes::reference;
    let size = profile.extraction.work_size_px;
    let img = if let Some(path) = font {
        let f = GlyphFont::open(path, 0).map_err(CommandError::input)?;
        f.render(ch, size, 0.0)
            .ok_or_else(|| CommandError::input(WriteError::NotInFont(ch, f.name().to_string())))?
    } else if let Some(d) = data {
        reference::render_char(&reference::load_char(d, ch).map_err(CommandError::input)?, size)
    } else if ch == '中' {
        reference::render_char(&reference::demo_char(), size)
    } else {
        crate::strokes::font::render_installed(ch, size).map(|(img, _)| img).ok_or_else(|| {
            CommandError::input(WriteError::NoChar(ch, "no --data, and no installed CJK font has it".into()))
        })?
    };
    let ex = crate::strokes::extract_image(&image::DynamicImage::ImageLuma8(img), &profile.extraction)
        .map_err(CommandError::input)?;
    let mut skill = skill_from_strokes(&ex.strokes, ex.bbox_px(), profile)?;
    skill.character = Some(ch.to_string());
    Ok(skill)
}

fn skill_from_strokes(
    strokes: &[crate::strokes::Stroke],
    bbox: [f64; 4],
    profile: &Profile,
) -> Result<Skill, CommandError> {
    let pts: Vec<Vec<[f64; 2]>> = strokes.iter().map(|s| s.points_px.clone()).collect();
    let widths: Vec<Vec<f64>> = strokes.iter().map(|s| s.width_px.clone()).collect();
    Skill::from_strokes_px(&pts, &widths, bbox, profile).map_err(CommandError::input)
}

/// The skill the arguments name.
pub fn load_skill(args: &Args, profile: &Profile) -> Result<Skill, CommandError> {
    if let Some(p) = &args.skill {
        return Skill::load_yaml(p).map_err(CommandError::input);
    }
    if let Some(ch) = args.character {
        return skill_for_char(ch, args.data.as_deref(), args.font.as_deref(), profile);
    }
    if let Some(path) = &args.image {
        let img =
            crate::glyph::load_file(path, profile.extraction.max_pixels).map_err(CommandError::input)?;
        let mut ex = crate::strokes::extract_image(&img, &profile.extraction).map_err(CommandError::input)?;
        if let Some(e) = &args.edits {
            let list = EditList::load(e).map_err(CommandError::input)?;
            ex.strokes = list.apply(&ex).map_err(CommandError::input)?;
        }
        return skill_from_strokes(&ex.strokes, ex.bbox_px(), profile);
    }
    Err(CommandError::input(WriteError::NoSource))
}

/// Runs `scribe write`.
pub fn run(args: &Args, ctx: &Context) -> CommandResult {
    let mut profile = ctx.profile.clone();
    apply_flags(args, &mut profile)?;
    let skill = load_skill(args, &profile)?;
    let out = args.out.clone().unwrap_or_else(|| profile.session.record_dir.join("write"));
    let opts = SessionOptions {
        out_dir: Some(out.clone()),
        character: skill.character.clone(),
        profile_name: ctx.profile_name.clone(),
        auto_start: true,
        ..Default::default()
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(CommandError::runtime)?;
    let result = rt.block_on(run_session(&profile, &skill, &opts, true))?;
    let r = &result.report;
    print!("{}", r.to_text());
    write_outputs(&out, &result)?;
    println!("wrote {}/session.jsonl, report.json, written.png", out.display());
    if r.completed {
        Ok(())
    } else {
        Err(CommandError::runtime(format!("the session did not complete: {}", state_text(&r.final_state))))
    }
}

/// Runs a live session with progress lines (when `progress`) and Ctrl-C handling.
pub async fn run_session(
    profile: &Profile,
    skill: &Skill,
    opts: &SessionOptions,
    progress: bool,
) -> Result<SessionResult, CommandError> {
    let handle = spawn(profile, skill, opts).await.map_err(CommandError::runtime)?;
    let mut status = handle.status_receiver();
    let n = skill.strokes.len();
    let mut last: Option<usize> = None;
    let mut interrupted = false;
    loop {
        tokio::select! {
            changed = status.changed() => {
                if changed.is_err() {
                    break;
                }
                let st = status.borrow_and_update().clone();
                if progress && let Some(SegmentKind::Stroke { stroke }) = st.segment
                    && last != Some(stroke)
                {
                    last = Some(stroke);
                    println!("stroke {}/{n}: writing (t = {:.2} s, {})", stroke + 1, st.t_s, st.state.name());
                }
                if st.state.is_stopped() {
                    break;
                }
            }
            _ = tokio::signal::ctrl_c(), if !interrupted => {
                interrupted = true;
                eprintln!("Ctrl-C: lifting the pen and stopping");
                handle.interrupt();
            }
        }
    }
    handle.finish().await.map_err(CommandError::runtime)
}

/// Writes report.json and written.png next to the log.
pub fn write_outputs(out: &Path, result: &SessionResult) -> CommandResult {
    std::fs::create_dir_all(out).map_err(CommandError::runtime)?;
    let json = serde_json::to_string_pretty(&result.report).map_err(CommandError::runtime)?;
    std::fs::write(out.join("report.json"), json).map_err(CommandError::runtime)?;
    if let Some(p) = &result.log_path {
        let log = Log::read(p).map_err(CommandError::runtime)?;
        render(&log, &result.report).save(out.join("written.png")).map_err(CommandError::runtime)?;
    }
    Ok(())
}

/// The pen trace on the board (red) over the intended strokes (grey), 10 px per mm.
pub fn render(log: &Log, _report: &Report) -> RgbImage {
    let px_per_mm = 10.0;
    let pts: Vec<[f64; 2]> = log.header.strokes_mm.iter().flatten().copied().collect();
    let (mut x0, mut y0, mut x1, mut y1) =
        (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in &pts {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    }
    if !x0.is_finite() {
        return RgbImage::from_pixel(10, 10, Rgb([255, 255, 255]));
    }
    let margin = 5.0;
    let (ox, oy) = (x0 - margin, y0 - margin);
    let w = (((x1 - x0) + 2.0 * margin) * px_per_mm).ceil().clamp(10.0, 4000.0) as u32;
    let h = (((y1 - y0) + 2.0 * margin) * px_per_mm).ceil().clamp(10.0, 4000.0) as u32;
    let mut img = RgbImage::from_pixel(w, h, Rgb([255, 255, 255]));
    let to_px = |p: [f64; 2]| ((p[0] - ox) * px_per_mm, (p[1] - oy) * px_per_mm);
    let dot = |img: &mut RgbImage, (x, y): (f64, f64), r: i64, c: Rgb<u8>| {
        let (cx, cy) = (x.round() as i64, y.round() as i64);
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy <= r * r {
                    let (px, py) = (cx + dx, cy + dy);
                    if px >= 0 && py >= 0 && (px as u32) < img.width() && (py as u32) < img.height() {
                        img.put_pixel(px as u32, py as u32, c);
                    }
                }
            }
        }
    };
    for s in &log.header.strokes_mm {
        for wnd in s.windows(2) {
            let (a, b) = (to_px(wnd[0]), to_px(wnd[1]));
            let n = ((b.0 - a.0).hypot(b.1 - a.1)).ceil().max(1.0) as usize;
            for k in 0..=n {
                let t = k as f64 / n as f64;
                dot(&mut img, (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t), 6, Rgb([200, 200, 200]));
            }
        }
    }
    let tr = trace(log);
    for wnd in tr.windows(2) {
        if wnd[1].t_s - wnd[0].t_s > 2.5 * log.header.period_s || wnd[0].stroke != wnd[1].stroke {
            continue;
        }
        let (a, b) = (
            to_px([wnd[0].board_mm[0], wnd[0].board_mm[1]]),
            to_px([wnd[1].board_mm[0], wnd[1].board_mm[1]]),
        );
        let n = ((b.0 - a.0).hypot(b.1 - a.1)).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            dot(&mut img, (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t), 1, Rgb([200, 20, 20]));
        }
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn char_sources_and_their_errors() {
        let profile = Profile::default();
        // The built-in 中 needs nothing.
        let s = skill_for_char('中', None, None, &profile).unwrap();
        assert_eq!(s.strokes.len(), 4);
        // A font file that is not a font: an input error naming the file.
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("bad.ttf");
        std::fs::write(&bad, b"garbage").unwrap();
        let e = skill_for_char('永', None, Some(&bad), &profile).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("bad.ttf"), "{e}");
        // An installed Kai font (CI installs fonts-arphic-ukai) writes characters beyond 中,
        // with --font or found by itself.
        let ukai = Path::new(crate::strokes::font::INSTALLED_CJK_FONTS[0]);
        if ukai.exists() {
            let s = skill_for_char('永', None, Some(ukai), &profile).unwrap();
            assert_eq!(s.strokes.len(), 5);
            assert_eq!(skill_for_char('永', None, None, &profile).unwrap().strokes.len(), 5);
            let e = skill_for_char('\u{E000}', None, Some(ukai), &profile).unwrap_err();
            assert!(e.to_string().contains("no glyph"), "{e}");
        } else {
            assert!(std::env::var_os("CI").is_none(), "{} missing on CI", ukai.display());
        }
    }
}
