//! The teaching console (ratatui + crossterm + tokio): Glyph, Strokes, Gains and Live screens.
//!
//! The state lives in [`app::App`] (no terminal types, unit-testable); screens draw view models;
//! keys go through one table ([`keymap`]) from which the help overlay is generated. A live
//! session runs on background tasks and its own control thread; the console only reads its
//! telemetry and sends it commands, never blocking it.

pub mod action;
pub mod app;
pub mod keymap;
pub mod live_view;
pub mod screens;
pub mod session_link;
pub mod teach;
pub mod theme;
pub mod widgets;

use std::io::IsTerminal;
use std::time::Duration;

use ratatui::Frame;
use ratatui::crossterm::event::{self, Event, KeyEventKind};
use ratatui::layout::{Constraint, Layout};
use ratatui::widgets::{Block, Paragraph, Wrap};

use crate::cli::Context;
use crate::command::{CommandError, CommandResult};

/// Smallest usable terminal, cells.
pub const MIN_SIZE: (u16, u16) = (80, 24);

/// Errors of the console.
#[derive(Debug, thiserror::Error)]
pub enum ConsoleError {
    /// stdin/stdout are not a terminal.
    #[error("the console needs a terminal; for a headless run use `scribe write` (see `scribe --help`)")]
    NoTerminal,
    /// Terminal I/O failed.
    #[error("terminal I/O failed: {0}")]
    Io(#[from] std::io::Error),
}

/// Draws the whole console: tabs, the screen, the status bar and any modal.
pub fn draw(f: &mut Frame, app: &app::App) {
    let area = f.area();
    if area.width < MIN_SIZE.0 || area.height < MIN_SIZE.1 {
        let msg = format!(
            "terminal too small: {}×{}, need at least {}×{}\n\nSpace or Ctrl-C: stop   q: quit",
            area.width, area.height, MIN_SIZE.0, MIN_SIZE.1
        );
        f.render_widget(
            Paragraph::new(msg).wrap(Wrap { trim: true }).block(Block::bordered().title(" scribe ")),
            area,
        );
        return;
    }
    let [tabs, body, status] =
        Layout::vertical([Constraint::Length(1), Constraint::Min(10), Constraint::Length(2)]).areas(area);
    widgets::status::tabs(f, tabs, app);
    screens::draw(f, body, app);
    widgets::status::status(f, status, app);
    widgets::dialog::draw(f, app);
}

/// Opens the console on the given profile and runs it until the operator quits.
pub fn run_console(ctx: &Context) -> CommandResult {
    if !std::io::stdout().is_terminal() || !std::io::stdin().is_terminal() {
        return Err(CommandError::input(ConsoleError::NoTerminal));
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| CommandError::runtime(ConsoleError::Io(e)))?;
    let _enter = runtime.enter();
    let mut app = app::App::new(ctx, theme::Theme::from_env());
    app.live = live_view::LiveView::with_starter(Box::new(session_link::start));
    // ratatui::init installs a panic hook that restores the terminal; restore runs on every exit.
    let mut terminal = ratatui::init();
    let result = event_loop(&mut terminal, &mut app);
    app.live.shutdown();
    ratatui::restore();
    result.map_err(|e| CommandError::runtime(ConsoleError::Io(e)))
}

fn event_loop(terminal: &mut ratatui::DefaultTerminal, app: &mut app::App) -> std::io::Result<()> {
    const FRAME: Duration = Duration::from_millis(50);
    loop {
        terminal.draw(|f| draw(f, app))?;
        if event::poll(FRAME)? {
            match event::read()? {
                Event::Key(k) if k.kind == KeyEventKind::Press => app.handle_key(k),
                // Resizes redraw on the next loop; ratatui resizes the buffers itself.
                _ => {}
            }
        }
        app.tick();
        if app.should_quit {
            return Ok(());
        }
    }
}
#[cfg(test)]
mod keymap_tests;
#[cfg(test)]
mod tests;
