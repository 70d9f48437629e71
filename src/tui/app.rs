//! The console's state and how actions change it. No terminal types here beyond key and mouse
//! events: everything is testable without a terminal.

use std::collections::VecDeque;
use std::path::PathBuf;

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers, MouseEvent};

use super::action::{Action, Screen};
use super::hitbox::Hitboxes;
use super::keymap;
use super::live_view::LiveView;
use super::pictures::Pictures;
use super::theme::Theme;
use crate::cli::Context;
use crate::profile::Profile;

/// What a confirmation dialog is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Confirm {
    /// Arm the live session (shows profile, robot kind and host, mode).
    Arm,
    /// Quit while a session is live: stop safely first.
    QuitWhileArmed,
}

/// What a text prompt asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PromptKind {
    /// A path to a glyph image (Tab completes).
    ImagePath,
    /// A character to render from the reference data.
    Character,
    /// A teach file to load.
    TeachFile,
}

impl PromptKind {
    /// Title of the prompt.
    pub fn title(self) -> &'static str {
        match self {
            PromptKind::ImagePath => "open image",
            PromptKind::Character => "character to render",
            PromptKind::TeachFile => "load teach file",
        }
    }
}

/// A text prompt being edited.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Prompt {
    /// What is asked.
    pub kind: PromptKind,
    /// The text so far.
    pub text: String,
    /// Completions of the text (paths), shown under it.
    pub completions: Vec<String>,
}

/// A modal overlay; while one is open it takes the keys.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Modal {
    /// The key help.
    Help,
    /// A yes/no question.
    Confirm(Confirm),
    /// A text prompt.
    Prompt(Prompt),
}

/// The whole console state.
pub struct App {
    /// Styles.
    pub theme: Theme,
    /// The screen shown.
    pub screen: Screen,
    /// The open modal, if any.
    pub modal: Option<Modal>,
    /// Set when the console should exit.
    pub should_quit: bool,
    /// The profile in force.
    pub profile: Profile,
    /// Its name.
    pub profile_name: String,
    /// Teaching state: glyph, strokes, edits, gains.
    pub teach: super::teach::Teach,
    /// The live session, if one was armed.
    pub live: LiveView,
    /// The last status message (errors, confirmations).
    pub message: Option<String>,
    /// Recent log lines shown on the live screen.
    pub log: VecDeque<String>,
    /// Focused pane on screens with two panes.
    pub pane: usize,
    /// How the Glyph screen draws pictures (off: braille only).
    pub pictures: Pictures,
    /// Where the last frame drew the tabs and the Strokes canvas (set by `draw`).
    pub hit: Hitboxes,
    /// Whether the mouse is captured (its bindings are listed in help only then).
    pub mouse: bool,
}

impl App {
    /// A console on the given profile with the embedded demo glyph loaded.
    pub fn new(ctx: &Context, theme: Theme) -> Self {
        let mut app = Self {
            theme,
            screen: Screen::Glyph,
            modal: None,
            should_quit: false,
            profile: ctx.profile.clone(),
            profile_name: ctx.profile_name.clone(),
            teach: super::teach::Teach::new(&ctx.profile),
            live: LiveView::default(),
            message: None,
            log: VecDeque::new(),
            pane: 0,
            pictures: Pictures::off(),
            hit: Hitboxes::default(),
            mouse: true,
        };
        app.teach.load_demo(&ctx.profile);
        app.message = app.teach.take_message();
        app
    }

    /// Adds a line to the log pane (the last 200 are kept).
    pub fn log_line(&mut self, line: impl Into<String>) {
        let line = line.into();
        tracing::info!(target: "scribe::console", "{line}");
        self.log.push_back(line);
        while self.log.len() > 200 {
            self.log.pop_front();
        }
    }

