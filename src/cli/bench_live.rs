//! `scribe bench live`: the live loop on 中 under the paper disturbance (rotations about the pen
//! tip up to `session.disturbance_max_rate_deg_s`, moves up to `disturbance_max_speed_mm_s`),
//! the simulated camera (profile: 30 Hz, 40 ms latency, 0.2 mm / 0.1° noise) and the Elite EC
//! client against the in-process emulator at 125 Hz, in real time. Rows side by side: board mode
//! with prediction, the same without disturbance, board without prediction, paper mode, and
//! (feature `opencv`) board with prediction with `camera.kind: rendered`: rendered images
//! through the real marker detector, on the session's camera thread.

use std::path::PathBuf;

use clap::Args as ClapArgs;

use super::Context;
use super::write::{run_session, skill_for_char};
use crate::command::{CommandError, CommandResult};
use crate::profile::{DisturbanceKind, Profile, RobotKind, SessionMode};
use crate::session::live::SessionOptions;
use crate::session::record::{Report, state_text};

/// Arguments of `scribe bench live`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Random seed of the disturbance and camera noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Use the in-process sim arm instead of the EC emulator.
    #[arg(long)]
    pub sim_arm: bool,
    /// Keep each row's log and report in this folder (`row<i>` subfolders; with `--sim-clock`,
    /// `row<i>/seed<n>` logs).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the rows as JSON.
    #[arg(long)]
    pub json: bool,
    /// Sensitivity: the camera's capture-to-estimate latency for every row, ms (default: the
    /// profile's `camera.latency_ms`).
    #[arg(long, value_name = "MS", allow_negative_numbers = true)]
    pub camera_latency_ms: Option<f64>,
    /// Sensitivity: the camera's frame rate for every row, Hz (default: the profile's
    /// `camera.fps`).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub camera_fps: Option<f64>,
    /// Run every row on the simulated clock (in-process sim arm with `session.sim_arm_lag_ms`,
    /// deterministic, as fast as the machine allows) instead of in real time against the arm.
    #[arg(long)]
    pub sim_clock: bool,
    /// Run this many seeds, from `--seed` on, and report each row over all of them (RMS over
    /// the seeds' RMS, mean and worst max). With more than one seed `--sim-clock` is required.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub seeds: u64,
    /// Real time only: run every row this many times with the same seed and report each row's
    /// median and range (frames and ticks fall differently against the wall clock each run, so
    /// real-time figures vary from run to run; the simulated clock does not).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub repeat: u32,
}

/// The name of the rendered-camera row (feature `opencv`).
const RENDERED_ROW: &str = "board+predict, rendered camera";

