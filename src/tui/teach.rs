//! The teaching state behind the Glyph, Strokes and Gains screens: the glyph and where it came
//! from, the extraction and its decision log, the operator's corrections (with undo/redo as a
//! replayed prefix), per-stroke DMP gains and their reproductions, and the teach file.

use std::path::{Path, PathBuf};

use image::DynamicImage;
use serde::{Deserialize, Serialize};

use super::action::{Action, Screen};
use super::screens::gains::GainsModel;
use super::screens::glyph::GlyphModel;
use super::screens::strokes::{Mark, StrokesModel};
use crate::dmp::demo::{BoardMapping, Demo};
use crate::dmp::skill::{Skill, StrokeSkill};
use crate::dmp::tune::{self, Reproduction};
use crate::profile::{DmpConfig, ExtractionConfig, Profile, ThresholdMode};
use crate::strokes::edit::{Edit, EditList};
use crate::strokes::{Extraction, Stroke};

/// Where the glyph came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The demo glyph embedded in the binary (中).
    Demo,
    /// An image file.
    Image(PathBuf),
    /// A character rendered from the reference data.
    Character(String),
}

impl Source {
    fn label(&self) -> String {
        match self {
            Source::Demo => "demo 中".into(),
            Source::Image(p) => p.display().to_string(),
            Source::Character(c) => format!("character {c}"),
        }
    }
}

/// The teach file: everything needed to redo a teaching session (YAML).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeachFile {
    /// Where the glyph came from.
    pub source: Source,
    /// Extraction parameters used.
    pub extraction: ExtractionConfig,
    /// Operator corrections, applied in order on top of the automatic result.
    pub edits: Vec<Edit>,
    /// DMP gains per final stroke (missing entries use the profile's).
    pub gains: Vec<DmpConfig>,
}

/// Which image the glyph screen shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GlyphView {
    /// The loaded image.
    Original,
    /// The binarized, cleaned glyph.
    Binary,
    /// The one-pixel skeleton.
    Skeleton,
}

/// One adjustable number of a screen: name, current value as text, and how to change it.
struct Param {
    name: &'static str,
    get: fn(&ExtractionConfig) -> String,
    change: fn(&mut ExtractionConfig, f64),
}

const EXTRACTION_PARAMS: &[Param] = &[
    Param {
        name: "threshold",
        get: |c| format!("{:?}", c.threshold).to_lowercase(),
        change: |c, d| {
            let all = [ThresholdMode::Otsu, ThresholdMode::Adaptive, ThresholdMode::Fixed];
            let i = all.iter().position(|m| *m == c.threshold).unwrap_or(0) as i64 + d.signum() as i64;
            c.threshold = all[i.rem_euclid(3) as usize];
        },
    },
    Param {
        name: "fixed_threshold",
        get: |c| c.fixed_threshold.to_string(),
        change: |c, d| c.fixed_threshold = (c.fixed_threshold as f64 + 8.0 * d).clamp(1.0, 254.0) as u8,
    },
    Param {
        name: "adaptive_window_px",
        get: |c| c.adaptive_window_px.to_string(),
        change: |c, d| {
            c.adaptive_window_px = (c.adaptive_window_px as f64 + 2.0 * d).clamp(3.0, 301.0) as u32
        },
    },
    Param {
        name: "adaptive_offset",
        get: |c| format!("{:.0}", c.adaptive_offset),
        change: |c, d| c.adaptive_offset = (c.adaptive_offset + d).clamp(-50.0, 50.0),
    },
    Param {
        name: "speck_area_px",
        get: |c| c.speck_area_px.to_string(),
        change: |c, d| c.speck_area_px = (c.speck_area_px as f64 + 2.0 * d).clamp(0.0, 500.0) as u32,
    },
    Param {
        name: "pinhole_area_px",
        get: |c| c.pinhole_area_px.to_string(),
        change: |c, d| c.pinhole_area_px = (c.pinhole_area_px as f64 + 2.0 * d).clamp(0.0, 500.0) as u32,
    },
    Param {
        name: "spur_length_ratio",
        get: |c| format!("{:.2}", c.spur_length_ratio),
        change: |c, d| c.spur_length_ratio = (c.spur_length_ratio + 0.1 * d).clamp(0.0, 10.0),
    },
    Param {
        name: "junction_merge_ratio",
        get: |c| format!("{:.2}", c.junction_merge_ratio),
        change: |c, d| c.junction_merge_ratio = (c.junction_merge_ratio + 0.1 * d).clamp(0.0, 10.0),
    },
    Param {
        name: "hook_ratio",
        get: |c| format!("{:.2}", c.hook_ratio),
        change: |c, d| c.hook_ratio = (c.hook_ratio + 0.05 * d).clamp(0.0, 1.0),
    },
    Param {
        name: "join_distance_ratio",
        get: |c| format!("{:.2}", c.join_distance_ratio),
        change: |c, d| c.join_distance_ratio = (c.join_distance_ratio + 0.1 * d).clamp(0.0, 10.0),
    },
    Param {
        name: "join_max_turn_deg",
        get: |c| format!("{:.0}", c.join_max_turn_deg),
        change: |c, d| c.join_max_turn_deg = (c.join_max_turn_deg + 5.0 * d).clamp(0.0, 180.0),
    },
    Param {
        name: "order_rules",
        get: |c| c.order_rules.to_string(),
        change: |c, _| c.order_rules = !c.order_rules,
    },
];

