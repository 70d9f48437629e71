//! The key and mouse tables: the one place input is bound. The help overlay and the footer are
//! generated from them, so they cannot drift from what the keys and the mouse do. Mouse
//! gestures map to the same [`Action`]s as keys.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers, MouseButton, MouseEvent, MouseEventKind};

use super::action::{Action, Screen};
use super::hitbox::Hitboxes;

/// One key, with the modifiers it needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key {
    /// The key code.
    pub code: KeyCode,
    /// Ctrl, Alt... (Shift is implied by upper-case characters).
    pub mods: KeyModifiers,
}

const fn k(c: char) -> Key {
    Key { code: KeyCode::Char(c), mods: KeyModifiers::NONE }
}

const fn code(code: KeyCode) -> Key {
    Key { code, mods: KeyModifiers::NONE }
}

const fn ctrl(c: char) -> Key {
    Key { code: KeyCode::Char(c), mods: KeyModifiers::CONTROL }
}

impl Key {
    /// How the key is written in help: `q`, `Ctrl-c`, `Space`, `←`.
    pub fn label(&self) -> String {
        let base = match self.code {
            KeyCode::Char(' ') => "Space".to_string(),
            KeyCode::Char(c) => c.to_string(),
            KeyCode::Left => "←".into(),
            KeyCode::Right => "→".into(),
            KeyCode::Up => "↑".into(),
            KeyCode::Down => "↓".into(),
            KeyCode::Enter => "Enter".into(),
            KeyCode::Esc => "Esc".into(),
            KeyCode::Tab => "Tab".into(),
            KeyCode::BackTab => "Shift-Tab".into(),
            KeyCode::Home => "Home".into(),
            KeyCode::End => "End".into(),
            KeyCode::PageUp => "PgUp".into(),
            KeyCode::PageDown => "PgDn".into(),
            other => format!("{other:?}"),
        };
        if self.mods.contains(KeyModifiers::CONTROL) { format!("Ctrl-{base}") } else { base }
    }

    fn matches(&self, ev: &KeyEvent) -> bool {
        let mods = ev.modifiers - KeyModifiers::SHIFT;
        self.code == ev.code && self.mods == mods
    }
}

/// Where a binding applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Every screen.
    Global,
    /// One screen.
    On(Screen),
}

/// One entry of the key table.
#[derive(Debug, Clone, Copy)]
pub struct Binding {
    /// Keys that trigger it.
    pub keys: &'static [Key],
    /// Where it applies.
    pub scope: Scope,
    /// What it does.
    pub action: Action,
    /// One line of help.
    pub help: &'static str,
}

use Scope::{Global, On};
use Screen::{Gains, Glyph, Live, Strokes};

