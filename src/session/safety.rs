//! The safety states of a live session and their typed transitions:
//! `Disarmed → Armed → Writing ⇄ Holding → Stopped`.
//!
//! - Arming is an explicit operator step; writing starts from `Armed`.
//! - `Holding` lifts the pen relative to the last known board and freezes the plan: tracking
//!   lost longer than `tracking.loss_timeout_ms`, the board faster than its limits, or an
//!   operator pause. It resumes (continuing the stroke where it left off) when the cause has
//!   cleared and the operator, or `session.auto_resume` for tracking causes, allows it.
//! - `Stopped` is final for the session: a limit violation, arm fault or disconnect, an abort
//!   or e-stop, Ctrl-C, or the plan completed. It needs a new session (operator reset).
//!
//! Every transition is returned as a [`Transition`] (time, from, to) so it can be logged.

use serde::{Deserialize, Serialize};

/// Why the session holds (pen lifted, plan frozen).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "cause", rename_all = "kebab-case")]
pub enum HoldCause {
    /// No fresh board estimate for longer than the loss timeout.
    TrackingLost {
        /// Age of the last estimate when the hold began, ms.
        age_ms: f64,
    },
    /// The board moves faster than `tracking.max_board_speed_mm_s` or `max_board_rate_deg_s`.
    BoardTooFast {
        /// Board origin speed, mm/s.
        speed_mm_s: f64,
        /// Board rotation rate, deg/s.
        rate_deg_s: f64,
    },
    /// The operator paused.
    Operator,
}

impl HoldCause {
    /// Whether `--auto-resume` may end this hold (tracking causes; an operator pause needs the operator).
    pub fn auto_resumable(&self) -> bool {
        !matches!(self, HoldCause::Operator)
    }

    /// A short name for reports (`tracking-lost`, `board-too-fast`, `operator`).
    pub fn name(&self) -> &'static str {
        match self {
            HoldCause::TrackingLost { .. } => "tracking-lost",
            HoldCause::BoardTooFast { .. } => "board-too-fast",
            HoldCause::Operator => "operator",
        }
    }
}

/// Why the session stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "cause", content = "detail", rename_all = "kebab-case")]
pub enum StopCause {
    /// The plan ran to its end (pen retracted).
    Completed,
    /// A setpoint failed the limits or had no inverse kinematics.
    LimitViolation(String),
    /// The arm reported a fault (alarm, e-stop, collision).
    ArmFault(String),
    /// The connection to the arm dropped or the arm task ended.
    Disconnected(String),
    /// The operator aborted (or pressed the e-stop key).
    Abort,
    /// Ctrl-C / SIGINT.
    Interrupted,
}

impl StopCause {
    /// Whether this is a successful end.
    pub fn is_success(&self) -> bool {
        matches!(self, StopCause::Completed)
    }
}

/// A safety state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "state", rename_all = "kebab-case")]
pub enum SafetyState {
    /// Nothing moves; the arm is not streamed to.
    Disarmed,
    /// The operator has armed: the next start writes.
    Armed,
    /// Following the plan.
    Writing,
    /// Pen lifted relative to the board, plan frozen.
    Holding {
        /// Why.
        cause: HoldCause,
    },
    /// Finished or failed; nothing moves any more.
    Stopped {
        /// Why.
        cause: StopCause,
    },
}

impl SafetyState {
    /// A short name (`disarmed`, `armed`, `writing`, `holding`, `stopped`).
    pub fn name(&self) -> &'static str {
        match self {
            SafetyState::Disarmed => "disarmed",
            SafetyState::Armed => "armed",
            SafetyState::Writing => "writing",
            SafetyState::Holding { .. } => "holding",
            SafetyState::Stopped { .. } => "stopped",
        }
    }

    /// Whether the session has stopped.
    pub fn is_stopped(&self) -> bool {
        matches!(self, SafetyState::Stopped { .. })
    }
}

/// What happened, as fed into [`Safety::handle`].
#[derive(Debug, Clone, PartialEq)]
pub enum SafetyEvent {
    /// The operator arms.
    Arm,
    /// The operator starts writing (from `Armed`).
    Start,
    /// A hold condition is present.
    Hold(HoldCause),
    /// Tracking is fine again (fresh, slow enough).
    TrackingOk,
    /// The operator asks to resume after a hold.
    OperatorResume,
    /// Something that ends the session.
    Stop(StopCause),
}

/// One logged transition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Session time, s.
    pub t_s: f64,
    /// State before.
    pub from: SafetyState,
    /// State after.
    pub to: SafetyState,
}

/// Why an event was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SafetyError {
    /// The event does not apply in this state (e.g. start while disarmed).
    #[error("cannot {event} while {state}")]
    NotAllowed {
        /// The event.
        event: String,
        /// The state's name.
        state: &'static str,
    },
}

/// The state machine.
#[derive(Debug, Clone)]
pub struct Safety {
    state: SafetyState,
    auto_resume: bool,
    resume_requested: bool,
}

impl Safety {
    /// Starts `Disarmed`; `auto_resume` lets tracking holds end without the operator.
    pub fn new(auto_resume: bool) -> Self {
        Self { state: SafetyState::Disarmed, auto_resume, resume_requested: false }
    }

