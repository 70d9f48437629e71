//! Colours and styles: the 16 named ANSI colours only, and `NO_COLOR` respected (then
//! selection and alarms are shown by reverse video and bold alone).

use ratatui::style::{Color, Modifier, Style};

/// The console's styles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Theme {
    /// Whether colours are used (false when `NO_COLOR` is set and not empty).
    pub color: bool,
}

impl Default for Theme {
    fn default() -> Self {
        Self { color: true }
    }
}

const STROKE_COLORS: [Color; 6] = [
    Color::LightRed,
    Color::LightBlue,
    Color::LightGreen,
    Color::LightMagenta,
    Color::LightCyan,
    Color::Yellow,
];

impl Theme {
    /// Colours unless `NO_COLOR` is set to a non-empty value (<https://no-color.org>).
    pub fn from_env() -> Self {
        Self { color: std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()) }
    }

    fn fg(&self, c: Color) -> Style {
        if self.color { Style::new().fg(c) } else { Style::new() }
    }

    /// The ARMED badge and alarms: white on red, bold; reverse bold without colour.
    pub fn alarm(&self) -> Style {
        if self.color {
            Style::new().fg(Color::White).bg(Color::Red).add_modifier(Modifier::BOLD)
        } else {
            Style::new().add_modifier(Modifier::REVERSED | Modifier::BOLD)
        }
    }

    /// The DISARMED badge: green.
    pub fn safe(&self) -> Style {
        self.fg(Color::Green).add_modifier(Modifier::BOLD)
    }

    /// Selected row or item: reverse video and bold, with colour when allowed.
    pub fn selected(&self) -> Style {
        self.fg(Color::Yellow).add_modifier(Modifier::REVERSED | Modifier::BOLD)
    }

    /// Titles and headings.
    pub fn title(&self) -> Style {
        self.fg(Color::Cyan).add_modifier(Modifier::BOLD)
    }

    /// Secondary text.
    pub fn dim(&self) -> Style {
        self.fg(Color::DarkGray)
    }

    /// Good values.
    pub fn ok(&self) -> Style {
        self.fg(Color::Green)
    }

    /// Warnings (holds, values near a limit).
    pub fn warn(&self) -> Style {
        self.fg(Color::Yellow).add_modifier(Modifier::BOLD)
    }

    /// Errors.
    pub fn error(&self) -> Style {
        self.fg(Color::LightRed).add_modifier(Modifier::BOLD)
    }

    /// Colour of stroke `i` on the canvases (white without colour).
    pub fn stroke(&self, i: usize) -> Color {
        if self.color { STROKE_COLORS[i % STROKE_COLORS.len()] } else { Color::Reset }
    }

    /// Colour of faded ink and demo curves.
    pub fn ink(&self) -> Color {
        if self.color { Color::Gray } else { Color::Reset }
    }

    /// Colour of highlighted items on canvases.
    pub fn highlight(&self) -> Color {
        if self.color { Color::Yellow } else { Color::Reset }
    }
}
