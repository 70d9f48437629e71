//! The session log: one JSON line per control tick (time, estimate, true pose in simulation,
//! setpoint, arm feedback, pen and safety state), a header with the intended strokes, and the
//! report computed from it (errors of the pen trace in board mm). `replay` recomputes the
//! report from a log file, so a report can always be checked against its log.
//!
//! Every line is flushed when written: a crash loses at most the tick being written.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3};
use serde::{Deserialize, Serialize};

use super::control::{ArmFeedback, PenState};
use super::plan::SegmentKind;
use super::safety::{SafetyState, StopCause, Transition};
use crate::arm::JointsRad;
use crate::board::BoardEstimate;

/// Errors of recording and replay.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// File I/O failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A line is not a session log line.
    #[error("{path}:{line}: not a session log line: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// One-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The log has no header line.
    #[error("{0}: not a session log (no header line)")]
    NoHeader(PathBuf),
    /// Serialising a line failed.
    #[error("cannot serialise a log line: {0}")]
    Serialise(String),
}

/// The first line of a log: what was written and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Log format version.
    pub version: u32,
    /// The character, if known.
    pub character: Option<String>,
    /// `board` or `paper`.
    pub mode: String,
    /// Whether the estimate was predicted to the command time.
    pub predict: bool,
    /// Disturbance script name.
    pub disturbance: String,
    /// Random seed.
    pub seed: u64,
    /// Arm kind.
    pub robot: String,
    /// Control period, s.
    pub period_s: f64,
    /// Pen tip in the flange frame, mm.
    pub tool_offset_mm: [f64; 3],
    /// The intended strokes (demo paths), board mm, in writing order.
    pub strokes_mm: Vec<Vec<[f64; 2]>>,
    /// Profile name.
    pub profile: String,
}

/// One control tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickRecord {
    /// Tick number from 0.
    pub tick: u64,
    /// Session time at the tick's deadline, s.
    pub t_s: f64,
    /// How late the tick woke after its deadline, µs.
    pub late_us: f64,
    /// Compute time of the tick (inputs → setpoint sent), µs.
    pub compute_us: f64,
    /// Safety state after the tick.
    pub state: SafetyState,
    /// Plan segment.
    pub segment: Option<SegmentKind>,
    /// Pen state commanded.
    pub pen: PenState,
    /// The estimate the tick read.
    pub estimate: BoardEstimate,
    /// The board pose used (predicted or not), base frame.
    pub used_base_from_board: Isometry3<f64>,
    /// Commanded pen tip, board mm.
    pub target_board_mm: [f64; 3],
    /// Commanded pen tip, base mm.
    pub tool_base_mm: Option<[f64; 3]>,
    /// Setpoint sent, rad.
    pub setpoint_rad: Option<JointsRad>,
    /// Whether the setpoint was handed to the arm task (false: channel full or closed).
    pub sent: bool,
    /// Latest arm feedback.
    pub arm: Option<ArmFeedback>,
    /// The true board (simulation only), with velocity, at `t_s`.
    pub true_board: Option<BoardEstimate>,
    /// The true board pose (simulation only), for `replay` of the disturbance.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub true_base_from_board: Option<Isometry3<f64>>,
    /// Safety transitions in this tick.
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub transitions: Vec<Transition>,
    /// The arm's delay as measured so far (setpoint's tick → joints there), ms.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub arm_delay_ms: Option<f64>,
    /// The setpoint was left unsent to shorten the arm's queue.
    #[serde(skip_serializing_if = "std::ops::Not::not", default)]
    pub trimmed: bool,
}

/// A line of the log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum LogLine {
    /// First line.
    Header(Header),
    /// One tick.
    Tick(Box<TickRecord>),
    /// Last line: how the session ended.
    End {
        /// Final state.
        state: SafetyState,
        /// Ticks the recorder or telemetry channel dropped.
        dropped_ticks: u64,
    },
}

/// Writes log lines, flushing each.
pub struct LogWriter {
    path: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
}

