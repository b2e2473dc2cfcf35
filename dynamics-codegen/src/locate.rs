//! Source positions of every node of a YAML document, keyed by field path (`links[2].mass`).
//!
//! serde_yaml reports positions for syntax and type errors only; semantic errors (an unknown
//! parent, a negative mass) are found after deserialisation, so this index maps the offending
//! field back to its line and column.

use std::collections::HashMap;
use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser};
use yaml_rust2::scanner::Marker;

#[derive(Default, Debug)]
pub struct Locations {
    map: HashMap<String, (usize, usize)>,
    scalars: HashMap<String, String>,
}

impl Locations {
    pub fn index(source: &str) -> Locations {
        let mut rec = Recorder::default();
        let mut parser = Parser::new_from_str(source);
        // A document that does not parse gets its error from serde_yaml instead.
        let _ = parser.load(&mut rec, false);
        Locations {
            map: rec.map,
            scalars: rec.scalars,
        }
    }

    /// The path `links[i]` of the link called `name`.
    pub fn path_of_link(&self, name: &str) -> Option<String> {
        (0..)
            .map(|i| format!("links[{i}]"))
            .take_while(|p| self.map.contains_key(p))
            .find(|p| self.scalars.get(&format!("{p}.name")).map(String::as_str) == Some(name))
    }

    /// Line and column (1-based) of `path`, or of its nearest located ancestor.
    pub fn find(&self, path: &str) -> (usize, usize) {
        let mut p = path.to_string();
        loop {
            if let Some(&pos) = self.map.get(&p) {
                return pos;
            }
            match p.rfind(['.', '[']) {
                Some(i) => p.truncate(i),
                None => return self.map.get("").copied().unwrap_or((0, 0)),
            }
        }
    }
}

enum Frame {
    Map { key: Option<String> },
    Seq { next: usize },
}

#[derive(Default)]
struct Recorder {
    map: HashMap<String, (usize, usize)>,
    scalars: HashMap<String, String>,
    stack: Vec<(Frame, String)>,
}

impl Recorder {
    /// Path of the value that starts now, advancing the parent's state.
    fn value_path(&mut self) -> Option<String> {
        match self.stack.last_mut() {
            None => Some(String::new()),
            Some((Frame::Seq { next }, path)) => {
                let p = format!("{path}[{next}]");
                *next += 1;
                Some(p)
            }
            Some((Frame::Map { key }, path)) => match key.take() {
                Some(k) if path.is_empty() => Some(k),
                Some(k) => Some(format!("{path}.{k}")),
                None => None, // this node is a key
            },
        }
    }

    fn record(&mut self, path: &str, mark: Marker) {
        self.map
            .entry(path.to_string())
            .or_insert((mark.line(), mark.col() + 1));
    }
}

impl MarkedEventReceiver for Recorder {
    fn on_event(&mut self, ev: Event, mark: Marker) {
        match ev {
            Event::Scalar(text, ..) => match self.value_path() {
                Some(p) => {
                    self.record(&p, mark);
                    self.scalars.insert(p, text);
                }
                None => {
                    if let Some((Frame::Map { key }, _)) = self.stack.last_mut() {
                        *key = Some(text);
                    }
                }
            },
            Event::SequenceStart(..) | Event::MappingStart(..) => {
                let path = self.value_path().unwrap_or_default();
                self.record(&path, mark);
                let frame = if matches!(ev, Event::SequenceStart(..)) {
                    Frame::Seq { next: 0 }
                } else {
                    Frame::Map { key: None }
                };
                self.stack.push((frame, path));
            }
            Event::SequenceEnd | Event::MappingEnd => {
                self.stack.pop();
            }
            Event::Alias(_) => {
                if let Some(p) = self.value_path() {
                    self.record(&p, mark);
                }
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_fields() {
        let src = "name: x\nlinks:\n  - name: a\n    mass: 1.0\n  - name: b\n    mass: -2\n";
        let loc = Locations::index(src);
        assert_eq!(loc.find("links[1].mass"), (6, 11));
        assert_eq!(loc.find("links[0].name"), (3, 11));
        // a missing field falls back to its parent
        assert_eq!(loc.find("links[1].inertia").0, 5);
    }
}
