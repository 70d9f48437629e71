//! Modal overlays: help (generated from the key table), confirmations and text prompts.

use ratatui::Frame;
use ratatui::layout::{Constraint, Flex, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph, Wrap};

use crate::tui::app::{App, Confirm, Modal, Prompt};
use crate::tui::keymap;

/// A rectangle of `w`×`h` cells centred in `area` (clipped to it).
pub fn centered(area: Rect, w: u16, h: u16) -> Rect {
    let [v] = Layout::vertical([Constraint::Length(h.min(area.height))]).flex(Flex::Center).areas(area);
    let [r] = Layout::horizontal([Constraint::Length(w.min(area.width))]).flex(Flex::Center).areas(v);
    r
}

/// Draws the open modal, if any.
pub fn draw(f: &mut Frame, app: &App) {
    match &app.modal {
        None => {}
        Some(Modal::Help) => help(f, app),
        Some(Modal::Confirm(c)) => confirm(f, app, c),
        Some(Modal::Prompt(p)) => prompt(f, app, p),
    }
}

fn help(f: &mut Frame, app: &App) {
    let t = &app.theme;
    let line = |(keys, what): (String, &'static str)| {
        Line::from(vec![Span::styled(format!("{keys:>16}  "), t.title()), Span::raw(what)])
    };
    let mut lines: Vec<Line> = keymap::help_lines(app.screen).into_iter().map(line).collect();
    if app.mouse {
        lines.push(Line::styled(format!("{:>16}", "mouse"), t.dim()));
        lines.extend(keymap::mouse_help_lines(app.screen).into_iter().map(line));
    }
    let h = (lines.len() as u16 + 2).min(f.area().height);
    let area = centered(f.area(), 64, h);
    f.render_widget(Clear, area);
    let title = format!(" keys: {} screen (? or Esc closes) ", app.screen.title());
    f.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(title).border_style(t.title())),
        area,
    );
}

fn confirm(f: &mut Frame, app: &App, c: &Confirm) {
    let t = &app.theme;
    let p = &app.profile;
    let (title, mut lines) = match c {
        Confirm::Arm => (
            " ARM: the arm will move ",
            vec![
                Line::from(Span::styled("Arming starts the live session: the arm WILL MOVE.", t.alarm())),
                Line::raw(""),
                Line::raw(format!("profile   {}", app.profile_name)),
                Line::raw(format!("robot     {:?} ({:?}) at {}", p.robot.kind, p.robot.model, p.robot.host)),
                Line::raw(format!("mode      {:?}    camera {:?}", p.session.mode, p.camera.kind)),
                Line::raw(format!("strokes   {}", app.live.planned_strokes())),
                Line::raw(""),
                Line::raw("Space or Ctrl-C stops at any time, without confirmation."),
            ],
        ),
        Confirm::QuitWhileArmed => (
            " quit while armed? ",
            vec![
                Line::raw("A session is live. Quitting lifts the pen and stops the arm first."),
                Line::raw(""),
            ],
        ),
    };
    lines.push(Line::from(vec![
        Span::styled(" Enter ", t.selected()),
        Span::raw(" confirm    "),
        Span::styled(" Esc ", t.selected()),
        Span::raw(" cancel"),
    ]));
    let area = centered(f.area(), 66, lines.len() as u16 + 2);
    f.render_widget(Clear, area);
    f.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(Block::bordered().title(title).border_style(t.warn())),
        area,
    );
}

fn prompt(f: &mut Frame, app: &App, p: &Prompt) {
    let t = &app.theme;
    let mut lines =
        vec![Line::from(vec![Span::raw("> "), Span::styled(format!("{}_", p.text), t.selected())])];
    for c in p.completions.iter().take(6) {
        lines.push(Line::styled(c.clone(), t.dim()));
    }
    lines.push(Line::styled("Enter accept  Tab complete  Esc cancel", t.dim()));
    let area = centered(f.area(), 70, lines.len() as u16 + 2);
    f.render_widget(Clear, area);
    f.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(format!(" {} ", p.kind.title()))),
        area,
    );
}
