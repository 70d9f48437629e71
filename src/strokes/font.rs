//! Glyphs rendered from a TrueType / OpenType font file (or one face of a collection), in the
//! reference data's frame: the em scaled to 1024 units with the baseline 124 units above the
//! em's bottom (y up), then drawn as [`super::reference::fill_data_frame`] draws the reference
//! outlines. AR PL KaitiM GB and AR PL UKai (the fonts the reference set was drawn from) put
//! their glyphs where the reference medians are, so a font glyph can be scored against them.

use std::path::{Path, PathBuf};

use image::GrayImage;

use super::reference::fill_data_frame;

/// Largest font file read, bytes (CJK collections are 20–60 MB).
pub const MAX_FONT_BYTES: u64 = 256 * 1024 * 1024;

/// Why a font cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum FontError {
    /// The file could not be read.
    #[error("cannot read font {path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// The file is larger than [`MAX_FONT_BYTES`].
    #[error("font {path} is {bytes} bytes, more than the {limit} bytes read")]
    TooLarge {
        /// File.
        path: PathBuf,
        /// Its size, bytes.
        bytes: u64,
        /// The limit, bytes.
        limit: u64,
    },
    /// The file is not a font, or the collection has no face `index`.
    #[error("font {path}, face {index}: {msg}")]
    Parse {
        /// File.
        path: PathBuf,
        /// Face index in the collection.
        index: u32,
        /// The parser's message.
        msg: String,
    },
}

/// Installed CJK fonts tried, in this order, when a character is to be drawn without a named
/// font or reference data (Debian's fonts-arphic-ukai, fonts-arphic-gkai00mp, fonts-noto-cjk).
pub const INSTALLED_CJK_FONTS: [&str; 4] = [
    "/usr/share/fonts/truetype/arphic/ukai.ttc",
    "/usr/share/fonts/truetype/arphic-gkai00mp/gkai00mp.ttf",
    "/usr/share/fonts/opentype/noto/NotoSerifCJK-Regular.ttc",
    "/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc",
];

/// `ch` at `size` × `size` px from the first of [`INSTALLED_CJK_FONTS`] that is installed and
/// has it, with that font's name; `None` when none has it.
pub fn render_installed(ch: char, size: u32) -> Option<(GrayImage, String)> {
    INSTALLED_CJK_FONTS.iter().filter_map(|p| GlyphFont::open(Path::new(p), 0).ok()).find_map(|f| {
        let img = f.render(ch, size, 0.0)?;
        Some((img, f.name().to_string()))
    })
}

/// One face of a font file, kept in memory.
#[derive(Debug, Clone)]
pub struct GlyphFont {
    data: Vec<u8>,
    index: u32,
    /// Font units per em.
    units_per_em: f32,
    /// The face's full name, for messages.
    name: String,
}

impl GlyphFont {
    /// Reads face `index` (0 for a single font) of a `.ttf`, `.otf` or `.ttc` file.
    pub fn open(path: &Path, index: u32) -> Result<Self, FontError> {
        let io = |source| FontError::Io { path: path.into(), source };
        let bytes = std::fs::metadata(path).map_err(io)?.len();
        if bytes > MAX_FONT_BYTES {
            return Err(FontError::TooLarge { path: path.into(), bytes, limit: MAX_FONT_BYTES });
        }
        let data = std::fs::read(path).map_err(io)?;
        Self::from_bytes(data, index).map_err(|msg| FontError::Parse { path: path.into(), index, msg })
    }

    /// Face `index` of font data in memory; the error is the parser's message.
    pub fn from_bytes(data: Vec<u8>, index: u32) -> Result<Self, String> {
        let face = ttf_parser::Face::parse(&data, index).map_err(|e| e.to_string())?;
        let units_per_em = f32::from(face.units_per_em());
        let name = face
            .names()
            .into_iter()
            .filter(|n| n.name_id == ttf_parser::name_id::FULL_NAME && n.is_unicode())
            .find_map(|n| n.to_string())
            .unwrap_or_else(|| "unnamed font".to_string());
        if units_per_em <= 0.0 {
            return Err("units per em is 0".into());
        }
        Ok(Self { data, index, units_per_em, name })
    }

    /// The face's full name (e.g. "AR PL KaitiM GB").
    pub fn name(&self) -> &str {
        &self.name
    }

    fn face(&self) -> Option<ttf_parser::Face<'_>> {
        ttf_parser::Face::parse(&self.data, self.index).ok()
    }

    /// Whether the font has an outline glyph for `ch`.
    pub fn has(&self, ch: char) -> bool {
        self.face().and_then(|f| f.glyph_index(ch)).is_some()
    }

    /// `ch` drawn at `size` × `size` px, black on white, rotated by `rotate_deg` about the
    /// centre (clockwise on screen), in the reference frame (see the module doc); `None` when
    /// the font has no outline for it (a missing or empty glyph).
    pub fn render(&self, ch: char, size: u32, rotate_deg: f64) -> Option<GrayImage> {
        let face = self.face()?;
        let id = face.glyph_index(ch)?;
        let mut b = PathSink { pb: tiny_skia::PathBuilder::new(), scale: 1024.0 / self.units_per_em };
        face.outline_glyph(id, &mut b)?;
        let path = b.pb.finish()?;
        Some(fill_data_frame([path], size, rotate_deg))
    }
}

/// Collects a glyph outline into a tiny-skia path, font units scaled to the 1024-unit frame.
struct PathSink {
    pb: tiny_skia::PathBuilder,
    scale: f32,
}

impl ttf_parser::OutlineBuilder for PathSink {
    fn move_to(&mut self, x: f32, y: f32) {
        self.pb.move_to(x * self.scale, y * self.scale);
    }

    fn line_to(&mut self, x: f32, y: f32) {
        self.pb.line_to(x * self.scale, y * self.scale);
    }

    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        let s = self.scale;
        self.pb.quad_to(x1 * s, y1 * s, x * s, y * s);
    }

    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        let s = self.scale;
        self.pb.cubic_to(x1 * s, y1 * s, x2 * s, y2 * s, x * s, y * s);
    }

    fn close(&mut self) {
        self.pb.close();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn garbage_and_missing_files_are_errors() {
        assert!(GlyphFont::from_bytes(b"not a font at all".to_vec(), 0).is_err());
        assert!(GlyphFont::from_bytes(Vec::new(), 0).is_err());
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.ttf");
        assert!(matches!(GlyphFont::open(&p, 0), Err(FontError::Io { .. })));
        std::fs::write(&p, b"\0\x01\0\0garbage").unwrap();
        let e = GlyphFont::open(&p, 0).unwrap_err();
        assert!(matches!(e, FontError::Parse { .. }), "{e}");
        assert!(e.to_string().contains("x.ttf"), "{e}");
    }
}