    /// Handles one key press.
    pub fn handle_key(&mut self, ev: KeyEvent) {
        // The emergency stop works in every state, modal or not.
        if let Some(Action::EmergencyStop) = keymap::lookup(&ev, self.screen) {
            self.apply(Action::EmergencyStop);
            return;
        }
        if let Some(Modal::Prompt(p)) = &mut self.modal {
            match ev.code {
                KeyCode::Enter => self.apply(Action::Confirm),
                KeyCode::Esc => self.apply(Action::Cancel),
                KeyCode::Backspace => {
                    p.text.pop();
                    p.completions = complete(p);
                }
                KeyCode::Tab => {
                    if let Some(c) = p.completions.first() {
                        p.text = c.clone();
                    }
                    p.completions = complete(p);
                }
                KeyCode::Char(c) if !ev.modifiers.contains(KeyModifiers::CONTROL) => {
                    p.text.push(c);
                    p.completions = complete(p);
                }
                _ => {}
            }
            return;
        }
        if let Some(action) = keymap::lookup(&ev, self.screen) {
            self.apply(action);
        }
    }

    /// Handles one mouse event: the gesture becomes the same action a key would give (see
    /// [`keymap::MOUSE_BINDINGS`]), placed with the last frame's hit boxes. While a modal is
    /// open the mouse does nothing (modals answer keys only).
    pub fn handle_mouse(&mut self, ev: MouseEvent) {
        if self.modal.is_some() {
            return;
        }
        if let Some(action) = keymap::mouse_lookup(&ev, self.screen, &self.hit) {
            self.apply(action);
        }
    }

    /// Applies an action.
    pub fn apply(&mut self, action: Action) {
        match (&self.modal, action) {
            (_, Action::EmergencyStop) => {
                if self.live.emergency_stop() {
                    self.message = Some("EMERGENCY STOP: arm stopped, pen lifted".into());
                    self.log_line("emergency stop by the operator");
                } else if self.modal.is_none() && !self.live.is_armed() {
                    self.message = Some("nothing is moving (emergency stop: not armed)".into());
                }
                if matches!(self.modal, Some(Modal::Confirm(Confirm::Arm))) {
                    self.modal = None;
                }
                return;
            }
            (Some(Modal::Help), Action::ToggleHelp | Action::Cancel | Action::Confirm) => {
                self.modal = None;
                return;
            }
            (Some(Modal::Help), Action::Quit) => {
                self.modal = None;
            }
            (Some(Modal::Help), _) => return,
            (Some(Modal::Confirm(c)), Action::Confirm) => {
                let c = *c;
                self.modal = None;
                match c {
                    Confirm::Arm => self.arm(),
                    Confirm::QuitWhileArmed => {
                        self.live.shutdown();
                        self.log_line("quit: session stopped safely");
                        self.should_quit = true;
                    }
                }
                return;
            }
            (Some(Modal::Confirm(_)), Action::Cancel | Action::Quit) => {
                self.modal = None;
                return;
            }
            (Some(Modal::Confirm(_)), _) => return,
            (Some(Modal::Prompt(p)), Action::Confirm) => {
                let p = p.clone();
                self.modal = None;
                self.prompt_done(p);
                return;
            }
            (Some(Modal::Prompt(_)), Action::Cancel) => {
                self.modal = None;
                return;
            }
            (Some(Modal::Prompt(_)), _) => return,
            (None, _) => {}
        }
        match action {
            Action::Quit => {
                if self.live.is_armed() {
                    self.modal = Some(Modal::Confirm(Confirm::QuitWhileArmed));
                } else {
                    self.live.shutdown();
                    self.should_quit = true;
                }
            }
            Action::ToggleHelp => self.modal = Some(Modal::Help),
            Action::Show(s) => self.show(s),
            Action::NextScreen => self.show(Screen::ALL[(self.screen.index() + 1) % 4]),
            Action::PrevScreen => self.show(Screen::ALL[(self.screen.index() + 3) % 4]),
            // On the gains screen Tab moves to the next stroke; elsewhere to the next pane.
            Action::NextPane if self.screen != Screen::Gains => self.pane = (self.pane + 1) % 2,
            Action::OpenImage => {
                self.modal = Some(Modal::Prompt(Prompt {
                    kind: PromptKind::ImagePath,
                    text: String::new(),
                    completions: Vec::new(),
                }))
            }
            Action::OpenTeach => {
                let recent = self.profile.session.record_dir.join("teach.yaml").display().to_string();
                let mut p = Prompt { kind: PromptKind::TeachFile, text: recent, completions: Vec::new() };
                p.completions = complete(&p);
                self.modal = Some(Modal::Prompt(p))
            }
            Action::TypeChar => {
                self.modal = Some(Modal::Prompt(Prompt {
                    kind: PromptKind::Character,
                    text: String::new(),
                    completions: Vec::new(),
                }))
            }
            Action::Arm => {
                if self.live.is_armed() {
                    self.message = Some("already armed".into());
                } else if self.teach.stroke_count() == 0 {
                    self.message = Some("nothing to write: load a glyph first".into());
                } else {
                    self.live.set_planned(self.teach.stroke_count());
                    self.modal = Some(Modal::Confirm(Confirm::Arm));
                }
            }
            Action::Pause => self.message = Some(self.live.pause()),
            Action::Resume => self.message = Some(self.live.resume()),
            Action::Abort => {
                self.message = Some(self.live.abort());
                self.log_line("abort by the operator");
            }
            other => {
                let profile = self.profile.clone();
                self.teach.apply(self.screen, self.pane, other, &profile);
                if let Some(m) = self.teach.take_message() {
                    self.message = Some(m);
                }
            }
        }
    }

