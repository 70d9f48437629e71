//! A character's writing skill: one DMP per stroke in writing order (board mm) and the pen-up
//! transitions between them (lift, travel, lower), with the gains used. Saved as YAML; floats are
//! written in shortest round-trip form, so save → load is bit-exact.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::DmpError;
use super::demo::{BoardMapping, Demo};
use super::fit::Dmp;
use crate::profile::{DmpConfig, Profile};

/// One stroke: its DMP (demo frame = board mm) and the demo path it was fitted to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrokeSkill {
    /// The stroke's DMP.
    pub dmp: Dmp,
    /// The demo path, board mm (the timed demo's samples, for plots and error checks).
    pub demo_path_mm: Vec<[f64; 2]>,
    /// Writing time of the stroke, s.
    pub duration_s: f64,
}

/// A pen-up move from the end of stroke `i` to the start of stroke `i + 1` (board mm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transition {
    /// Where the pen lifts: the end of the previous stroke, board mm.
    pub from_mm: [f64; 2],
    /// Where the pen lowers: the start of the next stroke, board mm.
    pub to_mm: [f64; 2],
    /// Pen-up height above the board, mm.
    pub lift_height_mm: f64,
    /// Time to lift (and again to lower) the pen, s.
    pub lift_time_s: f64,
    /// Time of the travel at lift height, s (distance / `pen.travel_speed_mm_s`).
    pub travel_time_s: f64,
    /// Total: lift + travel + lower, s.
    pub duration_s: f64,
}

/// A character: strokes in writing order, transitions between them, and the gains they were fitted with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Skill {
    /// The character, when known.
    pub character: Option<String>,
    /// Strokes in writing order.
    pub strokes: Vec<StrokeSkill>,
    /// `strokes.len() − 1` pen-up moves.
    pub transitions: Vec<Transition>,
    /// The DMP settings used.
    pub gains: DmpConfig,
}

impl Skill {
    /// Builds a skill from pixel strokes (image px, writing order and direction), their widths
    /// (px per point; an empty slice or an empty inner vector means none), and the glyph box in
    /// image px ([x0, y0, x1, y1]), using the profile's board, DMP and pen settings.
    pub fn from_strokes_px(
        strokes: &[Vec<[f64; 2]>],
        widths: &[Vec<f64>],
        image_bbox: [f64; 4],
        profile: &Profile,
    ) -> Result<Skill, DmpError> {
        if strokes.is_empty() {
            return Err(DmpError::Empty);
        }
        let mapping = BoardMapping::fit_glyph(image_bbox, &profile.board)?;
        let mut out = Vec::with_capacity(strokes.len());
        for (index, pts) in strokes.iter().enumerate() {
            let wrap = |e| DmpError::Stroke { index, source: Box::new(e) };
            let mm: Vec<[f64; 2]> = pts.iter().map(|p| mapping.to_board_mm(*p)).collect();
            let w_mm: Option<Vec<f64>> = widths
                .get(index)
                .filter(|w| !w.is_empty())
                .map(|w| w.iter().map(|v| v * mapping.mm_per_px()).collect());
            let demo = Demo::from_path_mm(&mm, w_mm.as_deref(), &profile.dmp).map_err(wrap)?;
            out.push(StrokeSkill::fit(&demo, &profile.dmp).map_err(wrap)?);
        }
        Self::from_stroke_skills(None, out, profile)
    }

    /// Assembles a skill from fitted strokes, computing the transitions from the pen settings.
    pub fn from_stroke_skills(
        character: Option<String>,
        strokes: Vec<StrokeSkill>,
        profile: &Profile,
    ) -> Result<Skill, DmpError> {
        let pen = &profile.pen;
        if !(pen.travel_speed_mm_s.is_finite() && pen.travel_speed_mm_s > 0.0) {
            return Err(DmpError::Config(format!(
                "pen.travel_speed_mm_s must be > 0, got {}",
                pen.travel_speed_mm_s
            )));
        }
        let transitions = strokes
            .windows(2)
            .map(|w| {
                let from = w[0].end_mm();
                let to = w[1].start_mm();
                let d = ((to[0] - from[0]).powi(2) + (to[1] - from[1]).powi(2)).sqrt();
                let travel = d / pen.travel_speed_mm_s;
                Transition {
                    from_mm: from,
                    to_mm: to,
                    lift_height_mm: pen.lift_height_mm,
                    lift_time_s: pen.lift_time_s,
                    travel_time_s: travel,
                    duration_s: 2.0 * pen.lift_time_s + travel,
                }
            })
            .collect();
        Ok(Skill { character, strokes, transitions, gains: profile.dmp.clone() })
    }

