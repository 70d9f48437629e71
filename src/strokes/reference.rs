//! Reference characters (hanzi-writer-data, Arphic Public License, see assets/ARPHICPL.TXT):
//! loading `chars/<hex>.json`, rendering the union of the stroke outlines (M/L/Q/C/Z paths,
//! non-zero fill, no anti-aliasing) and the medians in image px: `px = x·S/1024`,
//! `py = (900 − y)·S/1024` for an S × S image (y down).

use std::path::{Path, PathBuf};

use image::GrayImage;
use serde::Deserialize;

/// The demo glyph's data (中, U+4E2D), embedded.
const DEMO_JSON: &str = include_str!("../../assets/4e2d.json");

/// Why a reference character cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum RefError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid reference JSON.
    #[error("{path}: {source}")]
    Json {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: serde_json::Error,
    },
    /// A stroke outline has a syntax error.
    #[error("bad outline path in stroke {stroke}: {msg}")]
    Path {
        /// Stroke index.
        stroke: usize,
        /// What is wrong.
        msg: String,
    },
    /// strokes and medians disagree.
    #[error("{0} outlines but {1} medians")]
    Mismatch(usize, usize),
}

#[derive(Deserialize)]
struct RawChar {
    strokes: Vec<String>,
    medians: Vec<Vec<[f64; 2]>>,
}

/// One reference character: outlines and medians in the data frame (1024 units, y up).
#[derive(Debug, Clone)]
pub struct RefChar {
    /// The character.
    pub ch: char,
    /// Stroke outlines as SVG path data, in stroke order.
    pub outlines: Vec<String>,
    /// Stroke medians (writing direction), data units.
    pub medians: Vec<Vec<[f64; 2]>>,
}

impl RefChar {
    /// Parses a reference JSON document.
    pub fn from_json(ch: char, text: &str, path: &Path) -> Result<Self, RefError> {
        let raw: RawChar =
            serde_json::from_str(text).map_err(|source| RefError::Json { path: path.into(), source })?;
        if raw.strokes.len() != raw.medians.len() {
            return Err(RefError::Mismatch(raw.strokes.len(), raw.medians.len()));
        }
        Ok(Self { ch, outlines: raw.strokes, medians: raw.medians })
    }

    /// The medians in image px of an S × S render (y down), in stroke order.
    pub fn medians_px(&self, size: u32) -> Vec<Vec<[f64; 2]>> {
        let s = size as f64 / 1024.0;
        self.medians.iter().map(|m| m.iter().map(|p| [p[0] * s, (900.0 - p[1]) * s]).collect()).collect()
    }
}

/// Loads `<data_dir>/chars/<hex code point>.json` (the shared set's layout), else
/// `<data_dir>/<character>.json` (the layout of the hanzi-writer-data package itself).
pub fn load_char(data_dir: &Path, ch: char) -> Result<RefChar, RefError> {
    let hex = data_dir.join("chars").join(format!("{:x}.json", ch as u32));
    let own = data_dir.join(format!("{ch}.json"));
    let path = if !hex.exists() && own.exists() { own } else { hex };
    let text =
        std::fs::read_to_string(&path).map_err(|source| RefError::Io { path: path.clone(), source })?;
    RefChar::from_json(ch, &text, &path)
}

/// The characters of a data folder: `set.txt` if present, else every `chars/<hex>.json`, else
/// every `<character>.json` (the hanzi-writer-data package), sorted by code point.
pub fn list_chars(data_dir: &Path) -> Result<Vec<char>, RefError> {
    let set = data_dir.join("set.txt");
    if let Ok(text) = std::fs::read_to_string(&set) {
        return Ok(text.chars().filter(|c| !c.is_whitespace()).collect());
    }
    let hex_dir = data_dir.join("chars");
    let (dir, by_hex) = if hex_dir.is_dir() { (hex_dir, true) } else { (data_dir.to_path_buf(), false) };
    let rd = std::fs::read_dir(&dir).map_err(|source| RefError::Io { path: dir.clone(), source })?;
    let mut out: Vec<char> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let stem = name.strip_suffix(".json")?;
            if by_hex {
                return char::from_u32(u32::from_str_radix(stem, 16).ok()?);
            }
            let mut cs = stem.chars();
            match (cs.next(), cs.next()) {
                (Some(c), None) => Some(c),
                _ => None,
            }
        })
        .collect();
    out.sort();
    Ok(out)
}

