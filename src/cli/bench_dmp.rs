//! `scribe bench dmp [--csv PATH] [--repeats N] [--json]`: fit time, stepping speed (RK4 and
//! Euler) and reproduction errors of the DMP on the shared demo stroke (columns t_s,x_mm,y_mm;
//! 500 samples, 1 s, 40 mm), 50 basis functions per axis, then the Python peers
//! (`dmp_peers.py` beside the CSV: movement_primitives, pydmps) in the same run, with ratios.
//!
//! Every figure times the real code path: `Dmp::fit`, `Dmp::rollout` (the preview path,
//! output included) and a loop of `Dmp::step` calls (the live path: reset, then one stroke of
//! steps at the demo's dt, repeated).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use serde_json::{Value, json};

use super::Context;
use crate::command::{CommandError, CommandResult};
use crate::dmp::{Demo, Dmp, Frame, tune};
use crate::profile::{DmpConfig, Integrator};

/// Basis functions per axis in the benchmark (the peers use the same).
const BASIS: usize = 50;
/// Default demo CSV, relative to the current directory.
const DEFAULT_CSV: &str = "../shared/bench/demo_stroke.csv";
/// Fallback location of the demo CSV.
const FALLBACK_CSV: &str = "/work/shared/bench/demo_stroke.csv";
/// Steps of the live step loop in total.
const LOOP_STEPS: usize = 1_000_000;
/// Strokes per timed chunk of the live step loop.
const CHUNK_STROKES: usize = 20;

/// Arguments of `scribe bench dmp`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Demo CSV (t_s,x_mm,y_mm); default ../shared/bench/demo_stroke.csv, then /work/shared/bench/.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    /// Repeats per measurement (the best is reported); the peers get at most 20.
    #[arg(long, default_value_t = 50, value_name = "N")]
    pub repeats: usize,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Do not run the Python peers.
    #[arg(long)]
    pub no_peers: bool,
}

/// One implementation's figures.
#[derive(Debug, Clone, Default)]
struct Row {
    name: String,
    fit_s: Option<f64>,
    rollout_s: Option<f64>,
    steps: Option<usize>,
    steps_per_s: Option<f64>,
    rmse_mm: Option<f64>,
    max_mm: Option<f64>,
    end_mm: Option<f64>,
}

impl Row {
    fn to_json(&self) -> Value {
        json!({"name": self.name, "fit_s": self.fit_s, "rollout_s": self.rollout_s, "steps": self.steps,
               "steps_per_s": self.steps_per_s, "rmse_mm": self.rmse_mm, "max_mm": self.max_mm, "end_mm": self.end_mm})
    }
}

fn resolve_csv(arg: &Option<PathBuf>) -> Result<PathBuf, CommandError> {
    if let Some(p) = arg {
        return Ok(p.clone());
    }
    for p in [PathBuf::from(DEFAULT_CSV), PathBuf::from(FALLBACK_CSV)] {
        if p.is_file() {
            return Ok(p);
        }
    }
    Err(CommandError::input(format!(
        "demo CSV not found at {DEFAULT_CSV} or {FALLBACK_CSV}; pass --csv PATH"
    )))
}

/// Reads a t_s,x_mm,y_mm CSV (one header line) into a demo (derivatives by finite differences).
fn load_csv(path: &Path) -> Result<Demo, CommandError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CommandError::input(format!("cannot read {}: {e}", path.display())))?;
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for (i, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let v: Result<Vec<f64>, _> = line.split(',').map(|s| s.trim().parse::<f64>()).collect();
        match v {
            Ok(v) if v.len() == 3 => {
                t.push(v[0]);
                y.push(vec![v[1], v[2]]);
            }
            _ => {
                return Err(CommandError::input(format!(
                    "{}:{}: expected three numbers t_s,x_mm,y_mm, got `{line}`",
                    path.display(),
                    i + 1
                )));
            }
        }
    }
    Demo::from_positions(t, y).map_err(|e| CommandError::input(format!("{}: {e}", path.display())))
}

