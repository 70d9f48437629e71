//! The teaching console (ratatui + crossterm + tokio): Glyph, Strokes, Gains and Live screens.
//!
//! The state lives in [`app::App`] (no terminal types, unit-testable); screens draw view models;
//! keys and mouse gestures go through one table ([`keymap`]) from which the help overlay is
//! generated. The glyph is a picture where the terminal can show one ([`pictures`]). A live
//! session runs on background tasks and its own control thread; the console only reads its
//! telemetry and sends it commands, never blocking it.

pub mod action;
pub mod app;
pub mod hitbox;
pub mod keymap;
pub mod live_view;
pub mod pictures;
pub mod screens;
pub mod session_link;
pub mod teach;
pub mod theme;
pub mod widgets;

use std::io::IsTerminal;
use std::time::Duration;

use ratatui::Frame;
use ratatui::crossterm::event::{self, DisableMouseCapture, EnableMouseCapture, Event, KeyEventKind};
use ratatui::crossterm::execute;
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

/// Options of `scribe console`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ConsoleArgs {
    /// Draw the glyph with braille dots only: no graphics-protocol query, no pictures (also
    /// when SCRIBE_NO_IMAGES is set).
    #[arg(long)]
    pub no_images: bool,
    /// Leave the mouse to the terminal (e.g. for selecting text) instead of capturing it (also
    /// when SCRIBE_NO_MOUSE is set).
    #[arg(long)]
    pub no_mouse: bool,
}

/// Whether an environment flag is set (present, not empty, not `0`).
fn env_flag(name: &str) -> bool {
    std::env::var_os(name).is_some_and(|v| !v.is_empty() && v != "0")
}

/// Draws the whole console: tabs, the screen, the status bar and any modal; remembers where
/// the tabs and the Strokes canvas went (`app.hit`) for the mouse.
pub fn draw(f: &mut Frame, app: &mut app::App) {
    app.hit = hitbox::Hitboxes::default();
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
    app.hit.tabs = widgets::status::tabs(f, tabs, app);
    app.hit.strokes_canvas = screens::draw(f, body, app);
    widgets::status::status(f, status, app);
    widgets::dialog::draw(f, app);
}

/// Opens the console on the given profile and runs it until the operator quits.
pub fn run_console(ctx: &Context, args: &ConsoleArgs) -> CommandResult {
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
    // The graphics query reads the terminal's reply from stdin: before raw mode, the alternate
    // screen and any event read.
    app.pictures = pictures::Pictures::detect(args.no_images || env_flag("SCRIBE_NO_IMAGES"));
    app.mouse = !(args.no_mouse || env_flag("SCRIBE_NO_MOUSE"));
    tracing::info!(target: "scribe::console", pictures = app.pictures.label(), mouse = app.mouse, "console");
    let mut guard = TerminalGuard::init(app.mouse).map_err(|e| CommandError::runtime(ConsoleError::Io(e)))?;
    let result = event_loop(&mut guard.terminal, &mut app);
    app.live.shutdown();
    drop(guard);
    result.map_err(|e| CommandError::runtime(ConsoleError::Io(e)))
}

/// The terminal in raw mode on the alternate screen, mouse captured if asked; restored (mouse
/// released, raw mode off, main screen) when dropped and, through the panic hook, on a panic.
struct TerminalGuard {
    terminal: ratatui::DefaultTerminal,
}

impl TerminalGuard {
    fn init(mouse: bool) -> std::io::Result<Self> {
        // try_init installs ratatui's restoring panic hook; ours runs first and releases the mouse.
        let terminal = ratatui::try_init().inspect_err(|_| restore_terminal())?;
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            restore_terminal();
            prev(info);
        }));
        let guard = Self { terminal };
        if mouse {
            execute!(std::io::stdout(), EnableMouseCapture)?;
        }
        Ok(guard)
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        restore_terminal();
    }
}

/// Releases the mouse and restores the terminal (both harmless when already done).
fn restore_terminal() {
    let _ = execute!(std::io::stdout(), DisableMouseCapture);
    ratatui::restore();
}

fn event_loop(terminal: &mut ratatui::DefaultTerminal, app: &mut app::App) -> std::io::Result<()> {
    const FRAME: Duration = Duration::from_millis(50);
    loop {
        terminal.draw(|f| draw(f, app))?;
        if event::poll(FRAME)? {
            // Everything already queued (mouse motion comes in bursts), then one redraw.
            handle_event(app, event::read()?);
            while !app.should_quit && event::poll(Duration::ZERO)? {
                handle_event(app, event::read()?);
            }
        }
        app.tick();
        if app.should_quit {
            return Ok(());
        }
    }
}

/// Turns one terminal event into key or mouse handling (key presses only, not releases).
fn handle_event(app: &mut app::App, ev: Event) {
    match ev {
        Event::Key(k) if k.kind == KeyEventKind::Press => app.handle_key(k),
        Event::Mouse(m) => app.handle_mouse(m),
        // Resizes redraw on the next loop; ratatui resizes the buffers itself.
        _ => {}
    }
}

#[cfg(test)]
mod keymap_tests;
#[cfg(test)]
mod mouse_tests;
#[cfg(test)]
mod tests;
