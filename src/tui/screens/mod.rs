//! The four screens. Each renders a view model that the teaching state (or the live view)
//! produces, so drawing needs no domain logic.

pub mod gains;
pub mod glyph;
pub mod live;
pub mod strokes;

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Block, List, ListItem, ListState, Paragraph};

use super::action::Screen;
use super::app::App;
use super::hitbox::CanvasMap;
use super::theme::Theme;

/// A bordered list of `(name, value)` rows with one selected.
pub fn param_list(
    f: &mut Frame,
    area: Rect,
    title: &str,
    rows: &[(String, String)],
    selected: usize,
    focused: bool,
    t: &Theme,
) {
    let items: Vec<ListItem> = rows.iter().map(|(n, v)| ListItem::new(format!("{n:<22} {v}"))).collect();
    let border = if focused { t.title() } else { t.dim() };
    let list = List::new(items)
        .block(Block::bordered().title(title.to_string()).border_style(border))
        .highlight_style(t.selected());
    let mut state = ListState::default().with_selected(Some(selected.min(rows.len().saturating_sub(1))));
    f.render_stateful_widget(list, area, &mut state);
}

/// A bordered paragraph of lines.
pub fn text_box(f: &mut Frame, area: Rect, title: &str, lines: Vec<Line<'static>>, t: &Theme) {
    f.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(title.to_string()).border_style(t.dim())),
        area,
    );
}

/// Left (square-ish canvas) and right columns of the body.
pub fn split_body(area: Rect) -> [Rect; 2] {
    // A braille cell is about twice as high as wide: a square canvas is 2h wide.
    let w = (area.height as u32 * 2).min(area.width as u32 * 6 / 10) as u16;
    Layout::horizontal([Constraint::Length(w), Constraint::Min(20)]).areas(area)
}

/// Draws the screen the app shows; returns the Strokes canvas when that screen was drawn.
pub fn draw(f: &mut Frame, area: Rect, app: &mut App) -> Option<CanvasMap> {
    match app.screen {
        Screen::Glyph => {
            let teach = &app.teach;
            let picture = if app.pictures.shows(teach.view(), app.theme.color) {
                let label = app.pictures.label();
                app.pictures
                    .protocol_for(teach.picture_key(), || teach.view_image())
                    .map(|protocol| glyph::Picture { protocol, label })
            } else {
                None
            };
            glyph::draw(f, area, &teach.glyph_model(), app.pane, &app.theme, picture);
            None
        }
        Screen::Strokes => Some(strokes::draw(f, area, &app.teach.strokes_model(), app.pane, &app.theme)),
        Screen::Gains => {
            gains::draw(f, area, &app.teach.gains_model(), app.pane, &app.theme);
            None
        }
        Screen::Live => {
            live::draw(f, area, &app.live.snapshot, &app.log, &app.theme);
            None
        }
    }
}
