//! Console tests without a terminal: key handling, state transitions, rendering to a
//! `TestBackend` (snapshots and style checks).

use std::sync::{Arc, Mutex};

use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::style::Color;

use super::action::{Action, Screen};
use super::app::{App, Confirm, Modal};
use super::live_view::{LiveLink, LiveSnapshot, LiveView};
use super::theme::Theme;
use crate::cli::Context;
use crate::dmp::skill::Skill;
use crate::profile::Profile;

/// Calls the fake session received, shared with the test.
#[derive(Default)]
pub(super) struct Calls {
    log: Vec<&'static str>,
}

struct FakeLink {
    calls: Arc<Mutex<Calls>>,
    snap: LiveSnapshot,
}

impl LiveLink for FakeLink {
    fn pause(&mut self) -> Result<(), String> {
        self.calls.lock().unwrap().log.push("pause");
        Ok(())
    }
    fn resume(&mut self) -> Result<(), String> {
        self.calls.lock().unwrap().log.push("resume");
        Ok(())
    }
    fn abort(&mut self) -> Result<(), String> {
        self.calls.lock().unwrap().log.push("abort");
        self.snap.armed = false;
        Ok(())
    }
    fn emergency_stop(&mut self) {
        self.calls.lock().unwrap().log.push("estop");
        self.snap.armed = false;
    }
    fn poll(&mut self) -> (Vec<String>, LiveSnapshot) {
        (Vec::new(), self.snap.clone())
    }
    fn shutdown(&mut self) {
        self.calls.lock().unwrap().log.push("shutdown");
    }
}

fn fake_start(calls: Arc<Mutex<Calls>>, skill: Skill) -> Result<Box<dyn LiveLink>, String> {
    calls.lock().unwrap().log.push("start");
    let snap = LiveSnapshot {
        state: "Writing".into(),
        armed: true,
        stroke: (0, skill.strokes.len()),
        ..LiveSnapshot::default()
    };
    Ok(Box::new(FakeLink { calls, snap }))
}

fn ctx() -> Context {
    let mut profile = Profile::sim();
    profile.session.record_dir = std::env::temp_dir().join(format!("scribe-tui-test-{}", std::process::id()));
    Context { profile, profile_name: "profiles/sim.yaml (embedded)".into() }
}

pub(super) fn app() -> (App, Arc<Mutex<Calls>>) {
    let calls = Arc::new(Mutex::new(Calls::default()));
    let mut app = App::new(&ctx(), Theme { color: true });
    let c = calls.clone();
    app.live =
        LiveView::with_starter(Box::new(move |_p: &Profile, skill: Skill| fake_start(c.clone(), skill)));
    (app, calls)
}

pub(super) fn key(c: char) -> KeyEvent {
    KeyEvent::new(KeyCode::Char(c), if c.is_uppercase() { KeyModifiers::SHIFT } else { KeyModifiers::NONE })
}

pub(super) fn render(app: &mut App, w: u16, h: u16) -> Terminal<TestBackend> {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| super::draw(f, app)).unwrap();
    t
}

pub(super) fn screen_text(t: &Terminal<TestBackend>) -> String {
    let buf = t.backend().buffer();
    let mut out = String::new();
    for y in 0..buf.area.height {
        for x in 0..buf.area.width {
            out.push_str(buf[(x, y)].symbol());
        }
        out.push('\n');
    }
    out
}

#[test]
fn starts_on_the_glyph_screen_with_the_demo_extracted() {
    let (app, _) = app();
    assert_eq!(app.screen, Screen::Glyph);
    assert!(app.teach.stroke_count() > 0, "the demo glyph gives strokes");
}

#[test]
fn digits_and_tab_switch_screens() {
    let (mut app, _) = app();
    app.handle_key(key('3'));
    assert_eq!(app.screen, Screen::Gains);
    app.handle_key(key('2'));
    assert_eq!(app.screen, Screen::Strokes);
    app.handle_key(KeyEvent::from(KeyCode::BackTab));
    assert_eq!(app.screen, Screen::Glyph);
}