/// One adjustable DMP gain.
struct Gain {
    name: &'static str,
    get: fn(&DmpConfig) -> String,
    change: fn(&mut DmpConfig, f64),
}

const GAINS: &[Gain] = &[
    Gain {
        name: "alpha_y",
        get: |c| format!("{:.2}", c.alpha_y),
        change: |c, d| c.alpha_y = (c.alpha_y * 1.1f64.powf(d)).clamp(0.5, 500.0),
    },
    Gain {
        name: "beta_y",
        get: |c| format!("{:.3}", c.beta_y),
        change: |c, d| c.beta_y = (c.beta_y * 1.1f64.powf(d)).clamp(0.05, 200.0),
    },
    Gain {
        name: "alpha_x",
        get: |c| format!("{:.3}", c.alpha_x),
        change: |c, d| c.alpha_x = (c.alpha_x * 1.1f64.powf(d)).clamp(0.1, 50.0),
    },
    Gain {
        name: "basis_count",
        get: |c| c.basis_count.to_string(),
        change: |c, d| c.basis_count = (c.basis_count as f64 + 5.0 * d).clamp(2.0, 500.0) as usize,
    },
    Gain {
        name: "width_overlap",
        get: |c| format!("{:.2}", c.width_overlap),
        change: |c, d| c.width_overlap = (c.width_overlap + 0.05 * d).clamp(0.05, 0.95),
    },
    Gain {
        name: "writing_speed_mm_s",
        get: |c| format!("{:.0}", c.writing_speed_mm_s),
        change: |c, d| c.writing_speed_mm_s = (c.writing_speed_mm_s + 5.0 * d).clamp(5.0, 300.0),
    },
];

/// A fitted stroke for the gains screen.
struct Fitted {
    cfg: DmpConfig,
    demo: Demo,
    repro: Reproduction,
}

/// The teaching state.
pub struct Teach {
    source: Source,
    original: Option<DynamicImage>,
    params: ExtractionConfig,
    param_sel: usize,
    view: GlyphView,
    extraction: Option<Extraction>,
    extract_ms: f64,
    edits: Vec<Edit>,
    applied: usize,
    strokes: Vec<Stroke>,
    cursor: usize,
    point: usize,
    gains: Vec<DmpConfig>,
    gain_sel: usize,
    gain_stroke: usize,
    fits: Vec<Option<Fitted>>,
    message: Option<String>,
    teach_path: PathBuf,
    skill_path: PathBuf,
    /// Bumped whenever the glyph's images change (new glyph, re-extraction).
    revision: u64,
}

impl Teach {
    /// Empty teaching state with the profile's extraction parameters.
    pub fn new(profile: &Profile) -> Self {
        Self {
            source: Source::Demo,
            original: None,
            params: profile.extraction.clone(),
            param_sel: 0,
            view: GlyphView::Original,
            extraction: None,
            extract_ms: 0.0,
            edits: Vec::new(),
            applied: 0,
            strokes: Vec::new(),
            cursor: 0,
            point: 0,
            gains: Vec::new(),
            gain_sel: 0,
            gain_stroke: 0,
            fits: Vec::new(),
            message: None,
            teach_path: profile.session.record_dir.join("teach.yaml"),
            skill_path: profile.session.record_dir.join("skill.yaml"),
            revision: 0,
        }
    }

    /// The message for the status bar, once.
    pub fn take_message(&mut self) -> Option<String> {
        self.message.take()
    }

    /// Sets the status message.
    pub fn set_message(&mut self, m: String) {
        self.message = Some(m);
    }

    /// Number of final strokes (after corrections).
    pub fn stroke_count(&self) -> usize {
        self.strokes.len()
    }

    /// The final strokes (after corrections), image px.
    pub fn strokes(&self) -> &[Stroke] {
        &self.strokes
    }

    /// The current extraction, if a glyph is loaded.
    pub fn extraction(&self) -> Option<&Extraction> {
        self.extraction.as_ref()
    }

