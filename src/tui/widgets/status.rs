//! The tab bar (top) and status bar (bottom: profile, mode, ARMED/DISARMED, key hints).

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::Text;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Tabs};

use crate::tui::action::Screen;
use crate::tui::app::App;
use crate::tui::keymap;

/// Tab padding and divider, cells (ratatui's `Tabs` default padding, our one-space divider).
const TAB_PAD: u16 = 1;
const TAB_DIVIDER: &str = " ";

/// Draws the tab bar; returns each tab's cells (padding and title), for the mouse.
pub fn tabs(f: &mut Frame, area: Rect, app: &App) -> Vec<(Rect, Screen)> {
    let titles: Vec<Line> = Screen::ALL.iter().map(|s| Line::from(s.title())).collect();
    let tabs = Tabs::new(titles)
        .select(app.screen.index())
        .style(app.theme.dim())
        .highlight_style(app.theme.selected())
        .divider(TAB_DIVIDER);
    f.render_widget(tabs, area);
    // The same walk as `Tabs` renders: left pad, title, right pad, divider.
    let mut boxes = Vec::new();
    let mut x = area.x;
    for s in Screen::ALL {
        let w = TAB_PAD * 2 + Text::from(s.title()).width() as u16;
        let r = Rect::new(x, area.y, w, area.height.min(1)).intersection(area);
        if r.is_empty() {
            break;
        }
        boxes.push((r, s));
        x = x.saturating_add(w + TAB_DIVIDER.len() as u16);
    }
    boxes
}

/// Draws the two-line status bar: state on the first line, key hints on the second.
pub fn status(f: &mut Frame, area: Rect, app: &App) {
    let t = &app.theme;
    let armed = app.live.is_armed();
    let badge = if armed { Span::styled(" ARMED ", t.alarm()) } else { Span::styled(" DISARMED ", t.safe()) };
    let mut spans = vec![
        badge,
        Span::raw(" "),
        Span::styled(format!("profile {}", app.profile_name), t.title()),
        Span::raw(format!(
            "  robot {} @ {}  mode {}  camera {}",
            kebab(&format!("{:?}", app.profile.robot.kind)),
            app.profile.robot.host,
            kebab(&format!("{:?}", app.profile.session.mode)),
            kebab(&format!("{:?}", app.profile.camera.kind)),
        )),
    ];
    if let Some(state) = app.live.state_label() {
        spans.push(Span::raw("  "));
        spans.push(Span::styled(state, if armed { t.warn() } else { t.dim() }));
    }
    let msg = app.message.clone().unwrap_or_default();
    let lines = vec![
        Line::from(spans),
        Line::from(vec![
            Span::styled(msg, t.warn()),
            Span::raw("  "),
            Span::styled(keymap::footer(app.screen), t.dim()),
        ]),
    ];
    f.render_widget(Paragraph::new(lines), area);
}

/// `EliteEcEmulated` → `elite-ec-emulated`.
pub fn kebab(s: &str) -> String {
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if c.is_uppercase() {
            if i > 0 {
                out.push('-');
            }
            out.extend(c.to_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}