impl LogWriter {
    /// Creates (truncates) the log file, creating its folder.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let io = |source| RecordError::Io { path: path.to_path_buf(), source };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let f = std::fs::File::create(path).map_err(io)?;
        Ok(Self { path: path.to_path_buf(), out: std::io::BufWriter::new(f) })
    }

    /// Writes and flushes one line.
    pub fn write(&mut self, line: &LogLine) -> Result<(), RecordError> {
        let text = serde_json::to_string(line).map_err(|e| RecordError::Serialise(e.to_string()))?;
        let io = |source| RecordError::Io { path: self.path.clone(), source };
        self.out.write_all(text.as_bytes()).map_err(io)?;
        self.out.write_all(b"\n").map_err(io)?;
        self.out.flush().map_err(io)
    }
}

/// A log read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// The header.
    pub header: Header,
    /// The ticks in order.
    pub ticks: Vec<TickRecord>,
    /// The end line, if the session ended cleanly.
    pub end: Option<(SafetyState, u64)>,
}

impl Log {
    /// Reads a log; a truncated last line (crash) is skipped.
    pub fn read(path: &Path) -> Result<Log, RecordError> {
        let io = |source| RecordError::Io { path: path.to_path_buf(), source };
        let f = std::fs::File::open(path).map_err(io)?;
        let lines: Vec<String> = std::io::BufReader::new(f).lines().collect::<Result<_, _>>().map_err(io)?;
        let mut header = None;
        let mut ticks = Vec::new();
        let mut end = None;
        let n = lines.len();
        for (i, line) in lines.iter().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            match serde_json::from_str::<LogLine>(line) {
                Ok(LogLine::Header(h)) => header = Some(h),
                Ok(LogLine::Tick(t)) => ticks.push(*t),
                Ok(LogLine::End { state, dropped_ticks }) => end = Some((state, dropped_ticks)),
                Err(_) if i + 1 == n => {} // the tick being written when the process died
                Err(e) => {
                    return Err(RecordError::Parse {
                        path: path.to_path_buf(),
                        line: i + 1,
                        message: e.to_string(),
                    });
                }
            }
        }
        let header = header.ok_or_else(|| RecordError::NoHeader(path.to_path_buf()))?;
        Ok(Log { header, ticks, end })
    }
}

/// Error of one stroke's trace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrokeReport {
    /// Stroke index.
    pub stroke: usize,
    /// Inked trace samples.
    pub samples: usize,
    /// RMS distance of the trace from the intended stroke, mm (board frame).
    pub rms_mm: f64,
    /// Largest distance, mm.
    pub max_mm: f64,
}

/// A hold and how long it lasted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HoldReport {
    /// Session time the hold began, s.
    pub t_s: f64,
    /// Cause name.
    pub cause: String,
    /// Duration, s (to the resume or the end of the log).
    pub duration_s: f64,
}

/// The session report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Character, if known.
    pub character: Option<String>,
    /// Mode and prediction, e.g. `board+predict`.
    pub mode: String,
    /// Disturbance script.
    pub disturbance: String,
    /// Per stroke.
    pub strokes: Vec<StrokeReport>,
    /// Over all inked samples: RMS, mm.
    pub rms_mm: f64,
    /// Over all inked samples: max, mm.
    pub max_mm: f64,
    /// Inked samples.
    pub samples: usize,
    /// Time with the pen on the board, s.
    pub pen_down_s: f64,
    /// Holds in order.
    pub holds: Vec<HoldReport>,
    /// Final safety state.
    pub final_state: SafetyState,
    /// Whether the plan was completed.
    pub completed: bool,
    /// Ticks logged.
    pub ticks: usize,
    /// Session duration, s.
    pub duration_s: f64,
    /// 99th percentile of tick lateness (jitter), µs.
    pub jitter_p99_us: f64,
    /// Largest tick lateness, µs.
    pub jitter_max_us: f64,
    /// 99th percentile of tick compute time, µs.
    pub compute_p99_us: f64,
    /// Ticks dropped by the recorder channel.
    pub dropped_ticks: u64,
    /// The arm's delay last measured in the session, ms (`None`: not measured).
    #[serde(default)]
    pub arm_delay_ms: Option<f64>,
    /// Setpoints left unsent to shorten the arm's queue.
    #[serde(default)]
    pub buffer_trims: usize,
}