    /// Loads the embedded demo glyph (中).
    pub fn load_demo(&mut self, profile: &Profile) {
        let img = DynamicImage::ImageLuma8(crate::strokes::reference::demo_glyph());
        self.set_glyph(Source::Demo, img, profile);
    }

    /// Loads an image file.
    pub fn load_image(&mut self, path: PathBuf, profile: &Profile) {
        match crate::glyph::load_file(&path, self.params.max_pixels) {
            Ok(img) => self.set_glyph(Source::Image(path), img, profile),
            Err(e) => self.message = Some(format!("cannot open {}: {e}", path.display())),
        }
    }

    /// Renders a character from the reference data, else from an installed CJK font
    /// ([`crate::strokes::font::INSTALLED_CJK_FONTS`]).
    pub fn load_char(&mut self, text: &str, profile: &Profile) {
        let Some(ch) = text.chars().next() else {
            self.message = Some("no character typed".into());
            return;
        };
        let size = self.params.work_size_px;
        let from_data = find_data_dir().map(|dir| {
            crate::strokes::reference::load_char(&dir, ch)
                .map(|c| crate::strokes::reference::render_char(&c, size))
        });
        let img = match from_data {
            Some(Ok(img)) => img,
            other => match crate::strokes::font::render_installed(ch, size) {
                Some((img, _font)) => img,
                None => {
                    self.message = Some(match other {
                        Some(Err(e)) => format!("cannot render {ch}: {e}; no installed CJK font has it either"),
                        _ => "no reference data found (set SCRIBE_HANZI_DATA to the hanzi data folder) and no installed CJK font has it".into(),
                    });
                    return;
                }
            },
        };
        self.set_glyph(Source::Character(ch.to_string()), DynamicImage::ImageLuma8(img), profile)
    }

    fn set_glyph(&mut self, source: Source, img: DynamicImage, profile: &Profile) {
        self.source = source;
        self.original = Some(img);
        self.edits.clear();
        self.applied = 0;
        self.cursor = 0;
        self.reextract(profile);
    }

    /// Runs the extraction again with the current parameters and re-applies the corrections.
    fn reextract(&mut self, profile: &Profile) {
        let Some(img) = &self.original else { return };
        self.revision += 1;
        let t0 = std::time::Instant::now();
        match crate::strokes::extract_image(img, &self.params) {
            Ok(x) => {
                self.extract_ms = t0.elapsed().as_secs_f64() * 1e3;
                self.message = Some(format!(
                    "{}: {} strokes from {} basic strokes in {:6.1} ms",
                    self.source.label(),
                    x.strokes.len(),
                    x.basic_strokes.len(),
                    self.extract_ms
                ));
                self.extraction = Some(x);
                self.reapply(profile);
            }
            Err(e) => {
                self.message = Some(format!("extraction failed: {e}"));
                self.extraction = None;
                self.strokes.clear();
                self.fits.clear();
            }
        }
    }

    /// Applies the first `applied` edits to the extraction.
    fn reapply(&mut self, profile: &Profile) {
        let Some(x) = &self.extraction else { return };
        let list = EditList { edits: self.edits[..self.applied].to_vec() };
        match list.apply(x) {
            Ok(s) => self.strokes = s,
            Err(e) => {
                self.message = Some(format!("correction not applicable: {e}"));
                self.applied = self.applied.saturating_sub(1);
                self.edits.truncate(self.applied);
                let list = EditList { edits: self.edits.clone() };
                self.strokes = list.apply(x).unwrap_or_else(|_| x.strokes.clone());
            }
        }
        self.gains.resize(self.strokes.len(), profile.dmp.clone());
        self.fits = (0..self.strokes.len()).map(|_| None).collect();
        self.gain_stroke = self.gain_stroke.min(self.strokes.len().saturating_sub(1));
        let rows = self.row_count();
        self.cursor = self.cursor.min(rows.saturating_sub(1));
    }

    fn decisions_len(&self) -> usize {
        self.extraction.as_ref().map_or(0, |x| x.decisions.len())
    }

    fn row_count(&self) -> usize {
        self.decisions_len() + self.strokes.len()
    }

    /// The final stroke at the cursor, if the cursor is on one.
    pub fn selected_stroke(&self) -> Option<usize> {
        self.cursor.checked_sub(self.decisions_len()).filter(|i| *i < self.strokes.len())
    }

    /// Records a correction on top of the applied prefix (dropping any redo tail).
    fn edit(&mut self, e: Edit, profile: &Profile) {
        self.edits.truncate(self.applied);
        self.edits.push(e);
        self.applied += 1;
        self.reapply(profile);
    }

