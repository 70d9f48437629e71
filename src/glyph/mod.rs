//! Glyph images: load any raster, convert to grayscale, binarize (Otsu or adaptive), crop,
//! remove specks, fill pinholes, thin to a one-pixel skeleton. Coordinates are `image` px
//! (x right, y down) of the input image, or `work` px of the cropped, scaled glyph; the
//! [`Similarity`] `image_from_work` maps one to the other.

mod binarize;
mod clean;
mod components;
mod distance;
mod load;
mod packed;
pub mod pen;
mod runs;
pub mod skew;
pub mod smooth;
pub mod thin;

pub use binarize::{adaptive_mask, otsu_threshold};
pub use components::{fill_pinholes, remove_specks};
pub use distance::distance_transform;
pub use load::{load_bytes, load_file};
pub use thin::thin;

use std::time::Instant;

use image::{DynamicImage, GrayImage};
use serde::{Deserialize, Serialize};

use crate::profile::{ExtractionConfig, ThresholdMode};

/// Why a glyph image cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum GlyphError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The bytes are not an image the decoder understands, or the image is truncated.
    #[error("cannot decode the image: {0}")]
    Decode(#[from] image::ImageError),
    /// The image has no pixels.
    #[error("the image has zero size ({width}x{height})")]
    ZeroSize {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
    },
    /// The image is larger than `extraction.max_pixels`.
    #[error(
        "the image is {width}x{height} = {pixels} px, more than the limit of {limit} px (extraction.max_pixels)"
    )]
    TooLarge {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
        /// width × height.
        pixels: u64,
        /// The profile limit.
        limit: u64,
    },
    /// Nothing dark enough to be ink was found.
    #[error("no ink found in the image (blank, or too little contrast)")]
    NoInk,
    /// Nearly everything is ink: no background to separate the glyph from.
    #[error("the image is nearly all ink ({percent:.0} % of the pixels): no background")]
    AllInk {
        /// Share of ink pixels, %.
        percent: f64,
    },
}

/// A binary image: `1` = ink, `0` = background, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Bitmap {
    /// Width, px.
    pub width: usize,
    /// Height, px.
    pub height: usize,
    /// `width × height` values, 0 or 1.
    pub data: Vec<u8>,
}

impl Bitmap {
    /// An all-background bitmap.
    pub fn new(width: usize, height: usize) -> Self {
        Self { width, height, data: vec![0; width * height] }
    }

    /// Whether (x, y) is inside and ink.
    #[inline]
    pub fn get(&self, x: i32, y: i32) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.data[y as usize * self.width + x as usize] != 0
    }

    /// Sets (x, y) (must be inside).
    #[inline]
    pub fn set(&mut self, x: usize, y: usize, v: bool) {
        self.data[y * self.width + x] = v as u8;
    }

    /// Number of ink pixels (eight at a time: the top bit of each non-zero byte, counted).
    pub fn count(&self) -> usize {
        let mut chunks = self.data.chunks_exact(8);
        let mut n = 0usize;
        for c in &mut chunks {
            let mut a = [0u8; 8];
            a.copy_from_slice(c);
            let v = u64::from_le_bytes(a);
            n += packed::nonzero_byte_high_bits(v).count_ones() as usize;
        }
        n + chunks.remainder().iter().filter(|&&v| v != 0).count()
    }

    /// Indices (`y · width + x`) of the ink pixels in raster order; fast on sparse images
    /// (32 background pixels skipped at a time, the ink of eight pixels found from one mask).
    pub fn ink_indices(&self) -> Vec<usize> {
        let mut out = Vec::new();
        let mut blocks = self.data.chunks_exact(32);
        let mut base = 0;
        for block in &mut blocks {
            let (a, b) = (word8(&block[..8]), word8(&block[8..16]));
            let (c, d) = (word8(&block[16..24]), word8(&block[24..]));
            if a | b | c | d != 0 {
                push_ink(&mut out, base, a);
                push_ink(&mut out, base + 8, b);
                push_ink(&mut out, base + 16, c);
                push_ink(&mut out, base + 24, d);
            }
            base += 32;
        }
        let rest = blocks.remainder();
        out.extend(rest.iter().enumerate().filter(|&(_, &v)| v != 0).map(|(i, _)| base + i));
        out
    }

    /// As a gray image, ink black on white, converted in place (no new buffer).
    pub fn into_gray(self) -> GrayImage {
        let (w, h) = (self.width as u32, self.height as u32);
        let mut raw = self.data;
        for v in raw.iter_mut() {
            *v = if *v != 0 { 0 } else { 255 };
        }
        GrayImage::from_raw(w, h, raw).unwrap_or_else(|| GrayImage::new(w, h))
    }

    /// As a gray image, ink black on white.
    pub fn to_gray(&self) -> GrayImage {
        let raw: Vec<u8> = self.data.iter().map(|&v| if v != 0 { 0 } else { 255 }).collect();
        GrayImage::from_raw(self.width as u32, self.height as u32, raw)
            .unwrap_or_else(|| GrayImage::new(self.width as u32, self.height as u32))
    }
}

