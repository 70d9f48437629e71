//! The writing plan of a skill: approach above the first stroke, pen down, stroke, lift,
//! travel, pen down, …, lift, retract.
//!
//! Every point is in **board** coordinates (mm): x, y on the surface and z into the board, so a
//! pen height `h` above the surface is z = −h and writing presses the tip to z = +depth. The
//! plan is followed relative to the current board pose, so the pen follows a tilted or moving
//! board. Pen-up moves are straight lines with minimum-jerk timing; strokes are run by their DMP
//! (see `session::control`).

use serde::{Deserialize, Serialize};

use crate::dmp::Skill;
use crate::profile::PenConfig;

/// Why a plan cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The skill has no stroke.
    #[error("the skill has no stroke to write")]
    NoStrokes,
    /// A pen setting or a point is unusable.
    #[error("cannot plan: {0}")]
    Invalid(String),
}

/// What a segment of the plan does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum SegmentKind {
    /// From where the pen is to `approach_height_mm` above the first stroke's start, then down to lift height.
    Approach,
    /// Lowering the pen onto the board at the start of a stroke.
    Lower {
        /// Stroke index.
        stroke: usize,
    },
    /// Writing a stroke (its DMP runs).
    Stroke {
        /// Stroke index.
        stroke: usize,
    },
    /// Lifting the pen at the end of a stroke.
    Lift {
        /// Stroke index.
        stroke: usize,
    },
    /// Pen-up travel to the start of the next stroke.
    Travel {
        /// Index of the stroke travelled to.
        to_stroke: usize,
    },
    /// Up to the approach height above the last stroke's end.
    Retract,
}

impl SegmentKind {
    /// The stroke this segment belongs to (lower, write, lift), if any.
    pub fn stroke(&self) -> Option<usize> {
        match *self {
            SegmentKind::Lower { stroke } | SegmentKind::Stroke { stroke } | SegmentKind::Lift { stroke } => {
                Some(stroke)
            }
            _ => None,
        }
    }
}

/// One segment: a min-jerk line `from → to` in board mm over `duration_s`, or a stroke.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// What it does.
    pub kind: SegmentKind,
    /// Start point, board mm (z = −height above the surface).
    pub from_board_mm: [f64; 3],
    /// End point, board mm.
    pub to_board_mm: [f64; 3],
    /// Duration, s (for a stroke: the DMP's duration).
    pub duration_s: f64,
}

/// Minimum-jerk progress 10τ³ − 15τ⁴ + 6τ⁵ for τ in [0, 1].
pub fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

impl Segment {
    /// The point at `t_s` into a line segment (min-jerk), board mm.
    pub fn line_point(&self, t_s: f64) -> [f64; 3] {
        let s = if self.duration_s > 0.0 { min_jerk(t_s / self.duration_s) } else { 1.0 };
        let [a, b] = [self.from_board_mm, self.to_board_mm];
        [a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s, a[2] + (b[2] - a[2]) * s]
    }
}

/// The plan: the segments in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Segments in order.
    pub segments: Vec<Segment>,
    /// Pen tip depth below the surface while writing, mm (z of stroke points).
    pub write_z_mm: f64,
    /// Pen-up height above the surface, mm.
    pub lift_height_mm: f64,
    /// Time to lower or lift the pen, s.
    pub lift_time_s: f64,
}

