//! End to end: the real binary in a pseudo-terminal opens the console, shows the help overlay,
//! answers the mouse and quits cleanly, restoring the terminal (mouse released, main screen).
//! The start-up graphics query is exercised three ways: unanswered (it must time out, not
//! hang), answered as a sixel terminal (the glyph becomes a sixel picture), and skipped.

use std::io::{Read, Write};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use portable_pty::{Child, CommandBuilder, MasterPty, PtySize, native_pty_system};

/// Mouse capture on and off (crossterm's EnableMouseCapture starts with normal tracking).
const MOUSE_ON: &str = "\x1b[?1000h";
const MOUSE_OFF: &str = "\x1b[?1000l";
/// The start of the graphics-protocol query (a kitty graphics query) and its last part (DSR).
const QUERY: &str = "\x1b_Gi=31";
const QUERY_END: &str = "\x1b[5n";

/// A console running in a pty, with everything it printed so far.
struct Console {
    child: Box<dyn Child + Send + Sync>,
    writer: Box<dyn Write + Send>,
    rx: mpsc::Receiver<Vec<u8>>,
    seen: Vec<u8>,
    _master: Box<dyn MasterPty + Send>,
    _cwd: tempfile::TempDir,
}

impl Console {
    fn start(args: &[&str]) -> Self {
        let pty = native_pty_system();
        let pair =
            pty.openpty(PtySize { rows: 40, cols: 120, pixel_width: 0, pixel_height: 0 }).expect("openpty");
        let dir = tempfile::tempdir().unwrap();
        let mut cmd = CommandBuilder::new(env!("CARGO_BIN_EXE_scribe"));
        cmd.args(args);
        cmd.cwd(dir.path());
        cmd.env("TERM", "xterm-256color");
        for v in
            ["NO_COLOR", "TMUX", "TERM_PROGRAM", "WEZTERM_EXECUTABLE", "KONSOLE_VERSION", "KITTY_WINDOW_ID"]
        {
            cmd.env_remove(v);
        }
        for v in ["SCRIBE_NO_IMAGES", "SCRIBE_NO_MOUSE"] {
            cmd.env_remove(v);
        }
        let child = pair.slave.spawn_command(cmd).expect("spawn scribe");
        drop(pair.slave);
        let mut reader = pair.master.try_clone_reader().unwrap();
        let writer = pair.master.take_writer().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = reader.read(&mut buf) {
                if n == 0 || tx.send(buf[..n].to_vec()).is_err() {
                    break;
                }
            }
        });
        Self { child, writer, rx, seen: Vec::new(), _master: pair.master, _cwd: dir }
    }

    /// Reads until `needle` appears in the output (escape sequences included) or time runs out.
    fn wait_for(&mut self, needle: &str, timeout: Duration) -> bool {
        self.wait_for_after(0, needle, timeout)
    }

    /// Like `wait_for`, looking only at the output after its first `mark` bytes.
    fn wait_for_after(&mut self, mark: usize, needle: &str, timeout: Duration) -> bool {
        let end = Instant::now() + timeout;
        loop {
            if String::from_utf8_lossy(&self.seen[mark.min(self.seen.len())..]).contains(needle) {
                return true;
            }
            let left = end.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            if let Ok(chunk) = self.rx.recv_timeout(left.min(Duration::from_millis(100))) {
                self.seen.extend(chunk);
            }
        }
    }

    fn text(&self) -> String {
        String::from_utf8_lossy(&self.seen).into_owned()
    }

    fn send(&mut self, bytes: &[u8]) {
        self.writer.write_all(bytes).unwrap();
        self.writer.flush().unwrap();
    }

    /// Opens help, closes it, quits with `q`; checks the exit and the restored terminal.
    fn help_then_quit(mut self) -> String {
        self.send(b"?");
        assert!(self.wait_for("emergency", Duration::from_secs(10)), "help did not open");
        self.send(b"\x1b"); // close help
        std::thread::sleep(Duration::from_millis(300));
        self.send(b"q");
        let end = Instant::now() + Duration::from_secs(10);
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            assert!(Instant::now() < end, "console did not quit on q");
            std::thread::sleep(Duration::from_millis(50));
        };
        assert!(status.success(), "exit status {status:?}");
        while let Ok(chunk) = self.rx.recv_timeout(Duration::from_millis(200)) {
            self.seen.extend(chunk);
        }
        let text = self.text();
        // Leaving the alternate screen restores the terminal.
        assert!(text.contains("\x1b[?1049l"), "alternate screen not left");
        text
    }
}

