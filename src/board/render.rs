//! Rendered camera images of the board (feature `opencv`): the board's face (white surface, the
//! profile's ArUco markers at their board-mm positions, optionally a glyph in the writing box)
//! is drawn as a texture on the board plane and projected through the pinhole model under a
//! known `camera_from_board` (OpenCV `warpPerspective`, supersampled), then blurred, lit and
//! noised with a seeded generator. Used by the tests, `scribe bench vision` and `camera: rendered`.
//!
//! Frames: `board` in mm (x right, y down, z into the board), `camera` OpenCV's (x right,
//! y down, z forward) in mm, `image` in px with integer coordinates at pixel centres.

use image::GrayImage;
use nalgebra::{Isometry3, Matrix3};
use opencv::core::{BORDER_CONSTANT, CV_8UC1, CV_32F, Mat, Scalar, Size};
use opencv::prelude::*;
use opencv::{aruco, imgproc};

use super::camera::{VisionError, dictionary};
use crate::profile::{BoardConfig, IntrinsicsConfig};

/// White margin of the board around its markers and writing box, mm (the markers' quiet zone).
pub const BOARD_MARGIN_MM: f64 = 10.0;

/// The board's face as an image on the board plane: `px_per_mm` texture pixels per board mm,
/// texture pixel `(u, v)` centred at board `(origin + (u + 0.5) / px_per_mm, ...)` mm.
#[derive(Debug, Clone)]
pub struct BoardTexture {
    image: GrayImage,
    px_per_mm: f64,
    origin_mm: [f64; 2],
}

impl BoardTexture {
    /// The board of the profile: white, with its markers, covering the markers and the writing
    /// box plus [`BOARD_MARGIN_MM`]. `px_per_mm` is the texture resolution (e.g. 4).
    pub fn new(board: &BoardConfig, px_per_mm: f64) -> Result<Self, VisionError> {
        if !(px_per_mm.is_finite() && px_per_mm > 0.0) {
            return Err(VisionError::Config(format!("texture resolution {px_per_mm} px/mm must be > 0")));
        }
        let half = board.marker_size_mm / 2.0;
        let [bx, by] = board.writing_box_origin_mm;
        let [bw, bh] = board.writing_box_size_mm;
        let mut lo = [bx, by];
        let mut hi = [bx + bw, by + bh];
        for m in &board.markers {
            for k in 0..2 {
                lo[k] = lo[k].min(m.center_mm[k] - half);
                hi[k] = hi[k].max(m.center_mm[k] + half);
            }
        }
        let origin_mm = [lo[0] - BOARD_MARGIN_MM, lo[1] - BOARD_MARGIN_MM];
        let w = ((hi[0] - lo[0] + 2.0 * BOARD_MARGIN_MM) * px_per_mm).ceil() as u32;
        let h = ((hi[1] - lo[1] + 2.0 * BOARD_MARGIN_MM) * px_per_mm).ceil() as u32;
        if w.saturating_mul(h) > 64_000_000 {
            return Err(VisionError::Config(format!("board texture {w}x{h} px is too large")));
        }
        let mut tex = Self { image: GrayImage::from_pixel(w, h, image::Luma([255])), px_per_mm, origin_mm };
        let dict = dictionary(&board.marker_dictionary)?;
        let side = (board.marker_size_mm * px_per_mm).round() as i32;
        for m in &board.markers {
            let mut marker = Mat::default();
            aruco::draw_marker(&dict, m.id as i32, side, &mut marker, 1)?;
            let u0 = ((m.center_mm[0] - half - origin_mm[0]) * px_per_mm).round() as i64;
            let v0 = ((m.center_mm[1] - half - origin_mm[1]) * px_per_mm).round() as i64;
            let bytes = marker.data_bytes()?;
            for r in 0..side as i64 {
                for c in 0..side as i64 {
                    let (u, v) = (u0 + c, v0 + r);
                    if u >= 0 && v >= 0 && (u as u32) < w && (v as u32) < h {
                        tex.image.put_pixel(
                            u as u32,
                            v as u32,
                            image::Luma([bytes[(r * side as i64 + c) as usize]]),
                        );
                    }
                }
            }
        }
        Ok(tex)
    }

    /// A texture from any image of the board plane (e.g. a ChArUco board), `px_per_mm` pixels
    /// per mm, with its top-left pixel edge at board `origin_mm`.
    pub fn from_image(image: GrayImage, px_per_mm: f64, origin_mm: [f64; 2]) -> Result<Self, VisionError> {
        if !(px_per_mm.is_finite() && px_per_mm > 0.0) || image.width() == 0 || image.height() == 0 {
            return Err(VisionError::Config("texture needs a non-empty image and px_per_mm > 0".into()));
        }
        Ok(Self { image, px_per_mm, origin_mm })
    }