/// Distance from `p` to the polyline `path`, mm.
pub fn distance_to_path(p: [f64; 2], path: &[[f64; 2]]) -> f64 {
    if path.len() == 1 {
        return ((p[0] - path[0][0]).powi(2) + (p[1] - path[0][1]).powi(2)).sqrt();
    }
    let mut best = f64::INFINITY;
    for w in path.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
        let (cx, cy) = (a[0] + t * dx, a[1] + t * dy);
        best = best.min(((p[0] - cx).powi(2) + (p[1] - cy).powi(2)).sqrt());
    }
    best
}

/// `q`-quantile (0..1) of `v` (nearest rank), 0 for an empty slice.
pub fn percentile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return 0.0;
    }
    s.sort_by(f64::total_cmp);
    let k = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len());
    s[k - 1]
}

/// One inked point of the pen trace: the real pen tip on the (true) board.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracePoint {
    /// Session time, s.
    pub t_s: f64,
    /// Stroke it belongs to.
    pub stroke: usize,
    /// Pen tip, board mm (z into the board).
    pub board_mm: [f64; 3],
}

/// The pen tip of a tick on the true board (or the estimated one when there is no truth).
pub fn pen_tip_on_board(header: &Header, t: &TickRecord) -> Option<[f64; 3]> {
    let arm = t.arm.as_ref()?;
    let o = header.tool_offset_mm;
    let tip = arm.base_from_flange * Point3::new(o[0], o[1], o[2]);
    let at = t.t_s - arm.age_s.max(0.0);
    let board = match &t.true_board {
        Some(tb) => tb.predict(at),
        None => t.estimate.base_from_board,
    };
    let p = board.inverse() * tip;
    Some([p.x, p.y, p.z])
}

/// The inked trace: ticks whose real pen tip is pressed into the board (z > 0).
pub fn trace(log: &Log) -> Vec<TracePoint> {
    let mut out = Vec::new();
    let mut stroke = 0usize;
    for t in &log.ticks {
        if let Some(s) = t.segment.and_then(|k| k.stroke()) {
            stroke = s;
        }
        if let Some(p) = pen_tip_on_board(&log.header, t)
            && p[2] > 0.0
        {
            out.push(TracePoint { t_s: t.t_s, stroke, board_mm: p });
        }
    }
    out
}

/// Computes the report of a log.
pub fn report(log: &Log) -> Report {
    let h = &log.header;
    let tr = trace(log);
    let mut strokes: Vec<StrokeReport> = (0..h.strokes_mm.len())
        .map(|i| StrokeReport { stroke: i, samples: 0, rms_mm: 0.0, max_mm: 0.0 })
        .collect();
    let (mut sum2, mut max, mut n) = (0.0, 0.0f64, 0usize);
    for p in &tr {
        let Some(path) = h.strokes_mm.get(p.stroke).filter(|p| !p.is_empty()) else { continue };
        let d = distance_to_path([p.board_mm[0], p.board_mm[1]], path);
        let s = &mut strokes[p.stroke];
        s.samples += 1;
        s.rms_mm += d * d;
        s.max_mm = s.max_mm.max(d);
        sum2 += d * d;
        max = max.max(d);
        n += 1;
    }
    for s in &mut strokes {
        s.rms_mm = if s.samples > 0 { (s.rms_mm / s.samples as f64).sqrt() } else { 0.0 };
    }
    let mut holds: Vec<HoldReport> = Vec::new();
    let mut open: Option<usize> = None;
    for t in &log.ticks {
        for x in &t.transitions {
            if let Some(i) = open.take() {
                holds[i].duration_s = x.t_s - holds[i].t_s;
            }
            if let SafetyState::Holding { cause } = &x.to {
                holds.push(HoldReport { t_s: x.t_s, cause: cause.name().into(), duration_s: 0.0 });
                open = Some(holds.len() - 1);
            }
        }
    }
    let last_t = log.ticks.last().map_or(0.0, |t| t.t_s);
    if let Some(i) = open {
        holds[i].duration_s = last_t - holds[i].t_s;
    }
    let final_state = log
        .end
        .as_ref()
        .map(|(s, _)| s.clone())
        .or_else(|| log.ticks.last().map(|t| t.state.clone()))
        .unwrap_or(SafetyState::Disarmed);
    let late: Vec<f64> = log.ticks.iter().map(|t| t.late_us).collect();
    let compute: Vec<f64> = log.ticks.iter().map(|t| t.compute_us).collect();
    Report {
        character: h.character.clone(),
        mode: format!("{}{}", h.mode, if h.predict { "+predict" } else { "" }),
        disturbance: h.disturbance.clone(),
        strokes,
        rms_mm: if n > 0 { (sum2 / n as f64).sqrt() } else { 0.0 },
        max_mm: max,
        samples: n,
        pen_down_s: tr.len() as f64 * h.period_s,
        holds,
        completed: matches!(final_state, SafetyState::Stopped { cause: StopCause::Completed }),
        final_state,
        ticks: log.ticks.len(),
        duration_s: last_t - log.ticks.first().map_or(0.0, |t| t.t_s),
        jitter_p99_us: percentile(&late, 0.99),
        jitter_max_us: late.iter().copied().fold(0.0, f64::max),
        compute_p99_us: percentile(&compute, 0.99),
        dropped_ticks: log.end.as_ref().map_or(0, |(_, d)| *d),
        arm_delay_ms: log.ticks.iter().rev().find_map(|t| t.arm_delay_ms),
        buffer_trims: log.ticks.iter().filter(|t| t.trimmed).count(),
    }
}

