//! Glyph screen: the loaded glyph (original, binary or skeleton view) and the extraction
//! parameters, re-extracting on every change. The glyph is a picture when the terminal can
//! show one (see [`crate::tui::pictures`]), else braille dots.

use ratatui::Frame;
use ratatui::layout::{Constraint, Flex, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::Block;
use ratatui_image::protocol::StatefulProtocol;
use ratatui_image::{FilterType, Resize, StatefulImage};

use super::{param_list, split_body, text_box};
use crate::tui::theme::Theme;
use crate::tui::widgets::canvas::{self, Layer, View};

/// What the glyph screen shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GlyphModel {
    /// Where the glyph came from (path, character, demo).
    pub source: String,
    /// Which view: `original`, `binary` or `skeleton`.
    pub view_name: String,
    /// Dark pixels of the chosen view, image px (x right, y down).
    pub ink_px: Vec<(f64, f64)>,
    /// Visible region, image px.
    pub bounds: [f64; 4],
    /// Extraction parameters: name and value.
    pub params: Vec<(String, String)>,
    /// Selected parameter.
    pub selected: usize,
    /// Summary lines (size, strokes found, time).
    pub summary: Vec<String>,
}

/// A picture of the glyph and the renderer's name (`sixel`, `halfblocks`...).
pub struct Picture<'a> {
    /// The encoded image (re-encoded by `ratatui-image` when the area changes).
    pub protocol: &'a mut StatefulProtocol,
    /// Renderer name, shown in the title.
    pub label: &'static str,
}

/// Draws the glyph screen: the picture when given, else the braille dots of `m.ink_px`.
pub fn draw(f: &mut Frame, area: Rect, m: &GlyphModel, pane: usize, t: &Theme, picture: Option<Picture>) {
    let [left, right] = split_body(area);
    match picture {
        Some(p) => {
            let title = format!(" {} ({}, {}) ", m.source, m.view_name, p.label);
            let block = Block::bordered().title(title).border_style(t.dim());
            let inner = block.inner(left);
            f.render_widget(block, left);
            let resize = Resize::Scale(Some(FilterType::Triangle));
            let size = p.protocol.size_for(resize.clone(), inner.as_size());
            let [v] = Layout::vertical([Constraint::Length(size.height)]).flex(Flex::Center).areas(inner);
            let [cell] = Layout::horizontal([Constraint::Length(size.width)]).flex(Flex::Center).areas(v);
            f.render_stateful_widget(StatefulImage::default().resize(resize), cell, p.protocol);
            if let Some(Err(e)) = p.protocol.last_encoding_result() {
                tracing::warn!(target: "scribe::console", "picture encoding failed: {e}");
            }
        }
        None => {
            let mut view = View::new(m.bounds);
            view.layers.push(Layer::Points(m.ink_px.clone(), t.ink()));
            canvas::draw(f, left, &format!(" {} ({}) ", m.source, m.view_name), &view, t.dim());
        }
    }
    let [params, info] = Layout::vertical([Constraint::Min(8), Constraint::Length(8)]).areas(right);
    param_list(f, params, " extraction (↑↓ select, ←→ change) ", &m.params, m.selected, pane == 0, t);
    let mut lines: Vec<Line> = m.summary.iter().map(|s| Line::raw(s.clone())).collect();
    lines.push(Line::styled("o open image  c character  t teach file  v view", t.dim()));
    text_box(f, info, " glyph ", lines, t);
}
