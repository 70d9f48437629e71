//! The decision log: one record per decision of the extractor, in the order they were taken,
//! each with the rule that decided and a sentence for the operator.
//!
//! The sentence is written when it is first read ([`Text`]): the extractor records the values
//! it decided on, and the console or the `--json` output formats them on demand, so an
//! extraction whose log nobody reads does not pay for formatting it.

use std::fmt;
use std::sync::OnceLock;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Writes a decision's sentence when it is first read.
type Writer = Box<dyn Fn() -> String + Send + Sync>;

/// A decision's sentence for the operator, formatted on first use (then kept). Reads as a `str`
/// (`Deref`, `Display`); serialises as a JSON string; equal when the sentences are.
pub struct Text {
    /// The sentence, once written.
    text: OnceLock<String>,
    /// Writes it (`None` when it was given as a string).
    write: Option<Writer>,
}

impl Text {
    /// A sentence written by `write` when it is first read. `write` must give the same sentence
    /// every time (it captures the values by copy).
    pub fn lazy(write: impl Fn() -> String + Send + Sync + 'static) -> Self {
        Self { text: OnceLock::new(), write: Some(Box::new(write)) }
    }

    /// The sentence (written now if it was not yet).
    pub fn as_str(&self) -> &str {
        self.text.get_or_init(|| self.write.as_ref().map(|w| w()).unwrap_or_default())
    }
}

/// `Text::lazy(move || format!(...))`: a decision sentence formatted when it is first read.
/// Takes the arguments of `format!`; the values it names are captured by copy (or moved).
#[macro_export]
macro_rules! lazy_text {
    ($($arg:tt)*) => {
        $crate::strokes::decision::Text::lazy(move || format!($($arg)*))
    };
}

impl From<String> for Text {
    fn from(s: String) -> Self {
        let text = OnceLock::new();
        let _ = text.set(s);
        Self { text, write: None }
    }
}

impl From<&str> for Text {
    fn from(s: &str) -> Self {
        Self::from(s.to_string())
    }
}

impl std::ops::Deref for Text {
    type Target = str;

    fn deref(&self) -> &str {
        self.as_str()
    }
}

impl AsRef<str> for Text {
    fn as_ref(&self) -> &str {
        self.as_str()
    }
}

impl Clone for Text {
    fn clone(&self) -> Self {
        Self::from(self.as_str().to_string())
    }
}

impl PartialEq for Text {
    fn eq(&self, other: &Self) -> bool {
        self.as_str() == other.as_str()
    }
}

impl PartialEq<str> for Text {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<&str> for Text {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl fmt::Debug for Text {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl fmt::Display for Text {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for Text {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d).map(Self::from)
    }
}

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
    /// A distance that mattered: image px for the later stages; the skeleton stage's rules
    /// (spurs, junction merges, necks) give theirs in work px, as their sentences do.
    pub distance_px: Option<f64>,
    /// An angle that mattered, degrees.
    pub angle_deg: Option<f64>,
    /// What happened, for the operator (formatted when first read).
    pub text: Text,
}

impl Decision {
    /// A decision with only stage, rule, subjects and text (a `String`, or a [`Text`] written
    /// on demand, e.g. by [`lazy_text!`](crate::lazy_text)).
    pub fn new(stage: Stage, rule: &str, subjects: Vec<String>, text: impl Into<Text>) -> Self {
        Self {
            stage,
            rule: rule.to_string(),
            subjects,
            at_px: None,
            distance_px: None,
            angle_deg: None,
            text: text.into(),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lazy_sentence_reads_and_serialises_as_the_string_it_writes() {
        let (n, turn) = (7usize, 42.25f64);
        let lazy = Decision::new(
            Stage::Connect,
            "join_turn",
            vec!["B1".into()],
            lazy_text!("N{n} turns {turn:.1}°"),
        );
        let eager =
            Decision::new(Stage::Connect, "join_turn", vec!["B1".into()], format!("N{n} turns {turn:.1}°"));
        assert_eq!(lazy.text.as_str(), "N7 turns 42.2°");
        assert_eq!(lazy, eager);
        assert_eq!(lazy.clone(), eager);
        assert_eq!(format!("{}", lazy.text), "N7 turns 42.2°");
        assert_eq!(format!("{:?}", lazy.text), format!("{:?}", eager.text));
        let json = serde_json::to_string(&lazy).unwrap();
        assert_eq!(json, serde_json::to_string(&eager).unwrap());
        let back: Decision = serde_json::from_str(&json).unwrap();
        assert_eq!(back, lazy);
        assert!(lazy.text.contains("42.2"));
    }
}
