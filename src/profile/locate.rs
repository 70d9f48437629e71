//! Finding where a key path sits in the YAML text, for error messages.

use std::collections::HashMap;

use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::Marker;

/// Renders a serde key path as `a.b[2].c`.
pub fn path_string(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            Segment::Map { key } => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(key);
            }
            Segment::Enum { variant } => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(variant);
            }
            Segment::Unknown => {}
        }
    }
    out
}

/// Map from dotted key path to the (one-based) line and column of its key in the text.
#[derive(Debug, Default)]
pub struct KeyIndex {
    positions: HashMap<String, (usize, usize)>,
}

enum Container {
    /// A mapping; `pending` is the key whose value comes next, if any.
    Map { path: String, pending: Option<String> },
    /// A sequence and the index of its next item.
    Seq { path: String, next: usize },
}

struct Collector {
    stack: Vec<Container>,
    index: KeyIndex,
}

impl Collector {
    /// The path of the value that starts now, advancing the parent's state.
    fn value_path(&mut self) -> Option<String> {
        match self.stack.last_mut()? {
            Container::Map { pending, .. } => pending.take(),
            Container::Seq { path, next } => {
                let p = format!("{path}[{next}]");
                *next += 1;
                Some(p)
            }
        }
    }

    fn scalar(&mut self, value: String, mark: Marker) {
        match self.stack.last_mut() {
            Some(Container::Map { path, pending }) if pending.is_none() => {
                let full = if path.is_empty() { value } else { format!("{path}.{value}") };
                self.index.positions.insert(full.clone(), (mark.line(), mark.col() + 1));
                *pending = Some(full);
            }
            _ => {
                if let Some(p) = self.value_path() {
                    self.index.positions.entry(p).or_insert((mark.line(), mark.col() + 1));
                }
            }
        }
    }
}

impl MarkedEventReceiver for Collector {
    fn on_event(&mut self, ev: Event, mark: Marker) {
        match ev {
            Event::Scalar(value, ..) => self.scalar(value, mark),
            Event::MappingStart(..) => {
                let path = if self.stack.is_empty() { Some(String::new()) } else { self.value_path() };
                let path = path.unwrap_or_default();
                self.index.positions.entry(path.clone()).or_insert((mark.line(), mark.col() + 1));
                self.stack.push(Container::Map { path, pending: None });
            }
            Event::SequenceStart(..) => {
                let path = self.value_path().unwrap_or_default();
                self.index.positions.entry(path.clone()).or_insert((mark.line(), mark.col() + 1));
                self.stack.push(Container::Seq { path, next: 0 });
            }
            Event::MappingEnd | Event::SequenceEnd => {
                self.stack.pop();
            }
            Event::Alias(_) => {
                self.value_path();
            }
            _ => {}
        }
    }
}

impl KeyIndex {
    /// Indexes every key of a YAML document; malformed YAML gives a partial index.
    pub fn build(text: &str) -> Self {
        let mut collector = Collector { stack: Vec::new(), index: KeyIndex::default() };
        let mut parser = Parser::new_from_str(text);
        // A parse error leaves what was indexed so far; the caller falls back to 1:1.
        let _ = parser.load(&mut collector, false);
        collector.index
    }

    /// Line and column of `path`, or of its nearest indexed ancestor.
    pub fn find(&self, path: &str) -> Option<(usize, usize)> {
        let mut p = path.to_string();
        loop {
            if let Some(pos) = self.positions.get(&p) {
                return Some(*pos);
            }
            let cut = p.rfind(['.', '['])?;
            p.truncate(cut);
        }
    }
}