    /// Applies a screen action.
    pub fn apply(&mut self, screen: Screen, _pane: usize, action: Action, profile: &Profile) {
        match (screen, action) {
            (_, Action::Undo) => {
                if self.applied == 0 {
                    self.message = Some("nothing to undo".into());
                } else {
                    self.applied -= 1;
                    self.reapply(profile);
                    self.message = Some(format!(
                        "undone ({} of {} corrections applied)",
                        self.applied,
                        self.edits.len()
                    ));
                }
            }
            (_, Action::Redo) => {
                if self.applied >= self.edits.len() {
                    self.message = Some("nothing to redo".into());
                } else {
                    self.applied += 1;
                    self.reapply(profile);
                    self.message = Some(format!(
                        "redone ({} of {} corrections applied)",
                        self.applied,
                        self.edits.len()
                    ));
                }
            }
            (_, Action::SaveTeach) => self.save_teach(),
            (Screen::Glyph, Action::Up) => self.param_sel = self.param_sel.saturating_sub(1),
            (Screen::Glyph, Action::Down) => {
                self.param_sel = (self.param_sel + 1).min(EXTRACTION_PARAMS.len() - 1)
            }
            (Screen::Glyph, Action::Left | Action::Right) => {
                let d = if action == Action::Left { -1.0 } else { 1.0 };
                (EXTRACTION_PARAMS[self.param_sel].change)(&mut self.params, d);
                self.reextract(profile);
            }
            (Screen::Glyph, Action::CycleView) => {
                self.view = match self.view {
                    GlyphView::Original => GlyphView::Binary,
                    GlyphView::Binary => GlyphView::Skeleton,
                    GlyphView::Skeleton => GlyphView::Original,
                }
            }
            (Screen::Strokes, Action::Left | Action::Up) => {
                self.cursor = self.cursor.saturating_sub(1);
                self.point = 0;
            }
            (Screen::Strokes, Action::Right | Action::Down) => {
                self.cursor = (self.cursor + 1).min(self.row_count().saturating_sub(1));
                self.point = 0;
            }
            (Screen::Strokes, Action::FirstDecision) => self.cursor = 0,
            (Screen::Strokes, Action::LastDecision) => {
                self.cursor = self.decisions_len().min(self.row_count().saturating_sub(1))
            }
            (Screen::Strokes, Action::PointBack) => self.point = self.point.saturating_sub(self.point_step()),
            (Screen::Strokes, Action::PointForward) => {
                if let Some(i) = self.selected_stroke() {
                    let n = self.strokes[i].points_px.len();
                    self.point = (self.point + self.point_step()).min(n.saturating_sub(1));
                }
            }
            (
                Screen::Strokes,
                Action::Split
                | Action::Merge
                | Action::Reverse
                | Action::MoveEarlier
                | Action::MoveLater
                | Action::Delete,
            ) => self.correction(action, profile),
            (Screen::Strokes, Action::Rejoin) => self.rejoin(profile),
            (Screen::Strokes, Action::Pick([x, y])) => self.pick([x as f64, y as f64]),
            (Screen::Gains, Action::Up) => self.gain_sel = self.gain_sel.saturating_sub(1),
            (Screen::Gains, Action::Down) => self.gain_sel = (self.gain_sel + 1).min(GAINS.len() - 1),
            (Screen::Gains, Action::Left | Action::Right) => {
                if let Some(cfg) = self.gains.get_mut(self.gain_stroke) {
                    let d = if action == Action::Left { -1.0 } else { 1.0 };
                    (GAINS[self.gain_sel].change)(cfg, d);
                    self.fit_stroke(self.gain_stroke, profile);
                }
            }
            (Screen::Gains, Action::NextPane) if !self.strokes.is_empty() => {
                self.gain_stroke = (self.gain_stroke + 1) % self.strokes.len();
                self.fit_stroke(self.gain_stroke, profile);
            }
            (Screen::Gains, Action::FitAll) => {
                self.fit_all(profile);
                let worst = self.fits.iter().flatten().map(|f| f.repro.rmse_mm).fold(0.0, f64::max);
                self.message =
                    Some(format!("fitted {} strokes, worst RMSE {worst:.3} mm", self.strokes.len()));
            }
            (Screen::Gains, Action::SaveSkill) => match self.skill(profile) {
                Ok(skill) => {
                    let path = self.skill_path.clone();
                    let result =
                        ensure_parent(&path).and_then(|_| skill.save_yaml(&path).map_err(|e| e.to_string()));
                    self.message = Some(match result {
                        Ok(()) => format!("skill saved to {}", path.display()),
                        Err(e) => format!("cannot save skill: {e}"),
                    });
                }
                Err(e) => self.message = Some(format!("cannot build the skill: {e}")),
            },
            _ => {}
        }
    }