    /// Total time: strokes + transitions, s.
    pub fn duration_s(&self) -> f64 {
        self.strokes.iter().map(|s| s.duration_s).sum::<f64>()
            + self.transitions.iter().map(|t| t.duration_s).sum::<f64>()
    }

    /// Writes the skill as YAML.
    pub fn save_yaml(&self, path: &Path) -> Result<(), DmpError> {
        let name = path.display().to_string();
        let text =
            serde_yaml::to_string(self).map_err(|source| DmpError::Yaml { path: name.clone(), source })?;
        std::fs::write(path, text).map_err(|source| DmpError::Io { path: name, source })
    }

    /// Reads a skill from YAML and checks every stroke's DMP.
    pub fn load_yaml(path: &Path) -> Result<Skill, DmpError> {
        let name = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|source| DmpError::Io { path: name.clone(), source })?;
        let skill: Skill =
            serde_yaml::from_str(&text).map_err(|source| DmpError::Yaml { path: name, source })?;
        for (index, s) in skill.strokes.iter().enumerate() {
            s.dmp.validate().map_err(|e| DmpError::Stroke { index, source: Box::new(e) })?;
            if s.dmp.dim != 2 {
                return Err(DmpError::Stroke {
                    index,
                    source: Box::new(DmpError::Dimension {
                        what: "stroke DMP".into(),
                        expected: 2,
                        got: s.dmp.dim,
                    }),
                });
            }
        }
        Ok(skill)
    }
}

impl StrokeSkill {
    /// Fits one stroke's DMP to its demo (2-D, board mm).
    pub fn fit(demo: &Demo, cfg: &DmpConfig) -> Result<StrokeSkill, DmpError> {
        if demo.dim() != 2 {
            return Err(DmpError::Dimension { what: "stroke demo".into(), expected: 2, got: demo.dim() });
        }
        let dmp = Dmp::fit(demo, cfg)?;
        let demo_path_mm = demo.y_mm.iter().map(|y| [y[0], y[1]]).collect();
        Ok(StrokeSkill { duration_s: dmp.duration_s(), dmp, demo_path_mm })
    }

    /// Reproduction errors (RMSE, max, end; mm) of the DMP against `demo_path_mm`, whose samples
    /// are equally spaced in time over `duration_s` (as built by [`Demo::from_path_mm`]).
    pub fn reproduction_errors(&self) -> Result<(f64, f64, f64), DmpError> {
        let n = self.demo_path_mm.len();
        if self.dmp.dim != 2 {
            return Err(DmpError::Dimension { what: "stroke DMP".into(), expected: 2, got: self.dmp.dim });
        }
        if n < 2 {
            return Err(DmpError::ZeroDuration);
        }
        let times: Vec<f64> = (0..n).map(|k| self.duration_s * k as f64 / (n - 1) as f64).collect();
        let rollout = self.dmp.rollout_at(&times, &super::Frame::identity(self.dmp.dim))?;
        let (mut sum, mut max, mut last) = (0.0, 0.0f64, 0.0);
        for (k, p) in self.demo_path_mm.iter().enumerate() {
            let q = rollout.point(k);
            let e = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
            sum += e * e;
            max = max.max(e);
            last = e;
        }
        Ok(((sum / n as f64).sqrt(), max, last))
    }

    /// Length of the demo path, mm.
    pub fn length_mm(&self) -> f64 {
        self.demo_path_mm
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .sum()
    }

    /// Stroke start, board mm.
    pub fn start_mm(&self) -> [f64; 2] {
        first_two(&self.dmp.start_mm)
    }

    /// Stroke end (the goal), board mm.
    pub fn end_mm(&self) -> [f64; 2] {
        first_two(&self.dmp.goal_mm)
    }
}

/// The first two coordinates (NaN where missing; a loaded skill is checked to be 2-D).
fn first_two(v: &[f64]) -> [f64; 2] {
    [v.first().copied().unwrap_or(f64::NAN), v.get(1).copied().unwrap_or(f64::NAN)]
}