#[test]
fn console_starts_shows_help_and_quits() {
    let started = Instant::now();
    let mut c = Console::start(&[]);
    assert!(c.wait_for("DISARMED", Duration::from_secs(30)), "console did not start:\n{}", c.text());
    assert!(c.text().contains(QUERY), "the graphics protocol is queried at start-up");
    assert!(started.elapsed() < Duration::from_secs(30));
    // Nobody answered the query: it timed out and the glyph is drawn with half blocks.
    assert!(c.wait_for("halfblocks", Duration::from_secs(10)), "no half-block picture");
    assert!(c.text().contains(MOUSE_ON), "mouse captured");
    // A click (SGR mouse report, 1-based) on the "2 Strokes" tab, cells 10..21 of row 0.
    // The glyph screen says "N decisions" too: look only at what is drawn after the click.
    let mark = c.seen.len();
    c.send(b"\x1b[<0;15;1M\x1b[<0;15;1m");
    let clicked = c.wait_for_after(mark, "decisions", Duration::from_secs(10));
    assert!(
        clicked,
        "the click did not switch to the strokes screen:\n{:?}",
        &c.text()[c.text().len().saturating_sub(3000)..]
    );
    let text = c.help_then_quit();
    let (on, off) = (text.rfind(MOUSE_ON).unwrap(), text.rfind(MOUSE_OFF));
    assert!(off.is_some_and(|off| off > on), "mouse released on exit");
}

#[test]
fn a_sixel_terminal_gets_a_sixel_picture() {
    let mut c = Console::start(&[]);
    assert!(c.wait_for(QUERY_END, Duration::from_secs(30)), "no graphics query:\n{}", c.text());
    // Answer as a VT340-like terminal: sixel in the device attributes, 10×20 px cells, status OK.
    c.send(b"\x1b[?62;4c\x1b[6;20;10t\x1b[0n");
    assert!(c.wait_for("DISARMED", Duration::from_secs(30)), "console did not start:\n{}", c.text());
    assert!(c.wait_for("(original, sixel)", Duration::from_secs(10)), "not a sixel picture:\n{}", c.text());
    assert!(c.wait_for("\x1bP", Duration::from_secs(10)), "no sixel data (DCS) written");
    c.help_then_quit();
}

#[test]
fn no_images_and_no_mouse_skip_the_query_and_the_capture() {
    let mut c = Console::start(&["console", "--no-images", "--no-mouse"]);
    assert!(c.wait_for("DISARMED", Duration::from_secs(30)), "console did not start:\n{}", c.text());
    let text = c.help_then_quit();
    assert!(!text.contains(QUERY), "no graphics query with --no-images");
    assert!(!text.contains(MOUSE_ON), "no mouse capture with --no-mouse");
    assert!(!text.contains("halfblocks") && !text.contains("click tab"), "braille, no mouse help");
}

#[test]
fn a_late_reply_to_the_query_is_not_taken_for_keys() {
    let mut c = Console::start(&[]);
    assert!(c.wait_for("DISARMED", Duration::from_secs(30)), "console did not start:\n{}", c.text());
    // The reply arrives after the query gave up: it must not type `c`, `4`, `t` as keys.
    let mark = c.seen.len();
    c.send(b"\x1b[?62;4c\x1b[6;20;10t\x1b[0n");
    std::thread::sleep(Duration::from_millis(500));
    assert!(!c.wait_for_after(mark, "render", Duration::from_millis(500)), "a prompt opened");
    assert!(!c.wait_for_after(mark, "session", Duration::from_millis(100)), "the live screen opened");
    c.help_then_quit();
}
