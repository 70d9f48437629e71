//! Strokes screen: step through the decision log (basic strokes as traced, connections with
//! their reasons, the ordering), then the final strokes in writing order; corrections.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Color;
use ratatui::text::Line;
use ratatui::widgets::{Block, List, ListItem, ListState};

use super::{split_body, text_box};
use crate::tui::hitbox::CanvasMap;
use crate::tui::theme::Theme;
use crate::tui::widgets::canvas::{self, Layer, View};

/// A polyline to highlight, with an optional label at its start.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mark {
    /// Points, image px.
    pub points_px: Vec<[f64; 2]>,
    /// Label at the start (stroke number, basic-stroke id).
    pub label: Option<String>,
    /// Colour index (theme stroke colours), or `None` for the highlight colour.
    pub color: Option<usize>,
}

/// What the strokes screen shows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StrokesModel {
    /// Faded glyph ink, image px.
    pub ink_px: Vec<(f64, f64)>,
    /// Visible region, image px.
    pub bounds: [f64; 4],
    /// One row per decision, then one per final stroke.
    pub rows: Vec<String>,
    /// The row at the cursor.
    pub cursor: usize,
    /// What to draw for the row at the cursor.
    pub marks: Vec<Mark>,
    /// The cursor point for a split, image px.
    pub point_px: Option<[f64; 2]>,
    /// Explanation of the row at the cursor.
    pub detail: Vec<String>,
    /// Corrections applied so far (and how many can be redone).
    pub edits: Vec<String>,
}

/// Draws the strokes screen; returns where the glyph canvas went, for the mouse.
pub fn draw(f: &mut Frame, area: Rect, m: &StrokesModel, pane: usize, t: &Theme) -> CanvasMap {
    let [left, right] = split_body(area);
    let mut view = View::new(m.bounds);
    view.layers.push(Layer::Points(m.ink_px.clone(), if t.color { Color::DarkGray } else { Color::Reset }));
    for mark in &m.marks {
        let c = mark.color.map(|i| t.stroke(i)).unwrap_or(t.highlight());
        view.stroke(&mark.points_px, c, mark.label.clone());
    }
    if let Some(p) = m.point_px {
        view.layers.push(Layer::Label(p[0], p[1], "◆".into(), t.highlight()));
    }
    let map = canvas::draw(f, left, " strokes ", &view, t.dim());

    let [list_area, detail_area] = Layout::vertical([Constraint::Min(6), Constraint::Length(9)]).areas(right);
    let items: Vec<ListItem> = m.rows.iter().map(|r| ListItem::new(r.clone())).collect();
    let border = if pane == 0 { t.title() } else { t.dim() };
    let list = List::new(items)
        .block(Block::bordered().title(" decisions (←→ step, ↑↓ select) ").border_style(border))
        .highlight_style(t.selected());
    let mut state = ListState::default().with_selected(Some(m.cursor));
    f.render_stateful_widget(list, list_area, &mut state);
    let mut lines: Vec<Line> = m.detail.iter().map(|s| Line::raw(s.clone())).collect();
    if !m.edits.is_empty() {
        lines.push(Line::styled(format!("edits: {}", m.edits.join(", ")), t.warn()));
    }
    text_box(f, detail_area, " why ", lines, t);
    map
}