/// Eight pixels (`c`: 8 bytes) as one little-endian word.
#[inline(always)]
fn word8(c: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(c);
    u64::from_le_bytes(a)
}

/// Appends `base + i` for every non-zero byte i of the eight pixels `v` (little-endian), in order.
#[inline(always)]
fn push_ink(out: &mut Vec<usize>, base: usize, v: u64) {
    let mut m = packed::nonzero_byte_high_bits(v);
    while m != 0 {
        out.push(base + (m.trailing_zeros() / 8) as usize);
        m &= m - 1;
    }
}

/// `image = scale · R(angle) · work + offset` (the same scale on both axes; `R` turns the x axis
/// towards +y by `angle_rad`, clockwise on screen), px.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Similarity {
    /// image px per work px.
    pub scale: f64,
    /// Offset of the work origin in image px, x.
    pub tx: f64,
    /// Offset of the work origin in image px, y.
    pub ty: f64,
    /// Rotation of the work axes in the image, rad (0 for an upright crop).
    #[serde(default)]
    pub angle_rad: f64,
}

impl Similarity {
    /// The identity.
    pub const IDENTITY: Similarity = Similarity { scale: 1.0, tx: 0.0, ty: 0.0, angle_rad: 0.0 };

    /// Maps a work-frame point (pixel centre coordinates) to the image frame.
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        if self.angle_rad == 0.0 {
            return [self.scale * p[0] + self.tx, self.scale * p[1] + self.ty];
        }
        let (s, c) = self.angle_rad.sin_cos();
        let (a, b) = (self.scale * c, self.scale * s);
        [a * p[0] - b * p[1] + self.tx, b * p[0] + a * p[1] + self.ty]
    }

    /// The inverse map (image to work).
    pub fn inverse(&self) -> Similarity {
        let k = 1.0 / self.scale;
        let (s, c) = (-self.angle_rad).sin_cos();
        // work = k · R(−θ) · (image − t)
        let (tx, ty) = (-k * (c * self.tx - s * self.ty), -k * (s * self.tx + c * self.ty));
        Similarity { scale: k, tx, ty, angle_rad: -self.angle_rad }
    }

    /// `self ∘ inner`: first `inner`, then `self` (e.g. `image_from_upright.after(&upright_from_work)`).
    pub fn after(&self, inner: &Similarity) -> Similarity {
        let [tx, ty] = self.apply([inner.tx, inner.ty]);
        Similarity { scale: self.scale * inner.scale, tx, ty, angle_rad: self.angle_rad + inner.angle_rad }
    }

    /// The rotation by `angle_rad` about the point `c` (scale 1), image px.
    pub fn rotation_about(c: [f64; 2], angle_rad: f64) -> Similarity {
        let r = Similarity { scale: 1.0, tx: 0.0, ty: 0.0, angle_rad };
        let rc = r.apply(c);
        Similarity { tx: c[0] - rc[0], ty: c[1] - rc[1], ..r }
    }
}