/// A row: its name and how it changes the profile.
type RowSpec = (&'static str, fn(&mut Profile));

struct Row {
    name: &'static str,
    report: Report,
}

/// Runs `scribe bench live`.
pub fn run(args: &Args, ctx: &Context) -> CommandResult {
    let mut base = ctx.profile.clone();
    base.robot.kind =
        if args.sim_arm || args.sim_clock { RobotKind::Sim } else { RobotKind::EliteEcEmulated };
    base.robot.control_rate_hz = 125.0;
    base.session.seed = args.seed;
    base.session.auto_resume = true;
    // The overrides pass the profile's own rules for these keys.
    let overrides = [
        ("--camera-latency-ms", "camera.latency_ms", args.camera_latency_ms),
        ("--camera-fps", "camera.fps", args.camera_fps),
    ];
    if let Some(ms) = args.camera_latency_ms {
        base.camera.latency_ms = ms;
    }
    if let Some(hz) = args.camera_fps {
        base.camera.fps = hz;
    }
    let violations = base.validate();
    for (option, key, value) in overrides {
        if let (Some(v), Some(bad)) = (value, violations.iter().find(|x| x.key == key)) {
            return Err(CommandError::input(format!("{option} {v}: {}", bad.message)));
        }
    }
    if args.seeds == 0 || (args.seeds > 1 && !args.sim_clock) {
        return Err(CommandError::input(format!(
            "--seeds {}: must be 1, or more than 1 with --sim-clock (a real-time run takes about 2 minutes a seed)",
            args.seeds
        )));
    }
    if args.repeat == 0 || (args.repeat > 1 && args.sim_clock) {
        return Err(CommandError::input(format!(
            "--repeat {}: must be 1, or more than 1 in real time (the simulated clock repeats itself exactly)",
            args.repeat
        )));
    }
    let skill = skill_for_char('中', None, None, &base)?;
    #[allow(unused_mut)]
    let mut rows: Vec<RowSpec> = vec![
        ("board+predict, paper disturbance", |p| {
            p.session.mode = SessionMode::Board;
            p.tracking.predict = true;
            p.session.disturbance = DisturbanceKind::Paper;
        }),
        ("board+predict, no disturbance", |p| {
            p.session.mode = SessionMode::Board;
            p.tracking.predict = true;
            p.session.disturbance = DisturbanceKind::None;
        }),
        ("board, no prediction, paper dist.", |p| {
            p.session.mode = SessionMode::Board;
            p.tracking.predict = false;
            p.session.disturbance = DisturbanceKind::Paper;
        }),
        ("paper mode+predict, paper dist.", |p| {
            p.session.mode = SessionMode::Paper;
            p.tracking.predict = true;
            p.session.disturbance = DisturbanceKind::Paper;
        }),
    ];
    #[cfg(feature = "opencv")]
    rows.push((RENDERED_ROW, |p| {
        p.session.mode = SessionMode::Board;
        p.tracking.predict = true;
        p.session.disturbance = DisturbanceKind::Paper;
        p.camera.kind = crate::profile::CameraKind::Rendered;
    }));
    let header = format!(
        "scribe bench live: 中 ({} strokes), camera {} Hz / {} ms / {} mm, {}°, arm {:?} at {} Hz, seed {}",
        skill.strokes.len(),
        base.camera.fps,
        base.camera.latency_ms,
        base.camera.sim_noise_mm,
        base.camera.sim_noise_deg,
        base.robot.kind,
        base.robot.control_rate_hz,
        args.seed
    );
    // With --json stdout is only the JSON document.
    if args.json {
        eprintln!("{header}");
    } else {
        println!("{header}");
    }
    // The report is computed from the session log, so every row writes one: into --out, or
    // into a scratch folder removed afterwards.
    let scratch = std::env::temp_dir().join(format!("scribe-bench-live-{}", std::process::id()));
    let log_root = args.out.clone().unwrap_or_else(|| scratch.clone());
    if args.sim_clock {
        return run_sim_clock(args, &base, &rows, &skill);
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(CommandError::runtime)?;
    // runs[r][i]: run r, row i.
    let mut runs: Vec<Vec<Row>> = Vec::new();
    for r in 0..args.repeat {
        let mut out = Vec::new();
        for (i, (name, f)) in rows.iter().enumerate() {
            let mut p = base.clone();
            f(&mut p);
            let row_dir = log_root.join(format!("row{}", i + 1));
            let opts = SessionOptions {
                out_dir: Some(if args.repeat > 1 { row_dir.join(format!("run{}", r + 1)) } else { row_dir }),
                character: Some("中".into()),
                profile_name: ctx.profile_name.clone(),
                auto_start: true,
                ..Default::default()
            };
            let res = rt.block_on(run_session(&p, &skill, &opts, false))?;
            if let (Some(d), Some(_)) = (&opts.out_dir, &args.out) {
                super::write::write_outputs(d, &res)?;
            }
            if args.repeat > 1 {
                eprintln!("  run {}/{}, {name}: done ({})", r + 1, args.repeat, state_text(&res.final_state));
            } else {
                eprintln!("  {name}: done ({})", state_text(&res.final_state));
            }
            out.push(Row { name, report: res.report });
        }
        runs.push(out);
    }
    if args.out.is_none() {
        let _ = std::fs::remove_dir_all(&scratch);
    }
    if args.json {
        let v: Vec<_> = if args.repeat > 1 {
            (0..rows.len())
                .map(|i| {
                    let reps: Vec<_> = runs.iter().map(|run| &run[i].report).collect();
                    serde_json::json!({"row": rows[i].0, "runs": reps})
                })
                .collect()
        } else {
            runs.iter().flatten().map(|r| serde_json::json!({"row": r.name, "report": r.report})).collect()
        };
        println!("{}", serde_json::to_string_pretty(&v).map_err(CommandError::runtime)?);
        return Ok(());
    }
    if args.repeat > 1 {
        print_repeated(&runs);
        return Ok(());
    }
    // One run of every row (at least the four rows above).
    let out = runs.swap_remove(0);
    println!(
        "{:<36} {:>8} {:>8} {:>7} {:>6} {:>12} {:>12} {:>9}",
        "row", "RMS mm", "max mm", "pen s", "holds", "compute p99", "jitter p99", "end"
    );
    for r in &out {
        let rep = &r.report;
        println!(
            "{:<36} {:>8.3} {:>8.3} {:>7.2} {:>6} {:>9.1} µs {:>9.0} µs {:>9}",
            r.name,
            rep.rms_mm,
            rep.max_mm,
            rep.pen_down_s,
            rep.holds.len(),
            rep.compute_p99_us,
            rep.jitter_p99_us,
            if rep.completed { "completed" } else { "STOPPED" }
        );
    }
    print_targets(std::slice::from_ref(&out));
    Ok(())
}

/// The median of `v` (the mean of the middle two for an even count; 0 when empty).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => 0.0,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// `--repeat N`: each row's median and range over the runs, and how many runs meet each target.
fn print_repeated(runs: &[Vec<Row>]) {
    let n = runs.len();
    let rows = runs.first().map_or(0, Vec::len);
    let col =
        |i: usize, f: fn(&Report) -> f64| -> Vec<f64> { runs.iter().map(|r| f(&r[i].report)).collect() };
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!("{lo:.3}–{hi:.3}")
    };
    println!("{n} real-time runs of every row, same seed (compute and jitter p99: the worst run's)");
    println!(
        "{:<36} {:>10} {:>14} {:>10} {:>10} {:>12} {:>12} {:>9}",
        "row",
        "RMS median",
        "RMS range mm",
        "max med.",
        "max worst",
        "compute p99",
        "jitter p99",
        "completed"
    );
    for i in 0..rows {
        let rms = col(i, |r| r.rms_mm);
        let max = col(i, |r| r.max_mm);
        let compute = col(i, |r| r.compute_p99_us).into_iter().fold(0.0, f64::max);
        let jitter = col(i, |r| r.jitter_p99_us).into_iter().fold(0.0, f64::max);
        let done = runs.iter().filter(|r| r[i].report.completed).count();
        println!(
            "{:<36} {:>10.3} {:>14} {:>10.3} {:>10.3} {:>9.1} µs {:>9.0} µs {:>9}",
            runs[0][i].name,
            median(rms.clone()),
            range(&rms),
            median(max.clone()),
            max.iter().copied().fold(0.0, f64::max),
            compute,
            jitter,
            format!("{done}/{n}")
        );
    }
    print_targets(runs);
}

/// The targets, on one run (`runs.len() == 1`) or on each row's median over the runs
/// with how many runs met it. Rows 0 and 1 are board+predict with and without disturbance.
fn print_targets(runs: &[Vec<Row>]) {
    let n = runs.len();
    if runs.first().map_or(0, Vec::len) < 2 {
        return;
    }
    let col =
        |i: usize, f: fn(&Report) -> f64| -> Vec<f64> { runs.iter().map(|r| f(&r[i].report)).collect() };
    let t = |ok: bool| if ok { "met" } else { "MISSED" };
    let target = |label: &str, v: Vec<f64>, limit: f64, unit: &str| {
        let k = v.iter().filter(|&&x| x <= limit).count();
        let m = median(v);
        let digits = if unit == "mm" { 3 } else { 1 };
        if n == 1 {
            println!("  {label}: {m:.digits$} {unit} {}", t(m <= limit));
        } else {
            println!("  {label}: median {m:.digits$} {unit} {}, met in {k} of {n} runs", t(m <= limit));
        }
    };
    println!("{}", if n == 1 { "targets:" } else { "targets (on each row's median):" });
    target("board+predict RMS ≤ 0.5 mm", col(0, |r| r.rms_mm), 0.5, "mm");
    target("board+predict max ≤ 2 mm", col(0, |r| r.max_mm), 2.0, "mm");
    target("no disturbance RMS ≤ 0.1 mm", col(1, |r| r.rms_mm), 0.1, "mm");
    if let Some(i) = runs[0].iter().position(|r| r.name == RENDERED_ROW) {
        target("rendered camera board+predict RMS ≤ 0.8 mm", col(i, |r| r.rms_mm), 0.8, "mm");
    }
    let worst = |f: fn(&Report) -> f64| -> Vec<f64> {
        runs.iter().map(|run| run.iter().map(|r| f(&r.report)).fold(0.0, f64::max)).collect()
    };
    target("tick compute p99 ≤ 100 µs (worst row)", worst(|r| r.compute_p99_us), 100.0, "µs");
    target("tick jitter p99 ≤ 1 ms (worst row)", worst(|r| r.jitter_p99_us), 1000.0, "µs");
}

/// `--sim-clock`: every row over seeds `seed .. seed + seeds` on the simulated clock.
fn run_sim_clock(
    args: &Args,
    base: &Profile,
    rows: &[RowSpec],
    skill: &crate::dmp::skill::Skill,
) -> CommandResult {
    let seeds: Vec<u64> = (args.seed..args.seed.saturating_add(args.seeds)).collect();
    let mut table = Vec::new();
    for (i, (name, f)) in rows.iter().enumerate() {
        if *name == RENDERED_ROW {
            continue;
        }
        let mut reports = Vec::new();
        for &seed in &seeds {
            let mut p = base.clone();
            f(&mut p);
            p.session.seed = seed;
            // With --out each session's log goes to DIR/row<i>/seed<n>/session.jsonl.
            let out_dir =
                args.out.as_ref().map(|d| d.join(format!("row{}", i + 1)).join(format!("seed{seed}")));
            let opts = SessionOptions {
                out_dir,
                character: Some("中".into()),
                auto_start: true,
                ..Default::default()
            };
            let res = crate::session::live::run_simulated(&p, skill, &opts).map_err(CommandError::runtime)?;
            reports.push(res.report);
        }
        table.push((*name, reports));
    }
    if args.json {
        let v: Vec<_> = table
            .iter()
            .map(|(name, reps)| {
                let rows: Vec<_> = reps
                    .iter()
                    .zip(&seeds)
                    .map(|(r, s)| serde_json::json!({"seed": s, "report": r}))
                    .collect();
                serde_json::json!({"row": name, "seeds": rows})
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v).map_err(CommandError::runtime)?);
        return Ok(());
    }
    println!(
        "simulated clock, sim arm ({} ms lag), seeds {}..={}",
        base.session.sim_arm_lag_ms,
        seeds.first().copied().unwrap_or(0),
        seeds.last().copied().unwrap_or(0)
    );
    println!(
        "{:<36} {:>10} {:>16} {:>10} {:>10} {:>10}",
        "row", "RMS mm", "RMS range mm", "max mean", "max worst", "completed"
    );
    for (name, reps) in &table {
        let n = reps.len().max(1) as f64;
        let rms = (reps.iter().map(|r| r.rms_mm.powi(2)).sum::<f64>() / n).sqrt();
        let lo = reps.iter().map(|r| r.rms_mm).fold(f64::INFINITY, f64::min);
        let hi = reps.iter().map(|r| r.rms_mm).fold(0.0, f64::max);
        let max_mean = reps.iter().map(|r| r.max_mm).sum::<f64>() / n;
        let max_worst = reps.iter().map(|r| r.max_mm).fold(0.0, f64::max);
        let done = reps.iter().filter(|r| r.completed).count();
        println!(
            "{:<36} {:>10.3} {:>16} {:>10.3} {:>10.3} {:>10}",
            name,
            rms,
            format!("{lo:.3}–{hi:.3}"),
            max_mean,
            max_worst,
            format!("{done}/{}", reps.len())
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_of_odd_even_and_empty_lists() {
        assert_eq!(median(vec![0.5, 0.1, 0.3]), 0.3);
        assert_eq!(median(vec![0.4, 0.1, 0.3, 0.2]), 0.25);
        assert_eq!(median(Vec::new()), 0.0);
    }
}
