//! End to end: the real binary in a pseudo-terminal opens the console, shows the help overlay
//! and quits cleanly, restoring the terminal.

use std::io::{Read, Write};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use portable_pty::{CommandBuilder, PtySize, native_pty_system};

/// Reads the pty until `needle` appears in the output (escape sequences included) or time runs out.
fn wait_for(rx: &mpsc::Receiver<Vec<u8>>, seen: &mut Vec<u8>, needle: &str, timeout: Duration) -> bool {
    let end = Instant::now() + timeout;
    loop {
        if String::from_utf8_lossy(seen).contains(needle) {
            return true;
        }
        let left = end.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return false;
        }
        if let Ok(chunk) = rx.recv_timeout(left.min(Duration::from_millis(100))) {
            seen.extend(chunk);
        }
    }
}

#[test]
fn console_starts_shows_help_and_quits() {
    let pty = native_pty_system();
    let pair =
        pty.openpty(PtySize { rows: 40, cols: 120, pixel_width: 0, pixel_height: 0 }).expect("openpty");
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = CommandBuilder::new(env!("CARGO_BIN_EXE_scribe"));
    cmd.cwd(dir.path());
    cmd.env("TERM", "xterm-256color");
    cmd.env_remove("NO_COLOR");
    let mut child = pair.slave.spawn_command(cmd).expect("spawn scribe");
    drop(pair.slave);
    let mut reader = pair.master.try_clone_reader().unwrap();
    let mut writer = pair.master.take_writer().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        while let Ok(n) = reader.read(&mut buf) {
            if n == 0 || tx.send(buf[..n].to_vec()).is_err() {
                break;
            }
        }
    });
    let mut seen = Vec::new();
    assert!(
        wait_for(&rx, &mut seen, "DISARMED", Duration::from_secs(30)),
        "console did not start:\n{}",
        String::from_utf8_lossy(&seen)
    );
    writer.write_all(b"?").unwrap();
    writer.flush().unwrap();
    assert!(wait_for(&rx, &mut seen, "emergency stop", Duration::from_secs(10)), "help did not open");
    writer.write_all(b"\x1b").unwrap(); // close help
    writer.flush().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    writer.write_all(b"q").unwrap();
    writer.flush().unwrap();
    let end = Instant::now() + Duration::from_secs(10);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < end, "console did not quit on q");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "exit status {status:?}");
    // Leaving the alternate screen restores the terminal.
    while let Ok(chunk) = rx.recv_timeout(Duration::from_millis(200)) {
        seen.extend(chunk);
    }
    assert!(String::from_utf8_lossy(&seen).contains("\x1b[?1049l"), "alternate screen not left");
}