    /// The current state.
    pub fn state(&self) -> &SafetyState {
        &self.state
    }

    fn go(&mut self, t_s: f64, to: SafetyState) -> Option<Transition> {
        if to == self.state {
            return None;
        }
        let from = std::mem::replace(&mut self.state, to.clone());
        Some(Transition { t_s, from, to })
    }

    /// Applies an event at session time `t_s`: `Ok(Some(_))` if the state changed, `Ok(None)` if
    /// the event changes nothing (e.g. a hold while already holding), `Err` if it is not allowed.
    pub fn handle(&mut self, t_s: f64, event: SafetyEvent) -> Result<Option<Transition>, SafetyError> {
        use SafetyEvent as E;
        use SafetyState as S;
        let refuse = |event: &SafetyEvent, state: &SafetyState| SafetyError::NotAllowed {
            event: format!("{event:?}"),
            state: state.name(),
        };
        match (&self.state, event) {
            (S::Stopped { .. }, E::Stop(_)) => Ok(None),
            (S::Stopped { .. }, e) => Err(refuse(&e, &self.state)),
            (_, E::Stop(cause)) => Ok(self.go(t_s, S::Stopped { cause })),
            (S::Disarmed, E::Arm) => Ok(self.go(t_s, S::Armed)),
            (S::Armed, E::Start) => Ok(self.go(t_s, S::Writing)),
            (S::Writing, E::Hold(cause)) => {
                self.resume_requested = false;
                Ok(self.go(t_s, S::Holding { cause }))
            }
            (S::Holding { cause }, E::Hold(new)) => {
                // An operator pause outranks a tracking hold; a tracking hold replaces another.
                if matches!(cause, HoldCause::Operator) || cause.name() == new.name() {
                    Ok(None)
                } else {
                    Ok(self.go(t_s, S::Holding { cause: new }))
                }
            }
            (S::Holding { .. }, E::OperatorResume) => {
                self.resume_requested = true;
                Ok(None)
            }
            (S::Holding { cause }, E::TrackingOk) => {
                let may = if cause.auto_resumable() {
                    self.auto_resume || self.resume_requested
                } else {
                    self.resume_requested
                };
                if may {
                    self.resume_requested = false;
                    Ok(self.go(t_s, S::Writing))
                } else {
                    Ok(None)
                }
            }
            (S::Writing | S::Armed | S::Disarmed, E::TrackingOk) => Ok(None),
            (_, e) => Err(refuse(&e, &self.state)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn writing(auto: bool) -> Safety {
        let mut s = Safety::new(auto);
        s.handle(0.0, SafetyEvent::Arm).unwrap().unwrap();
        s.handle(0.0, SafetyEvent::Start).unwrap().unwrap();
        s
    }

    #[test]
    fn arm_then_start_then_complete() {
        let mut s = Safety::new(true);
        assert!(s.handle(0.0, SafetyEvent::Start).is_err(), "cannot start disarmed");
        s.handle(0.0, SafetyEvent::Arm).unwrap();
        let t = s.handle(1.0, SafetyEvent::Start).unwrap().unwrap();
        assert_eq!((t.from, t.to), (SafetyState::Armed, SafetyState::Writing));
        s.handle(2.0, SafetyEvent::Stop(StopCause::Completed)).unwrap();
        assert!(s.state().is_stopped());
        assert!(s.handle(3.0, SafetyEvent::Arm).is_err(), "stopped needs a new session");
    }

    #[test]
    fn tracking_hold_resumes_automatically_or_by_operator() {
        let mut s = writing(true);
        s.handle(1.0, SafetyEvent::Hold(HoldCause::TrackingLost { age_ms: 300.0 })).unwrap().unwrap();
        assert_eq!(s.state().name(), "holding");
        assert!(s.handle(1.1, SafetyEvent::TrackingOk).unwrap().is_some());
        assert_eq!(s.state(), &SafetyState::Writing);

        let mut s = writing(false);
        s.handle(1.0, SafetyEvent::Hold(HoldCause::BoardTooFast { speed_mm_s: 200.0, rate_deg_s: 0.0 }))
            .unwrap();
        assert!(s.handle(1.1, SafetyEvent::TrackingOk).unwrap().is_none(), "waits for the operator");
        s.handle(1.2, SafetyEvent::OperatorResume).unwrap();
        assert!(s.handle(1.3, SafetyEvent::TrackingOk).unwrap().is_some());
    }

    #[test]
    fn operator_pause_is_not_auto_resumed_and_faults_stop() {
        let mut s = writing(true);
        s.handle(1.0, SafetyEvent::Hold(HoldCause::Operator)).unwrap();
        assert!(s.handle(1.1, SafetyEvent::TrackingOk).unwrap().is_none());
        assert!(s.handle(1.1, SafetyEvent::Hold(HoldCause::TrackingLost { age_ms: 1.0 })).unwrap().is_none());
        let t = s.handle(2.0, SafetyEvent::Stop(StopCause::ArmFault("alarm".into()))).unwrap().unwrap();
        assert_eq!(t.to, SafetyState::Stopped { cause: StopCause::ArmFault("alarm".into()) });
        assert!(s.handle(2.0, SafetyEvent::Stop(StopCause::Abort)).unwrap().is_none(), "first cause kept");
    }
}
