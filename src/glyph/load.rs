//! Loading a raster: the header is checked (size, pixel limit) before anything is decoded.

use std::io::Cursor;
use std::path::Path;

use image::{DynamicImage, ImageReader, Limits};

use super::GlyphError;

/// Reads and decodes an image file, refusing zero-size images and images above `max_pixels`
/// (checked from the header, before decoding).
pub fn load_file(path: &Path, max_pixels: u64) -> Result<DynamicImage, GlyphError> {
    let bytes =
        std::fs::read(path).map_err(|source| GlyphError::Io { path: path.display().to_string(), source })?;
    load_bytes(&bytes, max_pixels)
}

/// Decodes an image from memory with the same checks as [`load_file`].
pub fn load_bytes(bytes: &[u8], max_pixels: u64) -> Result<DynamicImage, GlyphError> {
    let reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| GlyphError::Decode(image::ImageError::IoError(e)))?;
    let (width, height) = reader.into_dimensions()?;
    if width == 0 || height == 0 {
        return Err(GlyphError::ZeroSize { width, height });
    }
    let pixels = width as u64 * height as u64;
    if pixels > max_pixels {
        return Err(GlyphError::TooLarge { width, height, pixels, limit: max_pixels });
    }
    let mut reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| GlyphError::Decode(image::ImageError::IoError(e)))?;
    let mut limits = Limits::default();
    limits.max_image_width = Some(width);
    limits.max_image_height = Some(height);
    // 16 bytes per pixel covers every decoded layout (RGBA f32), plus slack for the decoder.
    limits.max_alloc = Some(pixels.saturating_mul(16).saturating_add(64 << 20));
    reader.limits(limits);
    Ok(reader.decode()?)
}