    /// Selects the final stroke nearest to `at_px` (image px) and puts the cursor point on its
    /// nearest point; a click farther than a tenth of the image size from every stroke selects
    /// nothing.
    fn pick(&mut self, at_px: [f64; 2]) {
        let Some(x) = &self.extraction else { return };
        let d2 = |p: &[f64; 2]| (p[0] - at_px[0]).powi(2) + (p[1] - at_px[1]).powi(2);
        let nearest = self
            .strokes
            .iter()
            .enumerate()
            .flat_map(|(i, s)| s.points_px.iter().enumerate().map(move |(j, p)| (i, j, d2(p))))
            .min_by(|a, b| a.2.total_cmp(&b.2));
        let reach = x.image_width.max(x.image_height) as f64 * 0.1;
        match nearest {
            Some((i, j, d)) if d.sqrt() <= reach => {
                self.cursor = x.decisions.len() + i;
                self.point = j;
                self.message = Some(format!(
                    "S{} selected, cursor point {} of {}",
                    i + 1,
                    j + 1,
                    self.strokes[i].points_px.len()
                ));
            }
            _ => {
                self.message = Some(format!("no stroke near ({:.0}, {:.0}) px", at_px[0], at_px[1]));
            }
        }
    }

    /// Which view the glyph screen shows.
    pub fn view(&self) -> GlyphView {
        self.view
    }

    /// Identity of the glyph screen's image: changes whenever the image shown does.
    pub fn picture_key(&self) -> (u64, GlyphView) {
        (self.revision, self.view)
    }

    /// The image of the current view, ink dark on white: the original as loaded, or the binary or
    /// skeleton image at work size (px of the work frame).
    pub fn view_image(&self) -> Option<DynamicImage> {
        match self.view {
            GlyphView::Original => self.original.clone(),
            GlyphView::Binary => self.extraction.as_ref()?.binary.clone().map(DynamicImage::ImageLuma8),
            GlyphView::Skeleton => self.extraction.as_ref()?.skeleton.clone().map(DynamicImage::ImageLuma8),
        }
    }

    fn point_step(&self) -> usize {
        2
    }

    fn correction(&mut self, action: Action, profile: &Profile) {
        let Some(i) = self.selected_stroke() else {
            self.message = Some("select a final stroke first (End jumps to the final strokes)".into());
            return;
        };
        let n = self.strokes.len();
        let e = match action {
            Action::Split => {
                let len = self.strokes[i].points_px.len();
                if self.point == 0 || self.point + 1 >= len {
                    self.message = Some("move the cursor point inside the stroke first (, and .)".into());
                    return;
                }
                Edit::Split { stroke: i, at_px: self.strokes[i].points_px[self.point] }
            }
            Action::Merge if i + 1 < n => Edit::Merge { first: i, second: i + 1 },
            Action::Merge => {
                self.message = Some("the last stroke has no next stroke to merge with".into());
                return;
            }
            Action::Reverse => Edit::Reverse { stroke: i },
            Action::MoveEarlier if i > 0 => Edit::Move { stroke: i, to: i - 1 },
            Action::MoveLater if i + 1 < n => Edit::Move { stroke: i, to: i + 1 },
            Action::Delete => Edit::Delete { stroke: i },
            _ => {
                self.message = Some("the stroke cannot move further".into());
                return;
            }
        };
        let label = format!("{e:?}");
        self.edit(e, profile);
        if let Action::MoveEarlier = action {
            self.cursor = self.cursor.saturating_sub(1);
        } else if let Action::MoveLater = action {
            self.cursor = (self.cursor + 1).min(self.row_count().saturating_sub(1));
        }
        self.message = Some(format!("correction: {label} ({} strokes)", self.strokes.len()));
    }