fn best_of<T>(repeats: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        let v = std::hint::black_box(f());
        best = best.min(t0.elapsed().as_secs_f64());
        out = Some(v);
    }
    // repeats.max(1) ≥ 1, so `out` is set.
    (best, out.unwrap_or_else(|| unreachable!()))
}

/// Steps/s of the live path: reset, one stroke of `Dmp::step` calls at `dt`, repeated for about
/// [`LOOP_STEPS`] steps in chunks of [`CHUNK_STROKES`] strokes; the best chunk is reported (as
/// for every other figure: best of repeats).
fn step_loop_rate(dmp: &Dmp, dt: f64, stroke_steps: usize) -> Result<f64, CommandError> {
    let frame = Frame::identity(dmp.dim());
    let mut state = dmp.initial_state();
    let chunks = (LOOP_STEPS / (stroke_steps.max(1) * CHUNK_STROKES)).max(1);
    let mut best = f64::INFINITY;
    for _ in 0..chunks {
        let t0 = Instant::now();
        for _ in 0..CHUNK_STROKES {
            dmp.reset_state(&mut state, &frame).map_err(CommandError::runtime)?;
            for _ in 0..stroke_steps {
                dmp.step(&mut state, dt, &frame, None).map_err(CommandError::runtime)?;
            }
            std::hint::black_box(state.position());
        }
        best = best.min(t0.elapsed().as_secs_f64());
    }
    Ok((CHUNK_STROKES * stroke_steps) as f64 / best)
}

/// Fits for about 0.2 s first, so the timed runs do not include the CPU's ramp-up.
fn warm_up(demo: &Demo, cfg: &DmpConfig) {
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < 0.2 {
        std::hint::black_box(Dmp::fit(demo, cfg).ok());
    }
}

fn measure(
    demo: &Demo,
    cfg: &DmpConfig,
    dt: f64,
    repeats: usize,
    name: &str,
) -> Result<(Row, f64), CommandError> {
    warm_up(demo, cfg);
    let (fit_s, dmp) = best_of(repeats, || Dmp::fit(demo, cfg));
    let dmp = dmp.map_err(CommandError::runtime)?;
    let frame = Frame::identity(dmp.dim());
    let (rollout_s, rollout) = best_of(repeats, || dmp.rollout(dt, &frame));
    let steps = rollout.map_err(CommandError::runtime)?.len();
    let rep = tune::reproduce(dmp.clone(), demo).map_err(CommandError::runtime)?;
    let live = step_loop_rate(&dmp, dt, demo.len() - 1)?;
    let row = Row {
        name: name.to_string(),
        fit_s: Some(fit_s),
        rollout_s: Some(rollout_s),
        steps: Some(steps),
        steps_per_s: Some(steps as f64 / rollout_s),
        rmse_mm: Some(rep.rmse_mm),
        max_mm: Some(rep.max_mm),
        end_mm: Some(rep.end_mm),
    };
    Ok((row, live))
}

