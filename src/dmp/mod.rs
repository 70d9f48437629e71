//! Discrete dynamic movement primitives with frame-independent generalisation (paper §II),
//! stroke demos in board mm, and skills (a character's strokes and pen-up moves).
//!
//! The transformation system (per axis, τ the demo duration in s):
//! τ·v̇ = α_y(β_y(g − y) − v) + f, τ·ẏ = v, τ·ẋ = −α_x·x, with the forcing term in the
//! frame-independent form f = s·R·f0(x), f0(x) = x·Σψ_i w_i / Σψ_i (a D-vector, weights learned
//! in the demo frame). The paper's eq. (6) writes τÿ; we use the τv̇ form for both (they agree only
//! for τ = 1, see dmp-notes §2). A [`Frame`] holds s·R and t; the `classic` per-axis x·(g − y0)
//! scaling is a [`Frame`] with a diagonal linear part, built by [`Frame::classic`].
//!
//! Units: positions mm, time s. The demo frame of a board stroke is the `board` frame (mm).
//!
//! Modules: [`basis`] (Gaussian basis over the phase), [`fit`] (batch ridge least squares),
//! [`integrate`] (state, RK4/Euler stepping with sub-steps, rollouts), [`frame`] (s, R, t),
//! [`demo`] (pixel stroke → timed demo in board mm), [`skill`] (a character's strokes + pen-up
//! transitions, YAML), [`tune`] (fast refit and reproduction errors for the console).

// Index loops mirror the equations (axes d, basis i, samples k) more clearly than iterators.
#![allow(clippy::needless_range_loop)]

pub mod basis;
pub mod demo;
pub mod fit;
pub mod frame;
pub mod integrate;
pub mod skill;
pub mod tune;

pub use demo::{BoardMapping, Demo};
pub use fit::Dmp;
pub use frame::{ForcingForm, Frame};
pub use integrate::{DmpState, Rollout};
pub use skill::{Skill, StrokeSkill, Transition};

/// Why a DMP, demo, frame or skill could not be built or used.
#[derive(Debug, thiserror::Error)]
pub enum DmpError {
    /// The demo or stroke has no samples.
    #[error("empty demo: no samples")]
    Empty,
    /// The demo spans no time (a single sample, or all timestamps equal).
    #[error("demo duration is zero (first and last timestamp equal)")]
    ZeroDuration,
    /// A value that must be finite is NaN or infinite.
    #[error("{what} is not finite (NaN or infinite)")]
    NonFinite {
        /// What held the bad value.
        what: String,
    },
    /// Timestamps must increase strictly.
    #[error("demo timestamps must increase strictly (sample {index})")]
    NonIncreasingTime {
        /// Index of the first sample whose time is not after its predecessor's.
        index: usize,
    },
    /// Two things that must have the same dimension do not.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    Dimension {
        /// What was checked.
        what: String,
        /// Expected dimension.
        expected: usize,
        /// Dimension found.
        got: usize,
    },
    /// A gain or setting is out of range.
    #[error("invalid DMP setting: {0}")]
    Config(String),
    /// The classic per-axis x·(g − y0) form divides by zero on this axis (start ≈ goal).
    #[error(
        "classic DMP scaling is undefined: demo start and goal coincide on axis {axis} \
         (|g0 − y0| = {span_mm:e} mm); use the frame-independent form"
    )]
    DegenerateClassic {
        /// Axis index.
        axis: usize,
        /// |goal − start| of the demo on that axis, mm.
        span_mm: f64,
    },
    /// A step call with an unusable time step.
    #[error("invalid DMP step: {0}")]
    Step(String),
    /// The fit's normal equations could not be solved.
    #[error("DMP fit failed: the normal equations are singular")]
    Singular,
    /// The glyph box cannot be mapped onto the writing box.
    #[error("cannot map the glyph onto the board: {0}")]
    Mapping(String),
    /// One stroke of a character failed.
    #[error("stroke {index}: {source}")]
    Stroke {
        /// Zero-based stroke index in writing order.
        index: usize,
        /// What went wrong.
        #[source]
        source: Box<DmpError>,
    },
    /// Reading or writing a skill file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A skill file is not valid YAML for a skill.
    #[error("{path}: {source}")]
    Yaml {
        /// The file.
        path: String,
        /// The parse or serialise error.
        #[source]
        source: serde_yaml::Error,
    },
}

/// Checks that every value is finite; `what` names the container in the error.
pub(crate) fn check_finite(values: &[f64], what: &str) -> Result<(), DmpError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(DmpError::NonFinite { what: what.to_string() })
    }
}