    /// Joins the basic strokes named by the decision at the cursor into one stroke, each oriented
    /// so that it continues from the end of the one before.
    fn rejoin(&mut self, profile: &Profile) {
        let Some(x) = &self.extraction else { return };
        let Some(d) = x.decisions.get(self.cursor) else {
            self.message = Some("put the cursor on a decision that names basic strokes (B…)".into());
            return;
        };
        let ids: Vec<usize> = d
            .subjects
            .iter()
            .filter_map(|s| s.strip_prefix('B').and_then(|n| n.parse().ok()))
            .filter(|b: &usize| *b < x.basic_strokes.len())
            .collect();
        if ids.len() < 2 {
            self.message = Some("this decision names fewer than two basic strokes".into());
            return;
        }
        let ends = |b: usize, rev: bool| {
            let p = &x.basic_strokes[b].points_px;
            let (a, z) = (p.first().copied().unwrap_or_default(), p.last().copied().unwrap_or_default());
            if rev { (z, a) } else { (a, z) }
        };
        let d2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
        // Orient the first part towards the second, then each next part away from the previous end.
        let (s1, e1) = ends(ids[1], false);
        let (a0, z0) = ends(ids[0], false);
        let first_rev = d2(a0, s1).min(d2(a0, e1)) < d2(z0, s1).min(d2(z0, e1));
        let mut parts = vec![crate::strokes::BasicRef { basic: ids[0], reversed: first_rev }];
        let mut tail = ends(ids[0], first_rev).1;
        for &b in &ids[1..] {
            let (a, z) = ends(b, false);
            let rev = d2(z, tail) < d2(a, tail);
            tail = ends(b, rev).1;
            parts.push(crate::strokes::BasicRef { basic: b, reversed: rev });
        }
        let at = self.strokes.iter().position(|s| s.basic.iter().any(|r| r.basic == ids[0])).unwrap_or(0);
        let label = ids.iter().map(|b| format!("B{b}")).collect::<Vec<_>>().join("+");
        self.edit(Edit::Rejoin { parts, at }, profile);
        self.message = Some(format!("rejoined {label} into one stroke ({} strokes)", self.strokes.len()));
    }

    fn save_teach(&mut self) {
        let file = TeachFile {
            source: self.source.clone(),
            extraction: self.params.clone(),
            edits: self.edits[..self.applied].to_vec(),
            gains: self.gains.clone(),
        };
        let path = self.teach_path.clone();
        let result = ensure_parent(&path)
            .and_then(|_| serde_yaml::to_string(&file).map_err(|e| e.to_string()))
            .and_then(|text| std::fs::write(&path, text).map_err(|e| e.to_string()));
        self.message = Some(match result {
            Ok(()) => format!("teach file saved to {}", path.display()),
            Err(e) => format!("cannot save the teach file: {e}"),
        });
    }

    /// Loads a teach file: its source, parameters, corrections and gains.
    pub fn load_teach(&mut self, path: &Path, profile: &Profile) -> Result<(), String> {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let file: TeachFile = serde_yaml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        self.params = file.extraction.clone();
        match &file.source {
            Source::Demo => self.load_demo(profile),
            Source::Image(p) => self.load_image(p.clone(), profile),
            Source::Character(c) => self.load_char(c, profile),
        }
        self.edits = file.edits;
        self.applied = self.edits.len();
        self.reapply(profile);
        for (i, g) in file.gains.into_iter().enumerate().take(self.gains.len()) {
            self.gains[i] = g;
        }
        self.teach_path = path.to_path_buf();
        self.message = Some(format!("teach file {} loaded: {} corrections", path.display(), self.applied));
        Ok(())
    }

    fn mapping(&self, profile: &Profile) -> Result<BoardMapping, String> {
        let x = self.extraction.as_ref().ok_or("no glyph loaded")?;
        BoardMapping::fit_glyph(x.bbox_px(), &profile.board).map_err(|e| e.to_string())
    }

    fn stroke_mm(&self, i: usize, m: &BoardMapping) -> (Vec<[f64; 2]>, Vec<f64>) {
        let s = &self.strokes[i];
        (
            s.points_px.iter().map(|p| m.to_board_mm(*p)).collect(),
            s.width_px.iter().map(|w| w * m.mm_per_px()).collect(),
        )
    }

    fn fit_stroke(&mut self, i: usize, profile: &Profile) {
        let Ok(m) = self.mapping(profile) else { return };
        if i >= self.strokes.len() {
            return;
        }
        let (path, widths) = self.stroke_mm(i, &m);
        let cfg = self.gains[i].clone();
        let widths = (widths.len() == path.len()).then_some(widths);
        match tune::refit_path(&path, widths.as_deref(), &cfg) {
            Ok((demo, repro)) => self.fits[i] = Some(Fitted { cfg, demo, repro }),
            Err(e) => {
                self.fits[i] = None;
                self.message = Some(format!("stroke {}: {e}", i + 1));
            }
        }
    }

    fn fit_all(&mut self, profile: &Profile) {
        for i in 0..self.strokes.len() {
            self.fit_stroke(i, profile);
        }
    }

    /// Fits any stroke not fitted yet (entering the gains screen).
    pub fn ensure_fitted(&mut self, profile: &Profile) {
        for i in 0..self.strokes.len() {
            let stale = self.fits[i].as_ref().is_none_or(|f| f.cfg != self.gains[i]);
            if stale {
                self.fit_stroke(i, profile);
            }
        }
    }

