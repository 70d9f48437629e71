//! Operator corrections as data: a list of edits applied in order on top of the automatic
//! strokes, saved as YAML and re-applied later. Undo/redo is replaying a prefix of the list
//! ([`EditList::apply_prefix`]). Stroke indices refer to the stroke list as it is when the edit
//! is applied (after the edits before it); points are input image px.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{BasicRef, Extraction, Stroke, dist};

/// One correction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Edit {
    /// Split stroke `stroke` at its point nearest `at_px` (image px) into two consecutive strokes.
    Split {
        /// Stroke index.
        stroke: usize,
        /// Split point, image px.
        at_px: [f64; 2],
    },
    /// Append stroke `second` to stroke `first` (the result takes `first`'s place).
    Merge {
        /// The stroke that is continued.
        first: usize,
        /// The stroke appended to it (removed from its place).
        second: usize,
    },
    /// Reverse the writing direction of a stroke.
    Reverse {
        /// Stroke index.
        stroke: usize,
    },
    /// Move a stroke to another place in the writing order.
    Move {
        /// Stroke index.
        stroke: usize,
        /// Its new index.
        to: usize,
    },
    /// Delete a stroke.
    Delete {
        /// Stroke index.
        stroke: usize,
    },
    /// Build a new stroke from basic strokes (each optionally reversed), inserted at `at`.
    /// Strokes that used any of these basic strokes are removed; their other basic strokes
    /// become strokes of their own, in place.
    Rejoin {
        /// The basic strokes, in writing order.
        parts: Vec<BasicRef>,
        /// Index of the new stroke (clamped to the end).
        at: usize,
    },
}

/// Why an edit cannot be applied.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EditError {
    /// A stroke index is out of range.
    #[error("edit {edit}: stroke {stroke} does not exist (there are {count})")]
    NoStroke {
        /// Edit index in the list.
        edit: usize,
        /// The bad index.
        stroke: usize,
        /// Strokes at that point.
        count: usize,
    },
    /// A basic stroke index is out of range.
    #[error("edit {edit}: basic stroke {basic} does not exist")]
    NoBasic {
        /// Edit index.
        edit: usize,
        /// The bad index.
        basic: usize,
    },
    /// A split would leave an empty piece.
    #[error("edit {edit}: splitting stroke {stroke} there leaves an empty piece")]
    EmptySplit {
        /// Edit index.
        edit: usize,
        /// Stroke.
        stroke: usize,
    },
    /// Merging a stroke with itself.
    #[error("edit {edit}: cannot merge stroke {stroke} with itself")]
    SelfMerge {
        /// Edit index.
        edit: usize,
        /// Stroke.
        stroke: usize,
    },
    /// The YAML file cannot be read or parsed.
    #[error("edits file {path}: {msg}")]
    File {
        /// File.
        path: String,
        /// What is wrong.
        msg: String,
    },
}

/// An ordered list of edits.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EditList {
    /// The edits, applied first to last.
    pub edits: Vec<Edit>,
}

impl EditList {
    /// Applies every edit to the extraction's strokes.
    pub fn apply(&self, ex: &Extraction) -> Result<Vec<Stroke>, EditError> {
        self.apply_prefix(ex, self.edits.len())
    }

    /// Applies the first `n` edits (undo = a shorter prefix, redo = a longer one).
    pub fn apply_prefix(&self, ex: &Extraction, n: usize) -> Result<Vec<Stroke>, EditError> {
        let mut s = ex.strokes.clone();
        for (k, e) in self.edits.iter().take(n).enumerate() {
            apply_one(&mut s, ex, e, k)?;
        }
        Ok(s)
    }

    /// Parses YAML.
    pub fn from_yaml(text: &str) -> Result<Self, serde_yaml::Error> {
        serde_yaml::from_str(text)
    }

    /// Serialises to YAML.
    pub fn to_yaml(&self) -> Result<String, serde_yaml::Error> {
        serde_yaml::to_string(self)
    }

    /// Loads a YAML edits file.
    pub fn load(path: &Path) -> Result<Self, EditError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| EditError::File { path: p.clone(), msg: e.to_string() })?;
        Self::from_yaml(&text).map_err(|e| EditError::File { path: p, msg: e.to_string() })
    }
}