/// Runs `dmp_peers.py` beside the CSV; Err(note) when it cannot.
fn run_peers(csv: &Path, repeats: usize) -> Result<Vec<Row>, String> {
    let dir = csv.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let script = dir.join("dmp_peers.py");
    if !script.is_file() {
        return Err(format!("{} not found", script.display()));
    }
    // Single-threaded BLAS, as in the reference runs of dmp-notes.md (and as scribe runs).
    let out = Command::new("python3")
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("OMP_NUM_THREADS", "1")
        .env("MKL_NUM_THREADS", "1")
        .arg(&script)
        .arg("--repeats")
        .arg(repeats.clamp(1, 20).to_string())
        .output()
        .map_err(|e| format!("python3 not runnable ({e})"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().last().unwrap_or("").to_string();
        return Err(format!("{} failed: {last} (pip install movement_primitives pydmps)", script.display()));
    }
    let v: Value =
        serde_json::from_slice(&out.stdout).map_err(|e| format!("peer output is not JSON: {e}"))?;
    let mut rows = Vec::new();
    for lib in ["movement_primitives", "pydmps"] {
        let Some(entry) = v.get(lib).and_then(Value::as_object) else { continue };
        if let Some(e) = entry.get("error") {
            rows.push(Row { name: format!("{lib}: skipped ({e}; pip install {lib})"), ..Row::default() });
            continue;
        }
        for (variant, r) in entry {
            let f = |k: &str| r.get(k).and_then(Value::as_f64);
            rows.push(Row {
                name: format!("{lib} {variant}"),
                fit_s: f("fit_s"),
                rollout_s: f("rollout_s"),
                steps: r.get("steps").and_then(Value::as_u64).map(|s| s as usize),
                steps_per_s: f("steps_per_s"),
                rmse_mm: f("rmse_mm"),
                max_mm: None,
                end_mm: None,
            });
        }
    }
    Ok(rows)
}

fn opt(v: Option<f64>, scale: f64, prec: usize) -> String {
    v.map_or("-".to_string(), |v| format!("{:.*}", prec, v * scale))
}

fn pass(ok: bool) -> &'static str {
    if ok { "met" } else { "MISSED" }
}