/// How the glyph was set upright before thinning.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Deskew {
    /// The estimated skew of the upright crop.
    pub skew: skew::SkewEstimate,
    /// The rotation undone, degrees (the glyph's rotation in the input image; 0 when the skew was
    /// below `extraction.deskew_min_deg` and the crop is not rotated).
    pub corrected_deg: f64,
}

/// A prepared glyph at work size: its binary image, skeleton and local half width.
#[derive(Debug, Clone)]
pub struct Glyph {
    /// Input image width, px.
    pub image_width: u32,
    /// Input image height, px.
    pub image_height: u32,
    /// Ink bounding box in the input image, `[x0, y0, x1, y1]` px (x1, y1 exclusive).
    pub ink_bbox_px: [u32; 4],
    /// Binary glyph at work size (cropped, scaled, cleaned).
    pub binary: Bitmap,
    /// One-pixel 8-connected skeleton of `binary`, work px.
    pub skeleton: Bitmap,
    /// Indices (`y · width + x`, work px) of the skeleton's pixels in raster order, as
    /// [`Bitmap::ink_indices`] gives them (kept from the thinning, for the skeleton graph).
    pub skeleton_ink: Vec<usize>,
    /// Distance of each ink pixel to the background (≈ half the local stroke width), work px.
    pub distance: Vec<f32>,
    /// Maps work px to input image px (with the deskew rotation, if any).
    pub image_from_work: Similarity,
    /// Maps work px to the upright image frame: the input image turned about the ink-box centre
    /// by the deskew (scale and offset only; equals `image_from_work` when not deskewed). The
    /// stroke rules run in this frame.
    pub upright_from_work: Similarity,
    /// Maps the upright image frame to input image px (the deskew rotation; the identity when
    /// not deskewed). `image_from_work = image_from_upright ∘ upright_from_work`.
    pub image_from_upright: Similarity,
    /// The skew estimate and the correction applied.
    pub deskew: Deskew,
    /// The pen measurement; `pen.eroded_px > 0`: a thick pen's ink was eroded by that much
    /// before thinning, and `binary`, `skeleton` and `distance` are of the eroded ink.
    pub pen: pen::PenWidth,
    /// When the small glyph's outline was smoothed before thinning ([`smooth`]): the crop's
    /// scale, input px per work px (before any deskew); None otherwise.
    pub smoothed_scale: Option<f64>,
    /// The median half width ([`Self::distance`] as f64) over the pixels of [`Self::skeleton`],
    /// work px, when the pen rules measured it on this very skeleton and distance map (their
    /// 50th percentile); None when not measured or measured before an erosion or dilation. The
    /// graph takes its median radius from it instead of selecting it again: code that changes
    /// [`Self::skeleton`] or [`Self::distance`] after `prepare` must set it to None.
    pub skeleton_median_radius_px: Option<f64>,
}

/// Luma of any image; 16-bit and float images are reduced to 8 bits.
pub fn to_gray(img: &DynamicImage) -> GrayImage {
    match img {
        DynamicImage::ImageLuma8(g) => g.clone(),
        other => other.to_luma8(),
    }
}

/// Time spent in each step of [`prepare_timed`], s, summed over the calls that share it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PrepareTimes {
    /// Conversion to gray.
    pub gray_s: f64,
    /// Threshold (Otsu, fixed or adaptive) to the ink mask, and the ink count.
    pub threshold_s: f64,
    /// Speck removal at input resolution and the ink box.
    pub input_specks_s: f64,
    /// Crop and scale to work size (both resamples when deskewed).
    pub scale_s: f64,
    /// Skew estimate.
    pub skew_s: f64,
    /// Specks and pinholes at work size.
    pub clean_s: f64,
    /// Distance transform.
    pub distance_s: f64,
    /// Thinning.
    pub thin_s: f64,
}

