//! The binary's command line: help, profile check, exit codes and error format.

use std::process::Command;

fn scribe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_scribe"))
}

fn manifest_dir() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn help_lists_subcommands() {
    let out = scribe().arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for cmd in ["console", "profile"] {
        assert!(text.contains(cmd), "--help lacks {cmd}:\n{text}");
    }
}

#[test]
fn profile_check_accepts_both_shipped_profiles_from_any_folder() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["sim.yaml", "elite-ec66.yaml"] {
        let path = manifest_dir().join("profiles").join(name);
        let out = scribe().current_dir(dir.path()).args(["profile", "check"]).arg(&path).output().unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("alpha_y: 25"), "{text}");
    }
    // Without a file: the embedded default.
    let out = scribe().current_dir(dir.path()).args(["profile", "check"]).output().unwrap();
    assert!(out.status.success());
}

#[test]
fn bad_profile_exits_2_with_location() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.yaml");
    std::fs::write(&path, "dmp:\n  alpha_y: -3\n").unwrap();
    let out = scribe().args(["profile", "check"]).arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.contains("x.yaml:2:3: dmp.alpha_y: must be > 0, got -3"), "{err}");
}

#[test]
fn missing_profile_exits_2() {
    let out = scribe().args(["--profile", "/nonexistent/p.yaml", "console"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.starts_with("error: cannot read profile"), "{err}");
}

#[test]
fn console_without_terminal_points_to_headless_write() {
    let dir = tempfile::tempdir().unwrap();
    let out = scribe().current_dir(dir.path()).arg("console").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("scribe write"), "{err}");
}

#[test]
fn bench_live_rejects_an_impossible_camera_override_before_running() {
    for args in [["--camera-latency-ms", "-5"], ["--camera-fps", "0"], ["--camera-latency-ms", "nan"]] {
        let out = scribe().args(["bench", "live"]).args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(args[0]), "{args:?}: {err}");
    }
    // Several seeds only on the simulated clock (in real time each takes minutes).
    for args in [&["--seeds", "3"][..], &["--seeds", "0", "--sim-clock"][..]] {
        let out = scribe().args(["bench", "live"]).args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stderr).contains("--seeds"), "{args:?}");
    }
    // Repeated runs only in real time (the simulated clock repeats itself exactly).
    for args in [&["--repeat", "0"][..], &["--repeat", "2", "--sim-clock"][..]] {
        let out = scribe().args(["bench", "live"]).args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stderr).contains("--repeat"), "{args:?}");
    }
}

#[test]
fn bench_live_on_the_simulated_clock_reports_every_row_over_the_seeds() {
    let out = scribe().args(["bench", "live", "--sim-clock", "--seeds", "2", "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for row in rows {
        let seeds = row["seeds"].as_array().unwrap();
        assert_eq!(seeds.iter().map(|s| s["seed"].as_u64().unwrap()).collect::<Vec<_>>(), [1, 2]);
        for s in seeds {
            assert_eq!(s["report"]["completed"], true, "{row}");
            assert!(s["report"]["rms_mm"].as_f64().unwrap() > 0.0);
        }
    }
}

#[test]
fn bench_strokes_scores_the_fixtures_and_honours_exclude_and_font() {
    let data = manifest_dir().join("tests/fixtures/hanzi");
    let run = |extra: &[&str]| {
        let out =
            scribe().args(["bench", "strokes", "--json", "--data"]).arg(&data).args(extra).output().unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).to_string(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let (code, stdout, stderr) = run(&[]);
    assert_eq!(code, Some(0), "{stderr}");
    let all: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let n = all["chars"].as_u64().unwrap();
    let files = std::fs::read_dir(data.join("chars"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".json"))
        .count();
    assert_eq!(n as usize, files);
    assert!(all["all"]["recall"].as_f64().unwrap() > 0.8, "{all}");
    // --exclude drops the listed characters (whitespace ignored).
    let dir = tempfile::tempdir().unwrap();
    let skip = dir.path().join("skip.txt");
    std::fs::write(&skip, "中 十\n").unwrap();
    let (code, stdout, stderr) = run(&["--exclude", skip.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{stderr}");
    let some: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(some["chars"].as_u64(), Some(n - 2));
    // A file that is not a font, or a missing exclude list: input errors (exit 2), named.
    let bad = dir.path().join("bad.ttf");
    std::fs::write(&bad, b"garbage").unwrap();
    let (code, _, stderr) = run(&["--font", bad.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("bad.ttf"), "{stderr}");
    let (code, _, stderr) = run(&["--exclude", "/nonexistent/list.txt"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("--exclude"), "{stderr}");
    // --dump creates its folder and writes one PNG per character, named by its code point.
    let dump = dir.path().join("new/dump");
    let (code, _, stderr) = run(&["--chars", "十", "--dump", dump.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(image::open(dump.join("5341.png")).is_ok(), "{stderr}");
    // --jitter-deg turns each glyph by its own seeded angle: the same seed gives the same output,
    // another seed other output; out of range is an input error.
    let digest = |extra: &[&str]| {
        let (code, stdout, stderr) = run(extra);
        assert_eq!(code, Some(0), "{stderr}");
        let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        assert_eq!(v["chars"].as_u64(), Some(n));
        assert_eq!(v["jitter_deg"].as_f64(), Some(2.0));
        v["output_digest"].as_str().unwrap().to_string()
    };
    let jittered = digest(&["--jitter-deg", "2"]);
    assert_eq!(jittered, digest(&["--jitter-deg", "2"]));
    assert_ne!(jittered, all["output_digest"].as_str().unwrap());
    assert_ne!(jittered, digest(&["--jitter-deg", "2", "--jitter-seed", "7"]));
    for bad in ["90", "-1"] {
        let (code, _, stderr) = run(&["--jitter-deg", bad]);
        assert_eq!(code, Some(2), "{stderr}");
        assert!(stderr.contains("--jitter-deg must be in [0, 45]"), "{stderr}");
    }
}

#[test]
fn write_font_is_only_for_a_character() {
    for args in [&["write", "--font", "k.ttf"][..], &["write", "--font", "k.ttf", "--image", "g.png"][..]] {
        let out = scribe().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--font") || err.contains("--char"), "{args:?}: {err}");
    }
}
