//! Glyph screen: the loaded glyph (original, binary or skeleton view) and the extraction
//! parameters, re-extracting on every change.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;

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

/// Draws the glyph screen.
pub fn draw(f: &mut Frame, area: Rect, m: &GlyphModel, pane: usize, t: &Theme) {
    let [left, right] = split_body(area);
    let mut view = View::new(m.bounds);
    view.layers.push(Layer::Points(m.ink_px.clone(), t.ink()));
    canvas::draw(f, left, &format!(" {} ({}) ", m.source, m.view_name), &view, t.dim());
    let [params, info] = Layout::vertical([Constraint::Min(8), Constraint::Length(8)]).areas(right);
    param_list(f, params, " extraction (↑↓ select, ←→ change) ", &m.params, m.selected, pane == 0, t);
    let mut lines: Vec<Line> = m.summary.iter().map(|s| Line::raw(s.clone())).collect();
    lines.push(Line::styled("o open image  c character  t teach file  v view", t.dim()));
    text_box(f, info, " glyph ", lines, t);
}