    /// The skill to write: every stroke fitted with its gains, in the corrected order.
    pub fn skill(&mut self, profile: &Profile) -> Result<Skill, String> {
        if self.strokes.is_empty() {
            return Err("no strokes".into());
        }
        self.ensure_fitted(profile);
        let mut strokes = Vec::with_capacity(self.strokes.len());
        for (i, f) in self.fits.iter().enumerate() {
            let f = f.as_ref().ok_or_else(|| format!("stroke {} could not be fitted", i + 1))?;
            strokes.push(StrokeSkill::fit(&f.demo, &f.cfg).map_err(|e| format!("stroke {}: {e}", i + 1))?);
        }
        let character = match &self.source {
            Source::Character(c) => Some(c.clone()),
            Source::Demo => Some("中".into()),
            Source::Image(_) => None,
        };
        Skill::from_stroke_skills(character, strokes, profile).map_err(|e| e.to_string())
    }

    /// The glyph screen's view model.
    pub fn glyph_model(&self) -> GlyphModel {
        let (w, h) = self.original.as_ref().map_or((1, 1), |i| (i.width().max(1), i.height().max(1)));
        let ink = match (self.view, &self.extraction, &self.original) {
            (GlyphView::Original, _, Some(img)) => dark_pixels(&crate::glyph::to_gray(img), None, 8000),
            (GlyphView::Binary, Some(x), _) => {
                x.binary.as_ref().map(|b| dark_pixels(b, Some(x), 8000)).unwrap_or_default()
            }
            (GlyphView::Skeleton, Some(x), _) => {
                x.skeleton.as_ref().map(|b| dark_pixels(b, Some(x), 8000)).unwrap_or_default()
            }
            _ => Vec::new(),
        };
        let mut summary = vec![format!("image {w}×{h} px")];
        if let Some(x) = &self.extraction {
            summary.push(format!(
                "{} basic strokes → {} strokes ({} after corrections)",
                x.basic_strokes.len(),
                x.strokes.len(),
                self.strokes.len()
            ));
            summary.push(format!("{} decisions, extracted in {:6.1} ms", x.decisions.len(), self.extract_ms));
        } else {
            summary.push("no strokes".into());
        }
        GlyphModel {
            source: self.source.label(),
            view_name: format!("{:?}", self.view).to_lowercase(),
            ink_px: ink,
            bounds: square_bounds(w as f64, h as f64),
            params: EXTRACTION_PARAMS.iter().map(|p| (p.name.to_string(), (p.get)(&self.params))).collect(),
            selected: self.param_sel,
            summary,
        }
    }

    /// The strokes screen's view model.
    pub fn strokes_model(&self) -> StrokesModel {
        let Some(x) = &self.extraction else { return StrokesModel::default() };
        // Sparse ink, so the highlighted strokes stand out.
        let ink = x.binary.as_ref().map(|b| dark_pixels(b, Some(x), 1500)).unwrap_or_default();
        let mut rows: Vec<String> = x
            .decisions
            .iter()
            .enumerate()
            .map(|(i, d)| format!("{:>3} {:<9} {}", i + 1, format!("{:?}", d.stage).to_lowercase(), d.text))
            .collect();
        for (i, s) in self.strokes.iter().enumerate() {
            rows.push(format!(
                "  S{} {} ({:.0} px, {} points)",
                i + 1,
                s.kind,
                s.length_px(),
                s.points_px.len()
            ));
        }
        let mut marks = Vec::new();
        let mut detail = Vec::new();
        let mut point_px = None;
        if let Some(i) = self.selected_stroke() {
            for (j, s) in self.strokes.iter().enumerate() {
                let color = if j == i { None } else { Some(j) };
                marks.push(Mark { points_px: s.points_px.clone(), label: Some(format!("{}", j + 1)), color });
            }
            let s = &self.strokes[i];
            point_px = s.points_px.get(self.point).copied();
            detail.push(format!("final stroke S{} of {}: {}", i + 1, self.strokes.len(), s.kind));
            detail.push(format!(
                "starts at ({:.0}, {:.0}) px, ends at ({:.0}, {:.0}) px",
                s.points_px.first().map_or(0.0, |p| p[0]),
                s.points_px.first().map_or(0.0, |p| p[1]),
                s.points_px.last().map_or(0.0, |p| p[0]),
                s.points_px.last().map_or(0.0, |p| p[1])
            ));
            detail.push(format!("cursor point {} of {}", self.point + 1, s.points_px.len()));
            detail.push("s split  m merge next  r reverse  K/J earlier/later  d delete  u undo".into());
        } else if let Some(d) = x.decisions.get(self.cursor) {
            for (k, subject) in d.subjects.iter().enumerate() {
                if let Some(b) = subject.strip_prefix('B').and_then(|n| n.parse::<usize>().ok())
                    && let Some(bs) = x.basic_strokes.get(b)
                {
                    let color = if k == 0 { None } else { Some(k) };
                    marks.push(Mark { points_px: bs.points_px.clone(), label: Some(subject.clone()), color });
                }
            }
            point_px = d.at_px;
            detail.push(format!("{:?} · rule {}", d.stage, d.rule));
            detail.push(d.text.to_string());
            let mut facts = Vec::new();
            if let Some(v) = d.distance_px {
                facts.push(format!("distance {v:.1} px"));
            }
            if let Some(v) = d.angle_deg {
                facts.push(format!("angle {v:.0}°"));
            }
            if !facts.is_empty() {
                detail.push(facts.join(", "));
            }
        }
        StrokesModel {
            ink_px: ink,
            bounds: square_bounds(x.image_width as f64, x.image_height as f64),
            rows,
            cursor: self.cursor,
            marks,
            point_px,
            detail,
            edits: self.edits[..self.applied].iter().map(|e| format!("{e:?}")).collect(),
        }
    }