impl PrepareTimes {
    /// Sum of all steps, s.
    pub fn total_s(&self) -> f64 {
        self.steps().iter().map(|(_, s)| s).sum()
    }

    /// The steps as (name, seconds), in pipeline order.
    pub fn steps(&self) -> [(&'static str, f64); 8] {
        [
            ("gray", self.gray_s),
            ("threshold", self.threshold_s),
            ("input specks + box", self.input_specks_s),
            ("crop + scale", self.scale_s),
            ("skew", self.skew_s),
            ("specks + pinholes", self.clean_s),
            ("distance", self.distance_s),
            ("thin", self.thin_s),
        ]
    }
}

/// Seconds since `*t`, and restarts `*t`.
pub(crate) fn lap(t: &mut Instant) -> f64 {
    let now = Instant::now();
    let s = now.duration_since(*t).as_secs_f64();
    *t = now;
    s
}

/// The whole preparation: gray → binary (profile threshold) → ink box → crop with margin and scale
/// to work size → specks and pinholes → skeleton and distance transform.
pub fn prepare(img: &DynamicImage, cfg: &ExtractionConfig) -> Result<Glyph, GlyphError> {
    prepare_timed(img, cfg, &mut PrepareTimes::default())
}

/// [`prepare`], adding the time of each step to `times`.
pub fn prepare_timed(
    img: &DynamicImage,
    cfg: &ExtractionConfig,
    times: &mut PrepareTimes,
) -> Result<Glyph, GlyphError> {
    let (w, h) = (img.width(), img.height());
    if w == 0 || h == 0 {
        return Err(GlyphError::ZeroSize { width: w, height: h });
    }
    let pixels = w as u64 * h as u64;
    if pixels > cfg.max_pixels {
        return Err(GlyphError::TooLarge { width: w, height: h, pixels, limit: cfg.max_pixels });
    }
    let mut t = Instant::now();
    let gray = match img {
        DynamicImage::ImageLuma8(g) => std::borrow::Cow::Borrowed(g),
        other => std::borrow::Cow::Owned(other.to_luma8()),
    };
    times.gray_s += lap(&mut t);
    // The ink at input resolution, as the runs of its mask (the mask itself is made only where a
    // step reads pixels: downsampling, deskew), and its ink count (for Otsu: from the histogram,
    // the pixels at or below t).
    let (ww, hh) = (w as usize, h as usize);
    let (runs, ink) = match cfg.threshold {
        ThresholdMode::Otsu => {
            let (t, hist) =
                binarize::otsu_with_histogram(&gray).ok_or_else(|| binarize::no_contrast_error(&gray))?;
            let ink = hist[..=t as usize].iter().sum::<u64>() as usize;
            (runs::Runs::at_or_below(gray.as_raw(), ww, hh, t), ink)
        }
        ThresholdMode::Fixed => {
            let runs = runs::Runs::at_or_below(gray.as_raw(), ww, hh, cfg.fixed_threshold);
            let ink = runs.area();
            (runs, ink)
        }
        ThresholdMode::Adaptive => {
            if otsu_threshold(&gray).is_none() {
                return Err(binarize::no_contrast_error(&gray));
            }
            let mask = adaptive_mask(&gray, cfg.adaptive_window_px.max(3), cfg.adaptive_offset);
            let runs = runs::Runs::ink(&mask);
            let ink = runs.area();
            (runs, ink)
        }
    };
    if ink == 0 {
        return Err(GlyphError::NoInk);
    }
    let share = ink as f64 / pixels as f64;
    if share > 0.9 {
        return Err(GlyphError::AllInk { percent: share * 100.0 });
    }
    times.threshold_s += lap(&mut t);
    clean::crop_scale(runs, ink, cfg, times, &mut t)
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod reference;

#[cfg(test)]
mod equivalence_tests;
