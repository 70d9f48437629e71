//! Loading a raster: the header is checked (size, pixel limit) before anything is decoded.

use std::io::Cursor;
use std::path::Path;

use image::{DynamicImage, ImageFormat, ImageReader, Limits};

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
    if reader.format() == Some(ImageFormat::Jpeg) && !jpeg_has_end(bytes) {
        // The JPEG decoder fills a cut-off scan with gray instead of failing.
        return Err(GlyphError::Decode(image::ImageError::IoError(std::io::Error::new(
            std::io::ErrorKind::UnexpectedEof,
            "truncated JPEG: no end-of-image marker after the scan data",
        ))));
    }
    let mut limits = Limits::default();
    limits.max_image_width = Some(width);
    limits.max_image_height = Some(height);
    // 16 bytes per pixel covers every decoded layout (RGBA f32), plus slack for the decoder.
    limits.max_alloc = Some(pixels.saturating_mul(16).saturating_add(64 << 20));
    reader.limits(limits);
    Ok(reader.decode()?)
}

/// Whether a JPEG stream has an end-of-image marker (FF D9) after its first start-of-scan
/// (FF DA). The header segments are walked by their length fields from the start-of-image
/// marker, so bytes inside them (an EXIF thumbnail) and data appended after the image (a motion
/// photo's video) are not mistaken for markers.
fn jpeg_has_end(bytes: &[u8]) -> bool {
    if !bytes.starts_with(&[0xFF, 0xD8]) {
        return false;
    }
    let mut at = 2;
    loop {
        // Fill bytes (FF FF ...) may precede a marker.
        while bytes.get(at) == Some(&0xFF) && bytes.get(at + 1) == Some(&0xFF) {
            at += 1;
        }
        let (Some(&0xFF), Some(&marker)) = (bytes.get(at), bytes.get(at + 1)) else {
            return false;
        };
        match marker {
            0xD9 => return true,
            // Stand-alone markers without a length.
            0x01 | 0xD0..=0xD8 => at += 2,
            _ => {
                let (Some(&hi), Some(&lo)) = (bytes.get(at + 2), bytes.get(at + 3)) else {
                    return false;
                };
                let body = usize::from(u16::from_be_bytes([hi, lo]));
                let next = at + 2 + body;
                if marker == 0xDA {
                    return bytes.get(next..).is_some_and(|rest| rest.windows(2).any(|w| w == [0xFF, 0xD9]));
                }
                at = next;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jpeg() -> Vec<u8> {
        let img = image::GrayImage::from_fn(64, 48, |x, y| {
            image::Luma([if (20..28).contains(&x) && y > 8 { 0 } else { 255 }])
        });
        let mut out = Cursor::new(Vec::new());
        DynamicImage::ImageLuma8(img).write_to(&mut out, ImageFormat::Jpeg).unwrap();
        out.into_inner()
    }

    #[test]
    fn a_whole_jpeg_loads() {
        let img = load_bytes(&jpeg(), 1 << 20).unwrap();
        assert_eq!((img.width(), img.height()), (64, 48));
    }

    #[test]
    fn a_truncated_jpeg_is_refused() {
        let bytes = jpeg();
        let scan = bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]).unwrap();
        for cut in [bytes.len() - 2, (scan + bytes.len()) / 2, scan + 20, scan / 2] {
            let e = load_bytes(&bytes[..cut], 1 << 20).unwrap_err();
            // Cut inside the scan: the decoder would fill it with gray; our check refuses it.
            if cut > scan {
                assert!(e.to_string().contains("truncated JPEG"), "cut at {cut}: {e}");
            }
        }
        // Trailing bytes after the end marker (some cameras append data) are fine.
        let mut longer = bytes.clone();
        longer.extend_from_slice(b"trailer");
        assert!(load_bytes(&longer, 1 << 20).is_ok());
        // ... even when they hold what looks like another start of scan.
        longer.extend_from_slice(&[0xFF, 0xDA, 0, 0, 1, 2]);
        assert!(load_bytes(&longer, 1 << 20).is_ok());
    }
}
