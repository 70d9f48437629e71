use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::action::{Action, Screen};
use super::keymap::{BINDINGS, Scope, help_lines, lookup};

fn key(c: char) -> KeyEvent {
    KeyEvent::new(KeyCode::Char(c), if c.is_uppercase() { KeyModifiers::SHIFT } else { KeyModifiers::NONE })
}

#[test]
fn space_and_ctrl_c_stop_on_every_screen() {
    for s in Screen::ALL {
        assert_eq!(lookup(&key(' '), s), Some(Action::EmergencyStop));
        assert_eq!(
            lookup(&KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL), s),
            Some(Action::EmergencyStop)
        );
    }
}

#[test]
fn screen_bindings_win_over_global_ones() {
    assert_eq!(lookup(&key('r'), Screen::Strokes), Some(Action::Reverse));
    assert_eq!(lookup(&key('r'), Screen::Live), Some(Action::Resume));
    assert_eq!(lookup(&key('c'), Screen::Glyph), Some(Action::TypeChar));
    assert_eq!(lookup(&key('c'), Screen::Live), None);
}

#[test]
fn arrows_and_hjkl_are_the_same() {
    for s in Screen::ALL {
        assert_eq!(lookup(&key('j'), s), lookup(&KeyEvent::from(KeyCode::Down), s));
        assert_eq!(lookup(&key('k'), s), lookup(&KeyEvent::from(KeyCode::Up), s));
        assert_eq!(lookup(&key('h'), s), lookup(&KeyEvent::from(KeyCode::Left), s));
        assert_eq!(lookup(&key('l'), s), lookup(&KeyEvent::from(KeyCode::Right), s));
    }
}

#[test]
fn shifted_letters_are_distinct_bindings() {
    assert_eq!(lookup(&key('K'), Screen::Strokes), Some(Action::MoveEarlier));
    assert_eq!(lookup(&key('k'), Screen::Strokes), Some(Action::Up));
}

#[test]
fn no_key_is_bound_twice_in_one_scope() {
    for (i, a) in BINDINGS.iter().enumerate() {
        for b in &BINDINGS[i + 1..] {
            let overlap = a.scope == b.scope || a.scope == Scope::Global && b.scope != Scope::Global;
            if a.scope == b.scope {
                for ka in a.keys {
                    assert!(
                        !b.keys.contains(ka) || !overlap,
                        "{:?} bound to {:?} and {:?}",
                        ka,
                        a.action,
                        b.action
                    );
                }
            }
        }
    }
}

#[test]
fn help_is_generated_from_the_table() {
    for s in Screen::ALL {
        let lines = help_lines(s);
        let expected =
            BINDINGS.iter().filter(|b| b.scope == Scope::Global || b.scope == Scope::On(s)).count();
        assert_eq!(lines.len(), expected);
        assert!(lines.iter().any(|(k, h)| k.contains("Space") && h.contains("emergency stop")));
    }
}