/// Parses M/L/Q/C/Z path data into a tiny-skia path builder (data units, y up).
fn add_path(pb: &mut tiny_skia::PathBuilder, d: &str, stroke: usize) -> Result<(), RefError> {
    let err = |msg: String| RefError::Path { stroke, msg };
    let mut toks: Vec<String> = Vec::new();
    let mut cur = String::new();
    for c in d.chars() {
        if c.is_ascii_alphabetic() {
            if !cur.is_empty() {
                toks.push(std::mem::take(&mut cur));
            }
            toks.push(c.to_string());
        } else if c.is_whitespace() || c == ',' {
            if !cur.is_empty() {
                toks.push(std::mem::take(&mut cur));
            }
        } else if c == '-' && !cur.is_empty() && !cur.ends_with('e') {
            toks.push(std::mem::take(&mut cur));
            cur.push(c);
        } else {
            cur.push(c);
        }
    }
    if !cur.is_empty() {
        toks.push(cur);
    }
    let mut i = 0;
    let mut cmd = ' ';
    let num = |i: &mut usize| -> Result<f32, RefError> {
        let t = toks.get(*i).ok_or_else(|| err("missing number".into()))?;
        *i += 1;
        t.parse::<f32>().map_err(|_| err(format!("not a number: {t:?}")))
    };
    while i < toks.len() {
        if let Some(c) = toks[i].chars().next().filter(|c| c.is_ascii_alphabetic()) {
            cmd = c;
            i += 1;
            if c == 'Z' || c == 'z' {
                pb.close();
                continue;
            }
        }
        match cmd {
            'M' => {
                let (x, y) = (num(&mut i)?, num(&mut i)?);
                pb.move_to(x, y);
                cmd = 'L';
            }
            'L' => {
                let (x, y) = (num(&mut i)?, num(&mut i)?);
                pb.line_to(x, y);
            }
            'Q' => {
                let (x1, y1, x, y) = (num(&mut i)?, num(&mut i)?, num(&mut i)?, num(&mut i)?);
                pb.quad_to(x1, y1, x, y);
            }
            'C' => {
                let v = [num(&mut i)?, num(&mut i)?, num(&mut i)?, num(&mut i)?, num(&mut i)?, num(&mut i)?];
                pb.cubic_to(v[0], v[1], v[2], v[3], v[4], v[5]);
            }
            other => return Err(err(format!("unsupported command {other:?}"))),
        }
    }
    Ok(())
}

/// Renders the union of the character's outlines at `size` × `size` px, black ink on white,
/// non-zero fill, no anti-aliasing. Outlines that fail to parse are skipped.
pub fn render_char(c: &RefChar, size: u32) -> GrayImage {
    render_char_rotated(c, size, 0.0)
}

/// [`render_char`] with the glyph rotated by `rotate_deg` about the image centre (clockwise on
/// screen, y down), as [`rotate_px`] maps the medians.
pub fn render_char_rotated(c: &RefChar, size: u32, rotate_deg: f64) -> GrayImage {
    let paths = c.outlines.iter().enumerate().filter_map(|(k, d)| {
        let mut pb = tiny_skia::PathBuilder::new();
        add_path(&mut pb, d, k).ok()?;
        pb.finish()
    });
    fill_data_frame(paths, size, rotate_deg)
}

/// Fills paths given in the data frame (1024 units, y up, baseline 124 units above the bottom)
/// into a `size` × `size` image, black ink on white, non-zero fill, no anti-aliasing, rotated
/// by `rotate_deg` about the image centre (clockwise on screen). The frame of the reference
/// outlines and medians, and of a 1024-unit font em with its ascent at 900.
pub fn fill_data_frame(
    paths: impl IntoIterator<Item = tiny_skia::Path>,
    size: u32,
    rotate_deg: f64,
) -> GrayImage {
    let size = size.max(1);
    let mut out = GrayImage::from_pixel(size, size, image::Luma([255]));
    let Some(mut pm) = tiny_skia::Pixmap::new(size, size) else { return out };
    let mut paint = tiny_skia::Paint::default();
    paint.set_color_rgba8(0, 0, 0, 255);
    paint.anti_alias = false;
    let s = size as f32 / 1024.0;
    let half = size as f32 / 2.0;
    let t = tiny_skia::Transform::from_row(s, 0.0, 0.0, -s, 0.0, 900.0 * s).post_rotate_at(
        rotate_deg as f32,
        half,
        half,
    );
    for path in paths {
        pm.fill_path(&path, &paint, tiny_skia::FillRule::Winding, t, None);
    }
    for (i, px) in pm.pixels().iter().enumerate() {
        if px.alpha() >= 128 {
            let (x, y) = (i as u32 % size, i as u32 / size);
            out.put_pixel(x, y, image::Luma([0]));
        }
    }
    out
}

