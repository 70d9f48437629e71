//! The decision log: one record per decision of the extractor, in the order they were taken,
//! each with the rule that decided and a sentence for the operator.

use serde::{Deserialize, Serialize};

/// Pipeline stage of a decision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Glyph preparation: the skew estimate and the deskew.
    Prepare,
    /// Skeleton graph clean-up: junction merges, spur pruning, rings, corners.
    Skeleton,
    /// Basic-stroke tracing (§III-A).
    Trace,
    /// Joining basic strokes into strokes (§III-B).
    Connect,
    /// Writing direction of a stroke.
    Direction,
    /// Writing order.
    Order,
    /// Stroke ends refined (extended to the ink's tip, trimmed at junctions).
    Refine,
}

/// One decision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// Stage.
    pub stage: Stage,
    /// The rule that decided (stable identifier, e.g. `join_turn`, `hook_reversed`).
    pub rule: String,
    /// Basic strokes (`B<i>`), strokes (`S<i>`) or nodes (`N<i>`) involved.
    pub subjects: Vec<String>,
    /// Where it happened, input image px (x right, y down), if at a point.
    pub at_px: Option<[f64; 2]>,
    /// A distance that mattered, image px.
    pub distance_px: Option<f64>,
    /// An angle that mattered, degrees.
    pub angle_deg: Option<f64>,
    /// What happened, for the operator.
    pub text: String,
}

impl Decision {
    /// A decision with only stage, rule, subjects and text.
    pub fn new(stage: Stage, rule: &str, subjects: Vec<String>, text: String) -> Self {
        Self {
            stage,
            rule: rule.to_string(),
            subjects,
            at_px: None,
            distance_px: None,
            angle_deg: None,
            text,
        }
    }

    /// With a location.
    pub fn at(mut self, p: [f64; 2]) -> Self {
        self.at_px = Some(p);
        self
    }

    /// With a distance.
    pub fn distance(mut self, d: f64) -> Self {
        self.distance_px = Some(d);
        self
    }

    /// With an angle.
    pub fn angle(mut self, a: f64) -> Self {
        self.angle_deg = Some(a);
        self
    }
}