#[test]
fn q_quits_when_disarmed() {
    let (mut app, calls) = app();
    app.handle_key(key('q'));
    assert!(app.should_quit);
    assert!(!calls.lock().unwrap().log.contains(&"estop"));
}

#[test]
fn help_opens_and_closes_and_swallows_other_keys() {
    let (mut app, _) = app();
    app.handle_key(key('?'));
    assert_eq!(app.modal, Some(Modal::Help));
    app.handle_key(key('3'));
    assert_eq!(app.screen, Screen::Glyph, "keys do not leak through the help overlay");
    app.handle_key(KeyEvent::from(KeyCode::Esc));
    assert_eq!(app.modal, None);
}

#[test]
fn arming_asks_first_and_cancel_does_not_start() {
    let (mut app, calls) = app();
    app.handle_key(key('4'));
    app.handle_key(key('a'));
    assert_eq!(app.modal, Some(Modal::Confirm(Confirm::Arm)));
    app.handle_key(KeyEvent::from(KeyCode::Esc));
    assert_eq!(app.modal, None);
    assert!(calls.lock().unwrap().log.is_empty(), "nothing starts without the confirmation");
    assert!(!app.live.is_armed());
}

#[test]
fn arm_confirm_starts_and_space_stops_without_confirmation() {
    let (mut app, calls) = app();
    app.handle_key(key('4'));
    app.handle_key(key('a'));
    app.handle_key(KeyEvent::from(KeyCode::Enter));
    assert!(app.live.is_armed());
    assert_eq!(calls.lock().unwrap().log, vec!["start"]);
    app.handle_key(key('?'));
    app.handle_key(key(' '));
    assert_eq!(calls.lock().unwrap().log, vec!["start", "estop"], "Space stops even with help open");
    assert!(!app.live.is_armed());
}

#[test]
fn ctrl_c_is_an_emergency_stop() {
    let (mut app, calls) = app();
    app.apply(Action::Show(Screen::Live));
    app.apply(Action::Arm);
    app.apply(Action::Confirm);
    app.handle_key(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL));
    assert_eq!(calls.lock().unwrap().log.last(), Some(&"estop"));
}

#[test]
fn quit_while_armed_asks_then_stops_safely() {
    let (mut app, calls) = app();
    app.apply(Action::Show(Screen::Live));
    app.apply(Action::Arm);
    app.apply(Action::Confirm);
    app.handle_key(key('q'));
    assert_eq!(app.modal, Some(Modal::Confirm(Confirm::QuitWhileArmed)));
    assert!(!app.should_quit);
    app.handle_key(KeyEvent::from(KeyCode::Enter));
    assert!(app.should_quit);
    assert_eq!(calls.lock().unwrap().log.last(), Some(&"shutdown"));
}

#[test]
fn pause_resume_abort_reach_the_session() {
    let (mut app, calls) = app();
    app.apply(Action::Show(Screen::Live));
    app.apply(Action::Arm);
    app.apply(Action::Confirm);
    app.handle_key(key('p'));
    app.handle_key(key('r'));
    app.handle_key(key('x'));
    assert_eq!(calls.lock().unwrap().log, vec!["start", "pause", "resume", "abort"]);
}

#[test]
fn reverse_then_undo_restores_the_stroke() {
    let (mut app, _) = app();
    app.apply(Action::Show(Screen::Strokes));
    app.apply(Action::LastDecision);
    app.apply(Action::Down); // stroke 2
    let before = app.teach.strokes()[1].points_px.clone();
    app.handle_key(key('r'));
    let after = app.teach.strokes()[1].points_px.clone();
    assert_eq!(after.first(), before.last());
    app.handle_key(key('u'));
    assert_eq!(app.teach.strokes()[1].points_px, before);
    app.handle_key(KeyEvent::new(KeyCode::Char('r'), KeyModifiers::CONTROL));
    assert_eq!(app.teach.strokes()[1].points_px, after, "redo re-applies the reversal");
}