/// Runs `scribe bench dmp`.
pub fn run(args: &Args, ctx: &Context) -> CommandResult {
    let csv = resolve_csv(&args.csv)?;
    let demo = load_csv(&csv)?;
    if demo.len() < 3 {
        return Err(CommandError::input(format!("{}: need at least 3 samples", csv.display())));
    }
    let dt = demo.duration_s() / (demo.len() - 1) as f64;
    let base = DmpConfig { basis_count: BASIS, ..ctx.profile.dmp.clone() };
    let (rk4, rk4_live) = measure(
        &demo,
        &DmpConfig { integrator: Integrator::Rk4, ..base.clone() },
        dt,
        args.repeats,
        "scribe rk4",
    )?;
    let (euler, euler_live) = measure(
        &demo,
        &DmpConfig { integrator: Integrator::Euler, ..base.clone() },
        dt,
        args.repeats,
        "scribe euler",
    )?;
    let (refit_s, _) = best_of(args.repeats, || tune::refit(&demo, &base));
    let peers = if args.no_peers { Err("--no-peers".to_string()) } else { run_peers(&csv, args.repeats) };

    let peer_rows: &[Row] = peers.as_deref().unwrap_or(&[]);
    let best_peer_steps = peer_rows
        .iter()
        .filter_map(|r| r.steps_per_s)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    let best_peer_fit = peer_rows
        .iter()
        .filter_map(|r| r.fit_s)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))));
    let best_peer_rmse = peer_rows
        .iter()
        .filter_map(|r| r.rmse_mm)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))));
    let rk4_rollout_rate = rk4.steps_per_s.unwrap_or(0.0);
    let ratio_steps = best_peer_steps.map(|p| rk4_rollout_rate / p);
    let ratio_live = best_peer_steps.map(|p| rk4_live / p);
    let ratio_fit = best_peer_fit.map(|p| p / rk4.fit_s.unwrap_or(f64::NAN));
    let (rmse, fit) = (rk4.rmse_mm.unwrap_or(f64::NAN), rk4.fit_s.unwrap_or(f64::NAN));

    if args.json {
        let v = json!({
            "csv": csv.display().to_string(), "samples": demo.len(), "duration_s": demo.duration_s(), "dt_s": dt,
            "basis_per_axis": BASIS, "repeats": args.repeats,
            "scribe": [rk4.to_json(), euler.to_json()],
            "live_step_loop_steps_per_s": {"rk4": rk4_live, "euler": euler_live},
            "tune_refit_s": refit_s,
            "peers": match &peers { Ok(r) => Value::Array(r.iter().map(Row::to_json).collect()), Err(e) => json!({"skipped": e}) },
            "ratios": {"rk4_rollout_steps_vs_best_peer": ratio_steps, "rk4_step_loop_vs_best_peer": ratio_live,
                       "best_peer_fit_vs_scribe_fit": ratio_fit},
            "targets": {"rmse_le_0_05_mm": rmse <= 0.05, "fit_le_0_3_ms": fit <= 3e-4,
                        "rk4_ge_1e6_steps_per_s": rk4_live >= 1e6,
                        "ge_30x_best_peer": ratio_steps.map(|r| r >= 30.0)},
        });
        println!("{}", serde_json::to_string_pretty(&v).map_err(CommandError::runtime)?);
        return Ok(());
    }

    println!(
        "scribe bench dmp: {} ({} samples, T {:.3} s, dt {:.3} ms, 2 DOF, {} basis/axis, α_y {} β_y {} α_x {:.4} overlap {} ridge {:e}), best of {}",
        csv.display(),
        demo.len(),
        demo.duration_s(),
        dt * 1e3,
        BASIS,
        base.alpha_y,
        base.beta_y,
        base.alpha_x,
        base.width_overlap,
        base.ridge,
        args.repeats
    );
    println!(
        "{:<34} {:>9} {:>11} {:>6} {:>12} {:>9} {:>8} {:>8}",
        "implementation", "fit ms", "rollout ms", "steps", "steps/s", "RMSE mm", "max mm", "end mm"
    );
    let print_row = |r: &Row| {
        println!(
            "{:<34} {:>9} {:>11} {:>6} {:>12} {:>9} {:>8} {:>8}",
            r.name,
            opt(r.fit_s, 1e3, 3),
            opt(r.rollout_s, 1e3, 3),
            r.steps.map_or("-".into(), |s| s.to_string()),
            opt(r.steps_per_s, 1.0, 0),
            opt(r.rmse_mm, 1.0, 4),
            opt(r.max_mm, 1.0, 4),
            opt(r.end_mm, 1.0, 4)
        )
    };
    print_row(&rk4);
    print_row(&euler);
    println!("{:<34} {:>9} {:>11} {:>6} {:>12.0}", "scribe rk4 live step loop", "", "", "", rk4_live);
    println!("{:<34} {:>9} {:>11} {:>6} {:>12.0}", "scribe euler live step loop", "", "", "", euler_live);
    println!(
        "{:<34} {:>9.3}   (tune::refit: fit + rollout at the demo times + errors)",
        "scribe console refit ms",
        refit_s * 1e3
    );
    match &peers {
        Ok(rows) => rows.iter().for_each(print_row),
        Err(note) => println!("peers skipped: {note}"),
    }
    let x = |r: Option<f64>| r.map_or("-".to_string(), |r| format!("{r:.1}×"));
    println!(
        "ratios vs best peer: rollout steps/s {} (live step loop {}), fit time {}, RMSE {}",
        x(ratio_steps),
        x(ratio_live),
        x(ratio_fit),
        x(best_peer_rmse.map(|p| p / rmse))
    );
    println!("targets:");
    println!("  RMSE ≤ 0.05 mm: {:.4} mm — {}", rmse, pass(rmse <= 0.05));
    println!("  fit ≤ 0.3 ms: {:.3} ms — {}", fit * 1e3, pass(fit <= 3e-4));
    println!("  ≥ 1,000,000 RK4 steps/s (live step loop): {:.0} — {}", rk4_live, pass(rk4_live >= 1e6));
    match ratio_steps {
        Some(r) => println!("  ≥ 30× best peer (RK4 rollout steps/s): {r:.1}× — {}", pass(r >= 30.0)),
        None => println!("  ≥ 30× best peer: not measured (peers skipped)"),
    }
    Ok(())
}
