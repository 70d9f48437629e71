//! Pictures on the Glyph screen through `ratatui-image`: the terminal's graphics protocol
//! (kitty, sixel, iTerm2) is queried once at start-up, before the alternate screen; without one
//! the image is drawn with coloured half blocks. The braille canvas stays the fallback (forced
//! with `--no-images`, and used whenever colours are off) and for every overlay.

use std::io::IsTerminal;

use image::{DynamicImage, Rgba};
use ratatui_image::picker::cap_parser::QueryStdioOptions;
use ratatui_image::picker::{Picker, ProtocolType};
use ratatui_image::protocol::StatefulProtocol;

use super::teach::GlyphView;

/// How long the start-up query waits for the terminal's reply, ms. Terminals answer the
/// device-status report within a few ms; a pty that never answers costs this once.
pub const QUERY_TIMEOUT_MS: i32 = 500;

/// Identity of a picture: the teaching state's image revision and the view shown.
pub type PictureKey = (u64, GlyphView);

/// The picture renderer and the last encoded picture.
#[derive(Default)]
pub struct Pictures {
    picker: Option<Picker>,
    cached: Option<(PictureKey, StatefulProtocol)>,
}

impl Pictures {
    /// No pictures: the braille canvas only.
    pub fn off() -> Self {
        Self::default()
    }

    /// Pictures through the given picker (tests use [`Picker::halfblocks`]).
    pub fn with_picker(mut picker: Picker) -> Self {
        // The glyph is dark ink on paper: letterbox with paper, not transparent black.
        picker.set_background_color(Some(Rgba([255u8, 255, 255, 255])));
        Self { picker: Some(picker), cached: None }
    }

    /// Asks the terminal which graphics protocol it speaks (call before raw mode and the
    /// alternate screen, and before reading any event). `disabled` (or stdin/stdout not being a
    /// terminal) gives no pictures; a failed or unanswered query gives half blocks.
    pub fn detect(disabled: bool) -> Self {
        if disabled {
            return Self::off();
        }
        if !std::io::stdout().is_terminal() || !std::io::stdin().is_terminal() {
            return Self::with_picker(Picker::halfblocks());
        }
        let options = QueryStdioOptions { timeout_ms: QUERY_TIMEOUT_MS, ..QueryStdioOptions::default() };
        match Picker::from_query_stdio_with_options(options) {
            Ok(p) => Self::with_picker(p),
            Err(e) => {
                tracing::warn!(target: "scribe::console", "graphics query failed ({e}); half blocks");
                Self::with_picker(Picker::halfblocks())
            }
        }
    }

    /// The protocol in use, `None` when pictures are off.
    pub fn protocol(&self) -> Option<ProtocolType> {
        self.picker.as_ref().map(Picker::protocol_type)
    }

    /// Short name of the renderer: `kitty`, `sixel`, `iterm2`, `halfblocks` or `braille`.
    pub fn label(&self) -> &'static str {
        match self.protocol() {
            None => "braille",
            Some(ProtocolType::Halfblocks) => "halfblocks",
            Some(ProtocolType::Sixel) => "sixel",
            Some(ProtocolType::Kitty) => "kitty",
            Some(ProtocolType::Iterm2) => "iterm2",
        }
    }

    /// Whether a view is drawn as a picture. With a graphics protocol every view is; with half
    /// blocks (2 px per cell, colour needed) only the original, whose grey levels braille cannot
    /// show: the binary and one-pixel skeleton views keep the braille canvas, which has four
    /// times the resolution.
    pub fn shows(&self, view: GlyphView, color: bool) -> bool {
        match self.protocol() {
            None => false,
            Some(ProtocolType::Halfblocks) => color && view == GlyphView::Original,
            Some(_) => true,
        }
    }

    /// The encoded picture for `key`, made from `image()` when the key changed (a new glyph,
    /// new parameters or another view). `None` when pictures are off or there is no image.
    pub fn protocol_for(
        &mut self,
        key: PictureKey,
        image: impl FnOnce() -> Option<DynamicImage>,
    ) -> Option<&mut StatefulProtocol> {
        let picker = self.picker.as_ref()?;
        if self.cached.as_ref().is_none_or(|(k, _)| *k != key) {
            self.cached = image().map(|img| (key, picker.new_resize_protocol(img)));
        }
        self.cached.as_mut().map(|(_, p)| p)
    }
}
