//! The tab bar (top) and status bar (bottom: profile, mode, ARMED/DISARMED, key hints).

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Tabs};

use crate::tui::action::Screen;
use crate::tui::app::App;
use crate::tui::keymap;

/// Draws the tab bar.
pub fn tabs(f: &mut Frame, area: Rect, app: &App) {
    let titles: Vec<Line> = Screen::ALL.iter().map(|s| Line::from(s.title())).collect();
    let tabs = Tabs::new(titles)
        .select(app.screen.index())
        .style(app.theme.dim())
        .highlight_style(app.theme.selected())
        .divider(" ");
    f.render_widget(tabs, area);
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