/// Duration of a min-jerk line of length `d_mm` whose peak speed (1.875 × mean) is `speed_mm_s`.
fn line_duration(d_mm: f64, speed_mm_s: f64) -> f64 {
    (1.875 * d_mm / speed_mm_s).max(0.05)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Plan {
    /// Plans the skill from the pen's current position `start_board_mm` (board mm).
    pub fn new(skill: &Skill, pen: &PenConfig, start_board_mm: [f64; 3]) -> Result<Plan, PlanError> {
        if skill.strokes.is_empty() {
            return Err(PlanError::NoStrokes);
        }
        for (name, v) in [
            ("pen.approach_speed_mm_s", pen.approach_speed_mm_s),
            ("pen.travel_speed_mm_s", pen.travel_speed_mm_s),
            ("pen.lift_time_s", pen.lift_time_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PlanError::Invalid(format!("{name} must be > 0, got {v}")));
            }
        }
        if start_board_mm.iter().any(|v| !v.is_finite()) {
            return Err(PlanError::Invalid("the pen's start position is not finite".into()));
        }
        let down = pen.pen_down_depth_mm;
        let up = -pen.lift_height_mm;
        let high = -pen.approach_height_mm.max(pen.lift_height_mm);
        let mut segs = Vec::new();
        let first = skill.strokes[0].start_mm();
        let above_first = [first[0], first[1], high];
        let d = dist(start_board_mm, above_first);
        segs.push(Segment {
            kind: SegmentKind::Approach,
            from_board_mm: start_board_mm,
            to_board_mm: above_first,
            duration_s: line_duration(d, pen.approach_speed_mm_s),
        });
        let at_lift = [first[0], first[1], up];
        segs.push(Segment {
            kind: SegmentKind::Approach,
            from_board_mm: above_first,
            to_board_mm: at_lift,
            duration_s: line_duration(dist(above_first, at_lift), pen.approach_speed_mm_s),
        });
        for (i, s) in skill.strokes.iter().enumerate() {
            let a = s.start_mm();
            let b = s.end_mm();
            if i > 0 {
                let prev = skill.strokes[i - 1].end_mm();
                let from = [prev[0], prev[1], up];
                let to = [a[0], a[1], up];
                segs.push(Segment {
                    kind: SegmentKind::Travel { to_stroke: i },
                    from_board_mm: from,
                    to_board_mm: to,
                    duration_s: line_duration(dist(from, to), pen.travel_speed_mm_s),
                });
            }
            segs.push(Segment {
                kind: SegmentKind::Lower { stroke: i },
                from_board_mm: [a[0], a[1], up],
                to_board_mm: [a[0], a[1], down],
                duration_s: pen.lift_time_s,
            });
            segs.push(Segment {
                kind: SegmentKind::Stroke { stroke: i },
                from_board_mm: [a[0], a[1], down],
                to_board_mm: [b[0], b[1], down],
                duration_s: s.duration_s,
            });
            segs.push(Segment {
                kind: SegmentKind::Lift { stroke: i },
                from_board_mm: [b[0], b[1], down],
                to_board_mm: [b[0], b[1], up],
                duration_s: pen.lift_time_s,
            });
        }
        let last = skill.strokes[skill.strokes.len() - 1].end_mm();
        let from = [last[0], last[1], up];
        let to = [last[0], last[1], high];
        segs.push(Segment {
            kind: SegmentKind::Retract,
            from_board_mm: from,
            to_board_mm: to,
            duration_s: line_duration(dist(from, to), pen.approach_speed_mm_s),
        });
        Ok(Plan {
            segments: segs,
            write_z_mm: down,
            lift_height_mm: pen.lift_height_mm,
            lift_time_s: pen.lift_time_s,
        })
    }

    /// Nominal duration without holds, s.
    pub fn duration_s(&self) -> f64 {
        self.segments.iter().map(|s| s.duration_s).sum()
    }

    /// Number of strokes.
    pub fn stroke_count(&self) -> usize {
        self.segments.iter().filter(|s| matches!(s.kind, SegmentKind::Stroke { .. })).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::Profile;

    pub(crate) fn two_stroke_skill() -> Skill {
        let p = Profile::default();
        let strokes = vec![vec![[0.0, 0.0], [100.0, 0.0]], vec![[50.0, -20.0], [50.0, 80.0]]];
        Skill::from_strokes_px(&strokes, &[], [0.0, -20.0, 100.0, 80.0], &p).unwrap()
    }

    #[test]
    fn plan_goes_approach_lower_stroke_lift_travel_retract() {
        let p = Profile::default();
        let skill = two_stroke_skill();
        let plan = Plan::new(&skill, &p.pen, [0.0, 0.0, -100.0]).unwrap();
        let kinds: Vec<_> = plan.segments.iter().map(|s| s.kind).collect();
        use SegmentKind::*;
        assert_eq!(
            kinds,
            vec![
                Approach,
                Approach,
                Lower { stroke: 0 },
                Stroke { stroke: 0 },
                Lift { stroke: 0 },
                Travel { to_stroke: 1 },
                Lower { stroke: 1 },
                Stroke { stroke: 1 },
                Lift { stroke: 1 },
                Retract
            ]
        );
        // Continuity: each segment starts where the previous ended.
        for w in plan.segments.windows(2) {
            assert!(dist(w[0].to_board_mm, w[1].from_board_mm) < 1e-9, "{w:?}");
        }
        // Heights: writing presses in (z > 0), travel is lifted (z < 0).
        assert_eq!(plan.segments[3].from_board_mm[2], p.pen.pen_down_depth_mm);
        assert_eq!(plan.segments[5].from_board_mm[2], -p.pen.lift_height_mm);
        assert_eq!(plan.segments[9].to_board_mm[2], -p.pen.approach_height_mm);
        // Travel speed: peak of the min-jerk profile at the profile's speed.
        let t = &plan.segments[5];
        let peak = 1.875 * dist(t.from_board_mm, t.to_board_mm) / t.duration_s;
        assert!((peak - p.pen.travel_speed_mm_s).abs() < 1e-9);
    }

    #[test]
    fn bad_pen_settings_are_errors() {
        let mut p = Profile::default();
        p.pen.travel_speed_mm_s = 0.0;
        assert!(Plan::new(&two_stroke_skill(), &p.pen, [0.0; 3]).is_err());
        let p = Profile::default();
        assert!(Plan::new(&two_stroke_skill(), &p.pen, [f64::NAN, 0.0, 0.0]).is_err());
    }
}