/// The key table. Order matters: earlier entries win, and help lists them in this order.
pub const BINDINGS: &[Binding] = &[
    // Safety first: these work everywhere, never behind a confirmation.
    Binding {
        keys: &[k(' '), ctrl('c')],
        scope: Global,
        action: Action::EmergencyStop,
        help: "emergency stop (no confirmation)",
    },
    Binding { keys: &[k('q')], scope: Global, action: Action::Quit, help: "quit (asks first while armed)" },
    Binding {
        keys: &[k('?'), code(KeyCode::F(1))],
        scope: Global,
        action: Action::ToggleHelp,
        help: "show or hide this help",
    },
    Binding { keys: &[k('1')], scope: Global, action: Action::Show(Glyph), help: "glyph screen" },
    Binding { keys: &[k('2')], scope: Global, action: Action::Show(Strokes), help: "strokes screen" },
    Binding { keys: &[k('3')], scope: Global, action: Action::Show(Gains), help: "gains screen" },
    Binding { keys: &[k('4')], scope: Global, action: Action::Show(Live), help: "live screen" },
    Binding { keys: &[code(KeyCode::Tab)], scope: Global, action: Action::NextPane, help: "next pane" },
    Binding {
        keys: &[code(KeyCode::BackTab)],
        scope: Global,
        action: Action::PrevScreen,
        help: "previous screen",
    },
    Binding { keys: &[code(KeyCode::Up), k('k')], scope: Global, action: Action::Up, help: "previous item" },
    Binding { keys: &[code(KeyCode::Down), k('j')], scope: Global, action: Action::Down, help: "next item" },
    Binding {
        keys: &[code(KeyCode::Left), k('h')],
        scope: Global,
        action: Action::Left,
        help: "step back / decrease",
    },
    Binding {
        keys: &[code(KeyCode::Right), k('l')],
        scope: Global,
        action: Action::Right,
        help: "step forward / increase",
    },
    Binding { keys: &[code(KeyCode::Enter)], scope: Global, action: Action::Confirm, help: "confirm" },
    Binding { keys: &[code(KeyCode::Esc)], scope: Global, action: Action::Cancel, help: "cancel / close" },
    // Glyph
    Binding {
        keys: &[k('o')],
        scope: On(Glyph),
        action: Action::OpenImage,
        help: "open an image (path, Tab completes)",
    },
    Binding {
        keys: &[k('c')],
        scope: On(Glyph),
        action: Action::TypeChar,
        help: "type a character to render",
    },
    Binding {
        keys: &[k('t')],
        scope: On(Glyph),
        action: Action::OpenTeach,
        help: "load a teach file (Tab completes)",
    },
    Binding {
        keys: &[k('v')],
        scope: On(Glyph),
        action: Action::CycleView,
        help: "view: original / binary / skeleton",
    },
    // Strokes
    Binding {
        keys: &[code(KeyCode::Home), k('g')],
        scope: On(Strokes),
        action: Action::FirstDecision,
        help: "first decision",
    },
    Binding {
        keys: &[code(KeyCode::End), k('G')],
        scope: On(Strokes),
        action: Action::LastDecision,
        help: "final strokes",
    },
    Binding {
        keys: &[k(','), k('<')],
        scope: On(Strokes),
        action: Action::PointBack,
        help: "cursor point back along the stroke",
    },
    Binding {
        keys: &[k('.'), k('>')],
        scope: On(Strokes),
        action: Action::PointForward,
        help: "cursor point forward along the stroke",
    },
    Binding {
        keys: &[k('s')],
        scope: On(Strokes),
        action: Action::Split,
        help: "split the stroke at the cursor point",
    },
    Binding {
        keys: &[k('m')],
        scope: On(Strokes),
        action: Action::Merge,
        help: "merge the stroke with the next one",
    },
    Binding {
        keys: &[k('r')],
        scope: On(Strokes),
        action: Action::Reverse,
        help: "reverse the stroke's direction",
    },
    Binding {
        keys: &[k('K')],
        scope: On(Strokes),
        action: Action::MoveEarlier,
        help: "write the stroke earlier",
    },
    Binding {
        keys: &[k('J')],
        scope: On(Strokes),
        action: Action::MoveLater,
        help: "write the stroke later",
    },
    Binding { keys: &[k('d')], scope: On(Strokes), action: Action::Delete, help: "delete the stroke" },
    Binding {
        keys: &[k('e')],
        scope: On(Strokes),
        action: Action::Rejoin,
        help: "join this decision's basic strokes into one stroke",
    },
    Binding { keys: &[k('u')], scope: Global, action: Action::Undo, help: "undo the last correction" },
    Binding { keys: &[ctrl('r'), k('U')], scope: Global, action: Action::Redo, help: "redo" },
    Binding { keys: &[k('w')], scope: Global, action: Action::SaveTeach, help: "save the teach file" },
    // Gains
    Binding { keys: &[k('f')], scope: On(Gains), action: Action::FitAll, help: "fit all strokes" },
    Binding { keys: &[k('S')], scope: On(Gains), action: Action::SaveSkill, help: "save the skill (YAML)" },
    // Live
    Binding {
        keys: &[k('a')],
        scope: On(Live),
        action: Action::Arm,
        help: "arm (shows what will move, asks)",
    },
    Binding { keys: &[k('p')], scope: On(Live), action: Action::Pause, help: "pause: pen lifts and holds" },
    Binding { keys: &[k('r')], scope: On(Live), action: Action::Resume, help: "resume" },
    Binding { keys: &[k('x')], scope: On(Live), action: Action::Abort, help: "abort: pen lifts, arm stops" },
];

/// The action bound to a key on a screen, if any. The emergency stop always wins; then a
/// screen's own bindings, then the global ones.
pub fn lookup(ev: &KeyEvent, screen: Screen) -> Option<Action> {
    let hit =
        |scope: Scope| BINDINGS.iter().find(|b| b.scope == scope && b.keys.iter().any(|kk| kk.matches(ev)));
    let estop =
        BINDINGS.iter().find(|b| b.action == Action::EmergencyStop && b.keys.iter().any(|kk| kk.matches(ev)));
    estop.or_else(|| hit(On(screen))).or_else(|| hit(Global)).map(|b| b.action)
}

/// Help lines `(keys, what)` for a screen: its own bindings, then the global ones.
pub fn help_lines(screen: Screen) -> Vec<(String, &'static str)> {
    let label = |b: &Binding| b.keys.iter().map(Key::label).collect::<Vec<_>>().join(" ");
    let own = BINDINGS.iter().filter(|b| b.scope == On(screen));
    let global = BINDINGS.iter().filter(|b| b.scope == Global);
    own.chain(global).map(|b| (label(b), b.help)).collect()
}

/// The short footer hint for a screen: its own keys, compact.
pub fn footer(screen: Screen) -> String {
    let mut parts: Vec<String> = BINDINGS
        .iter()
        .filter(|b| b.scope == On(screen))
        .map(|b| format!("{} {}", b.keys[0].label(), b.help.split([' ', ':', '(']).next().unwrap_or("")))
        .collect();
    parts.push("? help".into());
    parts.push("Space STOP".into());
    parts.join("  ")
}

/// A mouse gesture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gesture {
    /// Wheel turned up (away from the operator).
    WheelUp,
    /// Wheel turned down.
    WheelDown,
    /// Left button pressed.
    LeftClick,
}

