//! The console's side of a live session: a link to the running session (background tasks
//! and the control thread) and what the Live screen shows. The link is a trait so the
//! console can be tested without a session.

use crate::dmp::skill::Skill;
use crate::profile::Profile;

/// A snapshot of the live session for the Live screen. Board quantities are board mm.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LiveSnapshot {
    /// Safety state (`Armed`, `Writing`, `Holding: tracking lost`, `Stopped: ...`).
    pub state: String,
    /// Whether the session still has the arm (armed, writing or holding).
    pub armed: bool,
    /// Whether the session has ended (finished or stopped).
    pub finished: bool,
    /// Estimated board pose in the base frame: x, y (mm) and rotation about the board normal (deg).
    pub board_xy_theta: Option<[f64; 3]>,
    /// Age of the board estimate, ms.
    pub board_age_ms: f64,
    /// Tracking state (`tracked`, `lost`, `predicted`).
    pub tracking: String,
    /// Arm state (`streaming`, `holding`, ...).
    pub arm_state: String,
    /// Measured joints, degrees.
    pub joints_deg: Option<[f64; 6]>,
    /// Intended strokes, board mm.
    pub plan_mm: Vec<Vec<[f64; 2]>>,
    /// Pen-down trace so far, board mm, one polyline per pen-down.
    pub trace_mm: Vec<Vec<[f64; 2]>>,
    /// Stroke being written (0-based) and the number of strokes.
    pub stroke: (usize, usize),
    /// Current pen error against the plan, mm.
    pub error_plan_mm: f64,
    /// Current pen error against the true board (simulation only), mm.
    pub error_truth_mm: Option<f64>,
    /// RMS error so far, mm.
    pub rms_mm: f64,
    /// Measured control rate, Hz.
    pub rate_hz: f64,
    /// Tick jitter p99 so far, ms.
    pub jitter_p99_ms: f64,
    /// Final report lines, once finished.
    pub report: Vec<String>,
}

/// What the console can do with a running session.
pub trait LiveLink: Send {
    /// Pen lifts and the session holds.
    fn pause(&mut self) -> Result<(), String>;
    /// Resume after a pause or hold.
    fn resume(&mut self) -> Result<(), String>;
    /// Stop safely: pen lifts, arm stops.
    fn abort(&mut self) -> Result<(), String>;
    /// Immediate stop.
    fn emergency_stop(&mut self);
    /// New log lines since the last call, and the latest snapshot.
    fn poll(&mut self) -> (Vec<String>, LiveSnapshot);
    /// Stop everything and wait for the session's tasks to end (quit).
    fn shutdown(&mut self);
}

/// Starts a session for a skill; the real one is `session::live`, tests inject their own.
pub type LiveStarter = Box<dyn Fn(&Profile, Skill) -> Result<Box<dyn LiveLink>, String> + Send>;

/// The Live screen's state.
#[derive(Default)]
pub struct LiveView {
    link: Option<Box<dyn LiveLink>>,
    /// Latest snapshot.
    pub snapshot: LiveSnapshot,
    planned: usize,
    starter: Option<LiveStarter>,
}

impl LiveView {
    /// A view that starts sessions with `starter`.
    pub fn with_starter(starter: LiveStarter) -> Self {
        Self { starter: Some(starter), ..Self::default() }
    }

    /// Whether a session holds the arm.
    pub fn is_armed(&self) -> bool {
        self.link.is_some() && self.snapshot.armed
    }

    /// Short state for the status bar.
    pub fn state_label(&self) -> Option<String> {
        self.link.as_ref().map(|_| self.snapshot.state.clone())
    }

    /// Number of strokes the next arming will write.
    pub fn planned_strokes(&self) -> usize {
        self.planned
    }

    /// Sets the number of strokes shown in the arm confirmation.
    pub fn set_planned(&mut self, n: usize) {
        self.planned = n;
    }

    /// Starts the session (after the operator confirmed).
    pub fn arm(&mut self, profile: &Profile, skill: Skill) -> Result<(), String> {
        if let Some(mut old) = self.link.take() {
            old.shutdown();
        }
        let starter = self.starter.as_ref().ok_or("no session back-end is available")?;
        let link = starter(profile, skill)?;
        self.link = Some(link);
        self.snapshot = LiveSnapshot { armed: true, state: "Armed".into(), ..LiveSnapshot::default() };
        Ok(())
    }

    /// Emergency stop; true if a session was running.
    pub fn emergency_stop(&mut self) -> bool {
        match &mut self.link {
            Some(l) => {
                l.emergency_stop();
                self.snapshot.armed = false;
                true
            }
            None => false,
        }
    }

    /// Pause; returns the message to show.
    pub fn pause(&mut self) -> String {
        match &mut self.link {
            Some(l) => l.pause().map(|_| "paused: pen lifted, holding".to_string()).unwrap_or_else(|e| e),
            None => "not armed".into(),
        }
    }

    /// Resume; returns the message to show.
    pub fn resume(&mut self) -> String {
        match &mut self.link {
            Some(l) => l.resume().map(|_| "resumed".to_string()).unwrap_or_else(|e| e),
            None => "not armed".into(),
        }
    }

    /// Abort; returns the message to show.
    pub fn abort(&mut self) -> String {
        match &mut self.link {
            Some(l) => {
                l.abort().map(|_| "aborted: pen lifted, arm stopped".to_string()).unwrap_or_else(|e| e)
            }
            None => "not armed".into(),
        }
    }

    /// Stops everything (quit).
    pub fn shutdown(&mut self) {
        if let Some(mut l) = self.link.take() {
            l.shutdown();
            self.snapshot.armed = false;
        }
    }

    /// New log lines; refreshes the snapshot.
    pub fn poll(&mut self) -> Vec<String> {
        match &mut self.link {
            Some(l) => {
                let (lines, snap) = l.poll();
                self.snapshot = snap;
                lines
            }
            None => Vec::new(),
        }
    }
}