    /// The gains screen's view model.
    pub fn gains_model(&self) -> GainsModel {
        let n = self.strokes.len();
        let i = self.gain_stroke.min(n.saturating_sub(1));
        let mut m = GainsModel { stroke: (i, n), selected: self.gain_sel, ..GainsModel::default() };
        if let Some(cfg) = self.gains.get(i) {
            m.params = GAINS.iter().map(|g| (g.name.to_string(), (g.get)(cfg))).collect();
        }
        if let Some(Some(f)) = self.fits.get(i) {
            let t0 = f.demo.t_s.first().copied().unwrap_or(0.0);
            m.demo = f.demo.t_s.iter().zip(&f.demo.y_mm).map(|(t, y)| [t - t0, y[0], y[1]]).collect();
            m.repro = f.repro.rollout.iter().map(|(t, y)| [t, y[0], y[1]]).collect();
            m.metrics = vec![
                format!("RMSE  {:8.4} mm", f.repro.rmse_mm),
                format!("max   {:8.4} mm", f.repro.max_mm),
                format!("end   {:8.4} mm", f.repro.end_mm),
                format!("time  {:8.3} s   {} basis", f.demo.duration_s(), f.cfg.basis_count),
            ];
        } else {
            m.metrics = vec!["not fitted (f fits all)".into()];
        }
        let mut prev_end: Option<[f64; 2]> = None;
        for f in self.fits.iter().flatten() {
            let path: Vec<[f64; 2]> = f.repro.rollout.iter().map(|(_, y)| [y[0], y[1]]).collect();
            if let (Some(a), Some(b)) = (prev_end, path.first()) {
                m.preview.push((vec![a, *b], false));
            }
            prev_end = path.last().copied();
            m.preview.push((path, true));
        }
        m
    }
}

fn ensure_parent(path: &Path) -> Result<(), String> {
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))
        }
        None => Ok(()),
    }
}

/// Square bounds around a `w`×`h` image, px.
fn square_bounds(w: f64, h: f64) -> [f64; 4] {
    let s = w.max(h);
    [(w - s) / 2.0, (h - s) / 2.0, (w + s) / 2.0, (h + s) / 2.0]
}

/// Dark pixels of a gray image (at most about `max`, evenly subsampled), mapped to input image px
/// through the extraction's work transform when given.
fn dark_pixels(img: &image::GrayImage, work: Option<&Extraction>, max: usize) -> Vec<(f64, f64)> {
    let dark = img.pixels().filter(|p| p.0[0] < 128).count();
    let stride = (dark / max.max(1)).max(1);
    let mut out = Vec::with_capacity(dark / stride + 1);
    let mut k = 0usize;
    for (x, y, p) in img.enumerate_pixels() {
        if p.0[0] < 128 {
            if k.is_multiple_of(stride) {
                let q = match work {
                    Some(ex) => ex.image_from_work.apply([x as f64, y as f64]),
                    None => [x as f64, y as f64],
                };
                out.push((q[0], q[1]));
            }
            k += 1;
        }
    }
    out
}

/// The reference data folder (`chars/<hex>.json`): `SCRIBE_HANZI_DATA`, else the shared data
/// beside the checkout (`../shared/data/hanzi`), else the test fixtures of the checkout.
pub fn find_data_dir() -> Option<PathBuf> {
    let mut candidates: Vec<PathBuf> = Vec::new();
    if let Some(p) = std::env::var_os("SCRIBE_HANZI_DATA") {
        candidates.push(PathBuf::from(p));
    }
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    candidates.push(PathBuf::from("../shared/data/hanzi"));
    candidates.push(manifest.join("../shared/data/hanzi"));
    candidates.push(manifest.join("tests/fixtures/hanzi"));
    candidates.into_iter().find(|p| p.join("chars").is_dir())
}