/// Points in image px rotated by `rotate_deg` about the centre of a `size` × `size` image, as
/// [`render_char_rotated`] rotates the glyph.
pub fn rotate_px(points: &[[f64; 2]], size: u32, rotate_deg: f64) -> Vec<[f64; 2]> {
    let c = size as f64 / 2.0;
    let (sn, cs) = rotate_deg.to_radians().sin_cos();
    points
        .iter()
        .map(|p| {
            let (x, y) = (p[0] - c, p[1] - c);
            [c + x * cs - y * sn, c + x * sn + y * cs]
        })
        .collect()
}

/// The seeded rotation of character `ch` within ±`jitter_deg` degrees (clockwise on screen), the
/// robustness jitter of `scribe bench strokes --jitter-deg`: drawn uniformly by `fastrand`'s
/// generator (the version pinned in Cargo.lock) seeded by the character and `seed`, so every run
/// (and the `strokes_diag` example) turns each glyph by the same angle; 0 when `jitter_deg` is 0.
pub fn jitter_rotation_deg(ch: char, jitter_deg: f64, seed: u64) -> f64 {
    if jitter_deg == 0.0 {
        return 0.0;
    }
    let mut rng = fastrand::Rng::with_seed((ch as u64) ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15));
    jitter_deg * (2.0 * rng.f64() - 1.0)
}

/// The embedded demo character 中 (U+4E2D).
pub fn demo_char() -> RefChar {
    // The embedded asset is known-good; an empty character is the fallback should it ever not be.
    RefChar::from_json('中', DEMO_JSON, Path::new("assets/4e2d.json")).unwrap_or(RefChar {
        ch: '中',
        outlines: Vec::new(),
        medians: Vec::new(),
    })
}

/// The demo glyph 中 rendered at the default work size (256 px), black on white.
pub fn demo_glyph() -> GrayImage {
    render_char(&demo_char(), crate::profile::ExtractionConfig::default().work_size_px)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_folder_layouts_load() {
        // The package's own layout: `<character>.json` beside other files.
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("中.json"), DEMO_JSON).unwrap();
        std::fs::write(dir.path().join("package.json"), "{}").unwrap();
        std::fs::write(dir.path().join("README.md"), "").unwrap();
        assert_eq!(list_chars(dir.path()).unwrap(), vec!['中']);
        assert_eq!(load_char(dir.path(), '中').unwrap().medians.len(), 4);
        // The shared set's layout: chars/<hex>.json.
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("chars")).unwrap();
        std::fs::write(dir.path().join("chars/4e2d.json"), DEMO_JSON).unwrap();
        assert_eq!(list_chars(dir.path()).unwrap(), vec!['中']);
        assert_eq!(load_char(dir.path(), '中').unwrap().medians.len(), 4);
        assert!(matches!(load_char(dir.path(), '永'), Err(RefError::Io { .. })));
    }

    #[test]
    fn the_jitter_is_seeded_per_character_and_stays_within_its_bound() {
        assert_eq!(jitter_rotation_deg('中', 0.0, 3), 0.0);
        let set: Vec<char> = "中十永我九有士又友人大小山水火木日月口田".chars().collect();
        let draw = |seed: u64| set.iter().map(|&c| jitter_rotation_deg(c, 1.0, seed)).collect::<Vec<f64>>();
        let (a, b) = (draw(0), draw(1));
        // The same draw every time, another with another seed, and never past ±1°.
        assert_eq!(a, draw(0));
        assert_ne!(a, b);
        assert!(a.iter().chain(&b).all(|d| d.abs() <= 1.0));
        // Both signs occur, and the angles scale with the bound.
        assert!(a.iter().any(|&d| d > 0.0) && a.iter().any(|&d| d < 0.0));
        assert!((jitter_rotation_deg('永', 2.0, 5) - 2.0 * jitter_rotation_deg('永', 1.0, 5)).abs() < 1e-12);
    }
}