fn check(s: &[Stroke], i: usize, edit: usize) -> Result<(), EditError> {
    if i >= s.len() { Err(EditError::NoStroke { edit, stroke: i, count: s.len() }) } else { Ok(()) }
}

fn edited(points_px: Vec<[f64; 2]>, width_px: Vec<f64>, basic: Vec<BasicRef>) -> Stroke {
    Stroke { points_px, width_px, basic, kind: "edited".into() }
}

fn from_basics(ex: &Extraction, parts: &[BasicRef]) -> Stroke {
    let mut p = Vec::new();
    let mut w = Vec::new();
    for r in parts {
        let b = &ex.basic_strokes[r.basic];
        let mut bp = b.points_px.clone();
        let mut bw = b.width_px.clone();
        if r.reversed {
            bp.reverse();
            bw.reverse();
        }
        for (q, v) in bp.into_iter().zip(bw) {
            if p.last().is_some_and(|&l: &[f64; 2]| dist(l, q) < 1e-9) {
                continue;
            }
            p.push(q);
            w.push(v);
        }
    }
    let (p, w) = if p.len() >= 2 { super::resample_step(&p, &w, 1.0) } else { (p, w) };
    edited(p, w, parts.to_vec())
}

fn apply_one(s: &mut Vec<Stroke>, ex: &Extraction, e: &Edit, k: usize) -> Result<(), EditError> {
    match e {
        Edit::Split { stroke, at_px } => {
            check(s, *stroke, k)?;
            let st = &s[*stroke];
            let i = st
                .points_px
                .iter()
                .enumerate()
                .min_by(|a, b| dist(*a.1, *at_px).total_cmp(&dist(*b.1, *at_px)))
                .map(|(i, _)| i)
                .unwrap_or(0);
            if i == 0 || i + 1 >= st.points_px.len() {
                return Err(EditError::EmptySplit { edit: k, stroke: *stroke });
            }
            let a = edited(st.points_px[..=i].to_vec(), st.width_px[..=i].to_vec(), Vec::new());
            let b = edited(st.points_px[i..].to_vec(), st.width_px[i..].to_vec(), Vec::new());
            s[*stroke] = a;
            s.insert(stroke + 1, b);
        }
        Edit::Merge { first, second } => {
            check(s, *first, k)?;
            check(s, *second, k)?;
            if first == second {
                return Err(EditError::SelfMerge { edit: k, stroke: *first });
            }
            let b = s[*second].clone();
            let a = &mut s[*first];
            a.points_px.extend(b.points_px);
            a.width_px.extend(b.width_px);
            a.basic.extend(b.basic);
            a.kind = "edited".into();
            s.remove(*second);
        }
        Edit::Reverse { stroke } => {
            check(s, *stroke, k)?;
            let st = &mut s[*stroke];
            st.points_px.reverse();
            st.width_px.reverse();
            st.basic.reverse();
            for r in &mut st.basic {
                r.reversed = !r.reversed;
            }
        }
        Edit::Move { stroke, to } => {
            check(s, *stroke, k)?;
            let st = s.remove(*stroke);
            let to = (*to).min(s.len());
            s.insert(to, st);
        }
        Edit::Delete { stroke } => {
            check(s, *stroke, k)?;
            s.remove(*stroke);
        }
        Edit::Rejoin { parts, at } => {
            for r in parts {
                if r.basic >= ex.basic_strokes.len() {
                    return Err(EditError::NoBasic { edit: k, basic: r.basic });
                }
            }
            let taken = |b: usize| parts.iter().any(|r| r.basic == b);
            let mut out = Vec::with_capacity(s.len() + 1);
            for st in s.drain(..) {
                if st.basic.iter().any(|r| taken(r.basic)) {
                    for r in st.basic.iter().filter(|r| !taken(r.basic)) {
                        out.push(from_basics(ex, std::slice::from_ref(r)));
                    }
                } else {
                    out.push(st);
                }
            }
            let at = (*at).min(out.len());
            out.insert(at, from_basics(ex, parts));
            *s = out;
        }
    }
    Ok(())
}
