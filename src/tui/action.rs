//! Everything the operator can ask for; keys map to these (see `keymap`), tests send them.

/// The four screens, in tab order (digits 1–4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Screen {
    /// Load a glyph image or character; extraction parameters.
    Glyph,
    /// Step through basic strokes and connection decisions; corrections.
    Strokes,
    /// DMP gains per stroke with live plots.
    Gains,
    /// Arm and supervise a live session.
    Live,
}

impl Screen {
    /// All screens in tab order.
    pub const ALL: [Screen; 4] = [Screen::Glyph, Screen::Strokes, Screen::Gains, Screen::Live];

    /// Tab title.
    pub fn title(self) -> &'static str {
        match self {
            Screen::Glyph => "1 Glyph",
            Screen::Strokes => "2 Strokes",
            Screen::Gains => "3 Gains",
            Screen::Live => "4 Live",
        }
    }

    /// Position in tab order.
    pub fn index(self) -> usize {
        Screen::ALL.iter().position(|s| *s == self).unwrap_or(0)
    }
}

/// An operator action.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Quit (asks first while armed).
    Quit,
    /// Show or hide the help overlay.
    ToggleHelp,
    /// Go to a screen.
    Show(Screen),
    /// Next screen.
    NextScreen,
    /// Previous screen.
    PrevScreen,
    /// Cursor up (previous item).
    Up,
    /// Cursor down (next item).
    Down,
    /// Decrease / step back.
    Left,
    /// Increase / step forward.
    Right,
    /// Switch pane.
    NextPane,
    /// Confirm a dialog or prompt.
    Confirm,
    /// Cancel a dialog or prompt.
    Cancel,
    /// Glyph: prompt for an image path.
    OpenImage,
    /// Glyph: prompt for a character to render.
    TypeChar,
    /// Glyph: prompt for a teach file to load (source, parameters, corrections, gains).
    OpenTeach,
    /// Glyph: cycle original / binary / skeleton view.
    CycleView,
    /// Strokes: jump to the first decision.
    FirstDecision,
    /// Strokes: jump to the final strokes.
    LastDecision,
    /// Strokes: split the selected stroke at the cursor point.
    Split,
    /// Strokes: merge the selected stroke with the next one.
    Merge,
    /// Strokes: reverse the selected stroke.
    Reverse,
    /// Strokes: move the selected stroke earlier in the order.
    MoveEarlier,
    /// Strokes: move the selected stroke later in the order.
    MoveLater,
    /// Strokes: delete the selected stroke.
    Delete,
    /// Strokes: join the basic strokes of the decision at the cursor into one stroke.
    Rejoin,
    /// Strokes: move the cursor point along the selected stroke, backwards.
    PointBack,
    /// Strokes: move the cursor point along the selected stroke, forwards.
    PointForward,
    /// Strokes: select the final stroke nearest to this point (image px, x right, y down) and
    /// put the cursor point on its nearest point (a mouse click on the canvas).
    Pick([i32; 2]),
    /// Undo the last correction.
    Undo,
    /// Redo.
    Redo,
    /// Save the teach file (source, parameters, edits).
    SaveTeach,
    /// Gains: fit every stroke with its gains.
    FitAll,
    /// Gains: save the skill YAML.
    SaveSkill,
    /// Live: arm (asks for confirmation).
    Arm,
    /// Live: pause (pen lifts, holds).
    Pause,
    /// Live: resume after a pause or hold.
    Resume,
    /// Live: abort the session safely (pen lifts, arm stops).
    Abort,
    /// Immediate stop, no confirmation (Space, Ctrl-C).
    EmergencyStop,
}
