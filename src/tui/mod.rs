//! The teaching console (ratatui + crossterm): glyph, strokes, gains and live screens.

use std::io::IsTerminal;

use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind};
use ratatui::widgets::{Block, Paragraph};

use crate::cli::Context;
use crate::command::{CommandError, CommandResult};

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

/// Opens the console on the given profile and runs it until the operator quits.
pub fn run_console(ctx: &Context) -> CommandResult {
    if !std::io::stdout().is_terminal() || !std::io::stdin().is_terminal() {
        return Err(CommandError::input(ConsoleError::NoTerminal));
    }
    // ratatui::init installs a panic hook that restores the terminal.
    let mut terminal = ratatui::init();
    let result = placeholder_loop(&mut terminal, ctx);
    ratatui::restore();
    result.map_err(|e| CommandError::runtime(ConsoleError::Io(e)))
}

fn placeholder_loop(terminal: &mut ratatui::DefaultTerminal, ctx: &Context) -> std::io::Result<()> {
    loop {
        terminal.draw(|f| {
            let text = format!(
                "scribe teaching console\n\nprofile: {}\nrobot: {:?} at {}\n\nq: quit",
                ctx.profile_name, ctx.profile.robot.kind, ctx.profile.robot.host
            );
            f.render_widget(Paragraph::new(text).block(Block::bordered().title(" scribe ")), f.area());
        })?;
        if let Event::Key(k) = event::read()?
            && k.kind == KeyEventKind::Press
            && matches!(k.code, KeyCode::Char('q') | KeyCode::Esc)
        {
            return Ok(());
        }
    }
}