    /// Draws `glyph` (dark ink on light paper) stretched over the writing box, darkening only
    /// (`min` with the surface), as ink on the board.
    pub fn draw_glyph(&mut self, board: &BoardConfig, glyph: &GrayImage) {
        let [bx, by] = board.writing_box_origin_mm;
        let [bw, bh] = board.writing_box_size_mm;
        if glyph.width() == 0 || glyph.height() == 0 {
            return;
        }
        let (u0, v0) = self.to_texture([bx, by]);
        let (u1, v1) = self.to_texture([bx + bw, by + bh]);
        let (w, h) = ((u1 - u0).round().max(1.0) as u32, (v1 - v0).round().max(1.0) as u32);
        let scaled = image::imageops::resize(glyph, w, h, image::imageops::FilterType::Triangle);
        let (u0, v0) = (u0.round() as i64, v0.round() as i64);
        for (x, y, p) in scaled.enumerate_pixels() {
            let (u, v) = (u0 + x as i64, v0 + y as i64);
            if u >= 0 && v >= 0 && (u as u32) < self.image.width() && (v as u32) < self.image.height() {
                let q = self.image.get_pixel_mut(u as u32, v as u32);
                q.0[0] = q.0[0].min(p.0[0]);
            }
        }
    }

    /// Paints the board-mm rectangle `[min, max]` with `gray` (an occluder: a hand, a sleeve).
    pub fn occlude_mm(&mut self, min_mm: [f64; 2], max_mm: [f64; 2], gray: u8) {
        let (u0, v0) = self.to_texture(min_mm);
        let (u1, v1) = self.to_texture(max_mm);
        let clamp = |x: f64, n: u32| x.round().clamp(0.0, n as f64) as u32;
        for v in clamp(v0, self.image.height())..clamp(v1, self.image.height()) {
            for u in clamp(u0, self.image.width())..clamp(u1, self.image.width()) {
                self.image.put_pixel(u, v, image::Luma([gray]));
            }
        }
    }

    /// Texture edge coordinates (px) of a board point (mm).
    fn to_texture(&self, p_mm: [f64; 2]) -> (f64, f64) {
        ((p_mm[0] - self.origin_mm[0]) * self.px_per_mm, (p_mm[1] - self.origin_mm[1]) * self.px_per_mm)
    }

    /// The texture image.
    pub fn image(&self) -> &GrayImage {
        &self.image
    }

    /// Homography from texture pixel centres to board mm (z = 0 plane).
    pub fn board_from_texture(&self) -> Matrix3<f64> {
        let s = 1.0 / self.px_per_mm;
        Matrix3::new(s, 0.0, self.origin_mm[0] + 0.5 * s, 0.0, s, self.origin_mm[1] + 0.5 * s, 0.0, 0.0, 1.0)
    }
}

/// The pinhole camera matrix K (px) of the profile's intrinsics.
pub fn camera_matrix(k: &IntrinsicsConfig) -> Matrix3<f64> {
    Matrix3::new(k.fx_px, 0.0, k.cx_px, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 1.0)
}

/// Homography from board mm (z = 0 plane) to image px: `K [r1 r2 t]` of `camera_from_board`
/// (translation in mm). Lens distortion is not modelled.
pub fn image_from_board(k: &IntrinsicsConfig, camera_from_board: &Isometry3<f64>) -> Matrix3<f64> {
    let r = camera_from_board.rotation.to_rotation_matrix();
    let r = r.matrix();
    let t = camera_from_board.translation.vector;
    let rt = Matrix3::from_columns(&[r.column(0).into_owned(), r.column(1).into_owned(), t]);
    camera_matrix(k) * rt
}

/// Converts a nalgebra 3×3 matrix to an OpenCV `CV_64F` Mat.
pub(crate) fn mat3(m: &Matrix3<f64>) -> Result<Mat, VisionError> {
    let rows: [[f64; 3]; 3] = [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ];
    Ok(Mat::from_slice_2d(&rows)?)
}

/// A grey image as an owned OpenCV `CV_8UC1` Mat.
pub fn gray_to_mat(img: &GrayImage) -> Result<Mat, VisionError> {
    let m = Mat::new_rows_cols_with_data(img.height() as i32, img.width() as i32, img.as_raw())?;
    Ok(m.try_clone()?)
}

/// An 8-bit single-channel Mat as a grey image.
pub fn mat_to_gray(m: &Mat) -> Result<GrayImage, VisionError> {
    if m.typ() != CV_8UC1 {
        return Err(VisionError::Config(format!("expected an 8-bit grey image, got Mat type {}", m.typ())));
    }
    let m = if m.is_continuous() { m.clone() } else { m.try_clone()? };
    let data = m.data_bytes()?.to_vec();
    GrayImage::from_raw(m.cols() as u32, m.rows() as u32, data)
        .ok_or_else(|| VisionError::Config("image buffer size mismatch".into()))
}