impl Report {
    /// The report as text lines (the CLI prints these).
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let ch = self.character.as_deref().unwrap_or("?");
        s.push_str(&format!(
            "report: {ch}  mode {}  disturbance {}  ({} ticks, {:.2} s)\n",
            self.mode, self.disturbance, self.ticks, self.duration_s
        ));
        for st in &self.strokes {
            s.push_str(&format!(
                "  stroke {}: RMS {:.3} mm  max {:.3} mm  ({} samples)\n",
                st.stroke + 1,
                st.rms_mm,
                st.max_mm,
                st.samples
            ));
        }
        s.push_str(&format!(
            "  total:    RMS {:.3} mm  max {:.3} mm  ({} samples)\n",
            self.rms_mm, self.max_mm, self.samples
        ));
        s.push_str(&format!("  pen down {:.2} s\n", self.pen_down_s));
        if self.holds.is_empty() {
            s.push_str("  holds: none\n");
        } else {
            for hd in &self.holds {
                s.push_str(&format!("  hold at {:.2} s: {} for {:.2} s\n", hd.t_s, hd.cause, hd.duration_s));
            }
        }
        s.push_str(&format!(
            "  tick jitter p99 {:.0} µs (max {:.0} µs), compute p99 {:.1} µs, dropped {}\n",
            self.jitter_p99_us, self.jitter_max_us, self.compute_p99_us, self.dropped_ticks
        ));
        if let Some(d) = self.arm_delay_ms {
            s.push_str(&format!("  arm delay {d:.1} ms (measured), queue trims {}\n", self.buffer_trims));
        }
        s.push_str(&format!("  end: {}\n", state_text(&self.final_state)));
        s
    }
}

/// A state as short text, e.g. `stopped (completed)`.
pub fn state_text(s: &SafetyState) -> String {
    match s {
        SafetyState::Stopped { cause } => format!("stopped ({})", stop_text(cause)),
        SafetyState::Holding { cause } => format!("holding ({})", cause.name()),
        other => other.name().to_string(),
    }
}

/// A stop cause as short text.
pub fn stop_text(c: &StopCause) -> String {
    match c {
        StopCause::Completed => "completed".into(),
        StopCause::LimitViolation(m) => format!("limit violation: {m}"),
        StopCause::ArmFault(m) => format!("arm fault: {m}"),
        StopCause::Disconnected(m) => format!("arm disconnected: {m}"),
        StopCause::Abort => "aborted".into(),
        StopCause::Interrupted => "interrupted (Ctrl-C)".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_and_percentile() {
        let path = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        assert!((distance_to_path([5.0, 2.0], &path) - 2.0).abs() < 1e-12);
        assert!((distance_to_path([12.0, 5.0], &path) - 2.0).abs() < 1e-12);
        assert!((distance_to_path([-3.0, -4.0], &path) - 5.0).abs() < 1e-12);
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.99), 99.0);
        assert_eq!(percentile(&[], 0.99), 0.0);
    }
}