    fn show(&mut self, s: Screen) {
        self.screen = s;
        self.pane = 0;
        if s == Screen::Gains {
            let profile = self.profile.clone();
            self.teach.ensure_fitted(&profile);
        }
    }

    fn arm(&mut self) {
        let profile = self.profile.clone();
        match self.teach.skill(&profile) {
            Ok(skill) => match self.live.arm(&profile, skill) {
                Ok(()) => {
                    self.message = Some("ARMED: session running".into());
                    self.log_line(format!("armed: {:?} at {}", profile.robot.kind, profile.robot.host));
                    self.screen = Screen::Live;
                }
                Err(e) => {
                    self.message = Some(format!("cannot arm: {e}"));
                    self.log_line(format!("arming failed: {e}"));
                }
            },
            Err(e) => self.message = Some(format!("cannot arm: {e}")),
        }
    }

    fn prompt_done(&mut self, p: Prompt) {
        let profile = self.profile.clone();
        match p.kind {
            PromptKind::ImagePath => self.teach.load_image(PathBuf::from(p.text.trim()), &profile),
            PromptKind::Character => self.teach.load_char(p.text.trim(), &profile),
            PromptKind::TeachFile => {
                if let Err(e) = self.teach.load_teach(std::path::Path::new(p.text.trim()), &profile) {
                    self.teach.set_message(e);
                }
            }
        }
        self.message = self.teach.take_message();
    }

    /// Pulls new telemetry from a running session (called on every UI tick).
    pub fn tick(&mut self) {
        let was_armed = self.live.is_armed();
        for line in self.live.poll() {
            self.log_line(line);
        }
        if was_armed && !self.live.is_armed() {
            self.message = Some(format!("session ended: {}", self.live.snapshot.state));
        }
    }
}

/// Path completions of a prompt's text (entries of its folder that start with its last part).
fn complete(p: &Prompt) -> Vec<String> {
    if p.kind == PromptKind::Character {
        return Vec::new();
    }
    let text = &p.text;
    let (dir, stem) = match text.rfind('/') {
        Some(i) => (&text[..=i], &text[i + 1..]),
        None => ("", text.as_str()),
    };
    let read = std::fs::read_dir(if dir.is_empty() { "." } else { dir });
    let mut out: Vec<String> = read
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            if !name.starts_with(stem) || name.starts_with('.') && !stem.starts_with('.') {
                return None;
            }
            let slash = if e.file_type().is_ok_and(|t| t.is_dir()) { "/" } else { "" };
            Some(format!("{dir}{name}{slash}"))
        })
        .collect();
    out.sort();
    out.truncate(20);
    out
}