#[test]
fn changing_a_gain_refits_the_stroke() {
    let (mut app, _) = app();
    app.apply(Action::Show(Screen::Gains));
    let before = app.teach.gains_model();
    assert!(!before.repro.is_empty(), "entering the gains screen fits the strokes");
    app.apply(Action::Down);
    app.apply(Action::Down);
    app.apply(Action::Down); // basis_count
    app.apply(Action::Left);
    let after = app.teach.gains_model();
    assert_ne!(before.params[3], after.params[3]);
    assert_ne!(before.metrics, after.metrics, "metrics follow the new fit");
    app.handle_key(KeyEvent::from(KeyCode::Tab));
    assert_eq!(app.teach.gains_model().stroke.0, 1, "Tab moves to the next stroke");
}

#[test]
fn every_screen_renders_at_120x40_and_small_terminals_get_a_message() {
    let (mut app, _) = app();
    for s in Screen::ALL {
        app.apply(Action::Show(s));
        let text = screen_text(&render(&mut app, 120, 40));
        assert!(text.contains("DISARMED"), "{s:?}:\n{text}");
        assert!(text.contains(s.title()), "{s:?}");
    }
    let text = screen_text(&render(&mut app, 60, 20));
    assert!(text.contains("terminal too small"), "{text}");
}

#[test]
fn armed_badge_uses_the_alarm_colour() {
    let (mut app, _) = app();
    app.apply(Action::Show(Screen::Live));
    app.apply(Action::Arm);
    app.apply(Action::Confirm);
    app.tick();
    let t = render(&mut app, 120, 40);
    let buf = t.backend().buffer();
    let text = screen_text(&t);
    let row = text.lines().position(|l| l.contains(" ARMED ")).expect("ARMED shown");
    let col = text.lines().nth(row).unwrap().chars().position(|c| c == 'A').unwrap() as u16;
    assert_eq!(buf[(col, row as u16)].bg, Color::Red);
}

#[test]
fn no_color_uses_reverse_video_instead() {
    let t = Theme { color: false };
    assert_eq!(t.alarm().bg, None);
    assert!(t.alarm().add_modifier.contains(ratatui::style::Modifier::REVERSED));
    assert!(t.selected().add_modifier.contains(ratatui::style::Modifier::REVERSED));
}

/// Snapshot settings: extraction timings vary from run to run.
fn snapshot_settings() -> insta::Settings {
    let mut s = insta::Settings::clone_current();
    s.add_filter(r"in +\d+\.\d ms", "in [time] ms");
    s.set_prepend_module_to_snapshot(false);
    s
}

#[test]
fn snapshots_of_every_screen_at_two_sizes() {
    let (mut app, _) = app();
    let settings = snapshot_settings();
    settings.bind(|| {
        for s in Screen::ALL {
            app.apply(Action::Show(s));
            if s == Screen::Strokes {
                app.apply(Action::Right);
            }
            for (w, h) in [(120, 40), (80, 24)] {
                let name = format!("{}_{w}x{h}", format!("{s:?}").to_lowercase());
                insta::assert_snapshot!(name, screen_text(&render(&mut app, w, h)));
            }
        }
        app.apply(Action::ToggleHelp);
        insta::assert_snapshot!("help_overlay", screen_text(&render(&mut app, 120, 40)));
        app.apply(Action::Cancel);
        app.apply(Action::Show(Screen::Live));
        app.apply(Action::Arm);
        insta::assert_snapshot!("arm_confirmation", screen_text(&render(&mut app, 120, 40)));
        insta::assert_snapshot!("too_small", screen_text(&render(&mut app, 60, 20)));
    });
}