/// Image degradations applied after projection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderEffects {
    /// Grey level of the scene outside the board (0..255).
    pub background: u8,
    /// Brightness gain applied to the whole image (1 = unchanged).
    pub gain: f64,
    /// Brightness offset, grey levels.
    pub offset: f64,
    /// Left-to-right lighting gradient: gain changes by this fraction across the image.
    pub gradient: f64,
    /// Gaussian blur standard deviation, px (0 = none; defocus and motion).
    pub blur_sigma_px: f64,
    /// Gaussian sensor noise standard deviation, grey levels.
    pub noise_sigma: f64,
}

impl RenderEffects {
    /// No degradation: a sharp, evenly lit, noiseless image.
    pub fn clean() -> Self {
        Self { background: 70, gain: 1.0, offset: 0.0, gradient: 0.0, blur_sigma_px: 0.0, noise_sigma: 0.0 }
    }

    /// Realistic seeded degradations: blur 0.3–0.9 px, noise 1–3 levels, gain 0.7–1.0,
    /// offset −10..+10, gradient ±20 %.
    pub fn random(rng: &mut fastrand::Rng) -> Self {
        Self {
            background: 40 + rng.u8(0..80),
            gain: 0.7 + 0.3 * rng.f64(),
            offset: -10.0 + 20.0 * rng.f64(),
            gradient: -0.2 + 0.4 * rng.f64(),
            blur_sigma_px: 0.3 + 0.6 * rng.f64(),
            noise_sigma: 1.0 + 2.0 * rng.f64(),
        }
    }
}

/// Supersampling factor of the renderer (anti-aliasing).
pub const SUPERSAMPLE: u32 = 2;

/// Renders `texture` seen by a `width`×`height` pinhole camera `k` with the board at
/// `camera_from_board` (mm), then applies `effects` (noise drawn from `rng`).
pub fn render(
    texture: &BoardTexture,
    k: &IntrinsicsConfig,
    width: u32,
    height: u32,
    camera_from_board: &Isometry3<f64>,
    effects: &RenderEffects,
    rng: &mut fastrand::Rng,
) -> Result<GrayImage, VisionError> {
    if width == 0 || height == 0 || width > 8192 || height > 8192 {
        return Err(VisionError::Config(format!("image size {width}x{height} px is out of range")));
    }
    let s = SUPERSAMPLE as f64;
    let off = (s - 1.0) / 2.0;
    let sup = Matrix3::new(s, 0.0, off, 0.0, s, off, 0.0, 0.0, 1.0);
    let m = sup * image_from_board(k, camera_from_board) * texture.board_from_texture();
    let src = gray_to_mat(texture.image())?;
    let mut big = Mat::default();
    imgproc::warp_perspective(
        &src,
        &mut big,
        &mat3(&m)?,
        Size::new((width * SUPERSAMPLE) as i32, (height * SUPERSAMPLE) as i32),
        imgproc::INTER_LINEAR,
        BORDER_CONSTANT,
        Scalar::all(effects.background as f64),
    )?;
    let mut small = Mat::default();
    imgproc::resize(&big, &mut small, Size::new(width as i32, height as i32), 0.0, 0.0, imgproc::INTER_AREA)?;
    let mut blurred = Mat::default();
    if effects.blur_sigma_px > 0.0 {
        imgproc::gaussian_blur(
            &small,
            &mut blurred,
            Size::new(0, 0),
            effects.blur_sigma_px,
            effects.blur_sigma_px,
            opencv::core::BORDER_REPLICATE,
        )?;
    } else {
        blurred = small;
    }
    // Lighting (gain with a left-to-right gradient, offset) and sensor noise, in OpenCV.
    let (w, h) = (width as i32, height as i32);
    let ramp: Vec<f32> = (0..width)
        .map(|x| (effects.gain * (1.0 + effects.gradient * (x as f64 / width as f64 - 0.5))) as f32)
        .collect();
    let ramp = opencv::core::repeat(&Mat::from_slice(&ramp)?, h, 1)?;
    let mut f = Mat::default();
    blurred.convert_to(&mut f, CV_32F, 1.0, 0.0)?;
    let mut lit = Mat::default();
    opencv::core::multiply(&f, &ramp, &mut lit, 1.0, -1)?;
    let mut noise = Mat::new_rows_cols_with_default(h, w, CV_32F, Scalar::all(0.0))?;
    if effects.noise_sigma > 0.0 {
        let mut cv_rng = opencv::core::RNG::new(rng.u64(1..))?;
        cv_rng.fill(
            &mut noise,
            opencv::core::RNG_NORMAL,
            &Scalar::all(0.0),
            &Scalar::all(effects.noise_sigma),
            false,
        )?;
    }
    let mut sum = Mat::default();
    opencv::core::add(&lit, &noise, &mut sum, &opencv::core::no_array(), -1)?;
    let mut out = Mat::default();
    // Rounds and saturates to 0..255.
    sum.convert_to(&mut out, CV_8UC1, 1.0, effects.offset)?;
    mat_to_gray(&out)
}