impl Gesture {
    /// How the gesture is written in help.
    pub fn label(self) -> &'static str {
        match self {
            Gesture::WheelUp => "wheel ↑",
            Gesture::WheelDown => "wheel ↓",
            Gesture::LeftClick => "click",
        }
    }
}

/// What a mouse binding does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MouseAction {
    /// The same action as a key (the key table stays the source of truth).
    Act(Action),
    /// Show the screen whose tab is under the pointer.
    TabUnderPointer,
    /// [`Action::Pick`] the image point under the pointer (Strokes canvas).
    PickUnderPointer,
}

/// One entry of the mouse table.
#[derive(Debug, Clone, Copy)]
pub struct MouseBinding {
    /// The gesture.
    pub gesture: Gesture,
    /// Where it applies.
    pub scope: Scope,
    /// What it does.
    pub action: MouseAction,
    /// Where the pointer must be, for help (`tab`, `canvas`), or empty for anywhere.
    pub place: &'static str,
    /// One line of help.
    pub help: &'static str,
}

/// The mouse table. Earlier entries win; help lists them after the keys, in this order.
pub const MOUSE_BINDINGS: &[MouseBinding] = &[
    MouseBinding {
        gesture: Gesture::LeftClick,
        scope: Global,
        action: MouseAction::TabUnderPointer,
        place: "tab",
        help: "switch to that screen",
    },
    MouseBinding {
        gesture: Gesture::LeftClick,
        scope: On(Strokes),
        action: MouseAction::PickUnderPointer,
        place: "canvas",
        help: "select the nearest stroke, cursor point there",
    },
    MouseBinding {
        gesture: Gesture::WheelDown,
        scope: On(Strokes),
        action: MouseAction::Act(Action::Right),
        place: "",
        help: "step forward through the decisions",
    },
    MouseBinding {
        gesture: Gesture::WheelUp,
        scope: On(Strokes),
        action: MouseAction::Act(Action::Left),
        place: "",
        help: "step back through the decisions",
    },
    MouseBinding {
        gesture: Gesture::WheelUp,
        scope: On(Gains),
        action: MouseAction::Act(Action::Right),
        place: "",
        help: "increase the selected gain",
    },
    MouseBinding {
        gesture: Gesture::WheelDown,
        scope: On(Gains),
        action: MouseAction::Act(Action::Left),
        place: "",
        help: "decrease the selected gain",
    },
    MouseBinding {
        gesture: Gesture::WheelUp,
        scope: On(Glyph),
        action: MouseAction::Act(Action::Right),
        place: "",
        help: "increase the selected parameter",
    },
    MouseBinding {
        gesture: Gesture::WheelDown,
        scope: On(Glyph),
        action: MouseAction::Act(Action::Left),
        place: "",
        help: "decrease the selected parameter",
    },
];

/// The gesture of a crossterm mouse event, if it is one the console uses.
pub fn gesture(ev: &MouseEvent) -> Option<Gesture> {
    match ev.kind {
        MouseEventKind::ScrollUp => Some(Gesture::WheelUp),
        MouseEventKind::ScrollDown => Some(Gesture::WheelDown),
        MouseEventKind::Down(MouseButton::Left) => Some(Gesture::LeftClick),
        _ => None,
    }
}

/// The action of a mouse event on a screen, given where things were drawn in the last frame.
/// A screen's own bindings are tried before the global ones; a binding whose place is not
/// under the pointer (no tab, outside the canvas) does not match.
pub fn mouse_lookup(ev: &MouseEvent, screen: Screen, hit: &Hitboxes) -> Option<Action> {
    let g = gesture(ev)?;
    let resolve = |b: &MouseBinding| match b.action {
        MouseAction::Act(a) => Some(a),
        MouseAction::TabUnderPointer => hit.tab_at(ev.column, ev.row).map(Action::Show),
        MouseAction::PickUnderPointer => hit
            .strokes_canvas
            .filter(|_| screen == Screen::Strokes)
            .and_then(|c| c.cell_to_px(ev.column, ev.row))
            .map(|p| Action::Pick([p[0].round() as i32, p[1].round() as i32])),
    };
    let own = MOUSE_BINDINGS.iter().filter(|b| b.gesture == g && b.scope == On(screen));
    let global = MOUSE_BINDINGS.iter().filter(|b| b.gesture == g && b.scope == Global);
    own.chain(global).find_map(resolve)
}

/// Help lines `(gesture, what)` for the mouse on a screen: its own bindings, then the global ones.
pub fn mouse_help_lines(screen: Screen) -> Vec<(String, &'static str)> {
    let label = |b: &MouseBinding| {
        if b.place.is_empty() {
            b.gesture.label().to_string()
        } else {
            format!("{} {}", b.gesture.label(), b.place)
        }
    };
    let own = MOUSE_BINDINGS.iter().filter(|b| b.scope == On(screen));
    let global = MOUSE_BINDINGS.iter().filter(|b| b.scope == Global);
    own.chain(global).map(|b| (label(b), b.help)).collect()
}