#[test]
fn headless_flow_from_glyph_to_written_report() {
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    let _enter = rt.enter();
    let mut ctx = ctx();
    ctx.profile.session.record_dir = tempfile::tempdir().unwrap().keep();
    let mut app = App::new(&ctx, Theme { color: true });
    app.live = LiveView::with_starter(Box::new(super::session_link::start_simulated));

    // Load 中 by typing it.
    app.handle_key(key('c'));
    app.handle_key(KeyEvent::from(KeyCode::Char('中')));
    app.handle_key(KeyEvent::from(KeyCode::Enter));
    assert!(app.teach.stroke_count() > 0, "{:?}", app.message);
    let strokes = app.teach.stroke_count();

    // Step through every decision to the final strokes.
    app.handle_key(key('2'));
    let rows = app.teach.strokes_model().rows.len();
    for _ in 0..rows {
        app.handle_key(KeyEvent::from(KeyCode::Right));
    }
    assert_eq!(app.teach.strokes_model().cursor, rows - 1);

    // Reverse stroke 2, then undo.
    app.handle_key(KeyEvent::from(KeyCode::End));
    app.handle_key(KeyEvent::from(KeyCode::Down));
    let before = app.teach.strokes()[1].points_px.clone();
    app.handle_key(key('r'));
    assert_ne!(app.teach.strokes()[1].points_px, before);
    app.handle_key(key('u'));
    assert_eq!(app.teach.strokes()[1].points_px, before);

    // Fit every stroke.
    app.handle_key(key('3'));
    app.handle_key(key('f'));
    assert!(
        app.message.as_deref().unwrap_or("").starts_with(&format!("fitted {strokes} strokes")),
        "{:?}",
        app.message
    );

    // Arm in simulation and write to the end.
    app.handle_key(key('4'));
    app.handle_key(key('a'));
    app.handle_key(KeyEvent::from(KeyCode::Enter));
    assert!(app.live.is_armed(), "{:?}", app.message);
    let end = std::time::Instant::now() + std::time::Duration::from_secs(300);
    while !app.live.snapshot.finished {
        assert!(std::time::Instant::now() < end, "the session did not finish");
        std::thread::sleep(std::time::Duration::from_millis(20));
        app.tick();
    }
    let snap = &app.live.snapshot;
    assert!(!snap.report.is_empty(), "report shown");
    assert_eq!(snap.trace_mm.iter().filter(|t| !t.is_empty()).count(), strokes, "every stroke inked");
    let text = screen_text(&render(&mut app, 120, 40));
    assert!(text.contains("report: rms"), "{text}");
    assert!(!app.live.is_armed());
}

#[test]
fn teach_file_round_trip_keeps_corrections_and_gains() {
    let (mut app, _) = app();
    app.apply(Action::Show(Screen::Strokes));
    app.apply(Action::LastDecision);
    app.apply(Action::Reverse);
    app.apply(Action::Show(Screen::Gains));
    app.apply(Action::Right); // alpha_y up on stroke 1
    let strokes = app.teach.strokes().to_vec();
    let gains = app.teach.gains_model().params.clone();
    app.apply(Action::SaveTeach);
    assert!(app.message.as_deref().unwrap_or("").starts_with("teach file saved"), "{:?}", app.message);

    let (mut other, _) = app_with(&app.profile);
    other.apply(Action::Show(Screen::Glyph));
    other.apply(Action::OpenTeach);
    other.apply(Action::Confirm);
    assert_eq!(other.teach.strokes(), &strokes[..], "{:?}", other.message);
    other.apply(Action::Show(Screen::Gains));
    assert_eq!(other.teach.gains_model().params, gains);
}

fn app_with(profile: &Profile) -> (App, Arc<Mutex<Calls>>) {
    let calls = Arc::new(Mutex::new(Calls::default()));
    let ctx = Context { profile: profile.clone(), profile_name: "test".into() };
    let app = App::new(&ctx, Theme { color: true });
    (app, calls)
}

#[test]
fn a_character_outside_the_reference_data_comes_from_an_installed_font() {
    let (mut app, _) = app();
    let profile = Profile::sim();
    // 丁 is in neither the shared 801 nor the fixtures.
    app.teach.load_char("丁", &profile);
    if std::path::Path::new(crate::strokes::font::INSTALLED_CJK_FONTS[0]).exists() {
        assert_eq!(app.teach.stroke_count(), 2, "{:?}", app.teach.take_message());
    } else {
        assert!(std::env::var_os("CI").is_none(), "CI installs fonts-arphic-ukai");
    }
    // U+E000 (private use) is in no font: the glyph stays and the message says why.
    let before = app.teach.stroke_count();
    app.teach.load_char("\u{E000}", &profile);
    assert_eq!(app.teach.stroke_count(), before);
    let m = app.teach.take_message();
    assert!(m.as_deref().is_some_and(|m| m.contains("font")), "{m:?}");
}
