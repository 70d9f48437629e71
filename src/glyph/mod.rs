//! Glyph images: load any raster, convert to grayscale, binarize (Otsu or adaptive), crop,
//! remove specks, fill pinholes, thin to a one-pixel skeleton. Coordinates are `image` px.
