//! Source positions of every node of a YAML document, keyed by field path (`links[2].mass`).
//!
//! serde_yaml reports positions for syntax and type errors only; semantic errors (an unknown
//! parent, a negative mass) are found after deserialisation, so this index maps the offending
//! field back to its line and column.

use std::collections::HashMap;
use yaml_rust2::parser::{Event, Parser};
use yaml_rust2::scanner::Marker;

/// The largest model file (bytes): models are a few kB; this bounds every later stage.
pub const MAX_FILE_BYTES: usize = 1 << 20;
/// The deepest nesting of collections (a spatial model needs 6).
pub const MAX_DEPTH: usize = 32;
/// The longest sequence (links, contacts, numbers).
pub const MAX_SEQUENCE: usize = 4096;

/// A document refused before deserialisation (beyond the limits, or not YAML), located.
#[derive(Debug)]
pub struct Rejected {
    pub line: usize,
    pub column: usize,
    pub field: String,
    pub message: String,
}

/// A collection's start, end (exclusive) and path.
type Extent = ((usize, usize), (usize, usize), String);

#[derive(Default, Debug)]
pub struct Locations {
    map: HashMap<String, (usize, usize)>,
    scalars: HashMap<String, String>,
    /// Collections: (start, end, path), end exclusive.
    extents: Vec<Extent>,
    /// Scalars by start position.
    at: HashMap<(usize, usize), String>,
}

impl Locations {
    /// Indexes the document in one pass over its events (iteratively: no recursion on depth),
    /// refusing documents beyond [`MAX_FILE_BYTES`], [`MAX_DEPTH`] or [`MAX_SEQUENCE`] before any
    /// other stage sees them. A document that does not parse is indexed up to its error (the
    /// error itself comes from serde_yaml).
    pub fn index(source: &str) -> Result<Locations, Rejected> {
        if source.len() > MAX_FILE_BYTES {
            return Err(Rejected {
                line: 0,
                column: 0,
                field: String::new(),
                message: format!(
                    "the file has {} bytes; a model file may have at most {MAX_FILE_BYTES}",
                    source.len()
                ),
            });
        }
        let mut rec = Recorder::default();
        let mut parser = Parser::new_from_str(source);
        loop {
            match parser.next_token() {
                Ok((Event::StreamEnd, _)) => break,
                Ok((ev, mark)) => rec.on_event(ev, mark)?,
                Err(e) => {
                    let info = e.info();
                    return Err(Rejected {
                        line: e.marker().line(),
                        column: e.marker().col() + 1,
                        field: rec.context(),
                        message: if info.contains("recursion limit") {
                            format!("nested deeper than {MAX_DEPTH} levels; no model field nests so deep")
                        } else {
                            format!("not valid YAML: {info}")
                        },
                    });
                }
            }
        }
        let loc = Locations {
            map: rec.map,
            scalars: rec.scalars,
            extents: rec.extents,
            at: rec.at,
        };
        // YAML forbids them, and a name holding one would be no identifier
        for (n, text) in source.lines().enumerate() {
            if let Some((col, c)) = text
                .chars()
                .enumerate()
                .find(|(_, c)| c.is_control() && *c != '\t' && *c != '\r')
            {
                let (line, column) = (n + 1, col + 1);
                let before: String = text.chars().take(col).collect();
                let in_comment = before.trim_start().starts_with('#') || before.contains(" #");
                let field = if in_comment {
                    String::new()
                } else {
                    loc.path_at(line, column, false).unwrap_or_default()
                };
                let place = match (in_comment, field.is_empty()) {
                    (true, _) => " (in a comment)",
                    (false, true) => " (outside any field)",
                    _ => "",
                };
                return Err(Rejected {
                    line,
                    column,
                    field,
                    message: format!("control character U+{:04X} is not allowed{place}", c as u32),
                });
            }
        }
        Ok(loc)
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

    /// The field at a position: the scalar that starts there (or, unless `collection`, the one
    /// the position is inside of on its line), else the innermost collection that contains it.
    pub fn path_at(&self, line: usize, column: usize, collection: bool) -> Option<String> {
        let pos = (line, column);
        if !collection {
            let scalar = self
                .at
                .iter()
                .filter(|(&(l, c), _)| l == line && c <= column)
                .max_by_key(|(&p, _)| p);
            if let Some((_, p)) = scalar {
                return Some(p.clone());
            }
        }
        self.extents
            .iter()
            .filter(|(s, e, _)| *s <= pos && pos < *e)
            .max_by_key(|(s, _, _)| *s)
            .or_else(|| self.extents.iter().rev().find(|(s, _, _)| *s <= pos))
            .map(|(_, _, p)| p.clone())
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
    extents: Vec<Extent>,
    at: HashMap<(usize, usize), String>,
    /// Open collections: frame, path, start.
    stack: Vec<(Frame, String, (usize, usize))>,
}

fn position(mark: Marker) -> (usize, usize) {
    (mark.line(), mark.col() + 1)
}

impl Recorder {
    /// Path of the value that starts now, advancing the parent's state.
    fn value_path(&mut self) -> Option<String> {
        match self.stack.last_mut() {
            None => Some(String::new()),
            Some((Frame::Seq { next }, path, _)) => {
                let p = format!("{path}[{next}]");
                *next += 1;
                Some(p)
            }
            Some((Frame::Map { key }, path, _)) => match key.take() {
                Some(k) if path.is_empty() => Some(k),
                Some(k) => Some(format!("{path}.{k}")),
                None => None, // this node is a key
            },
        }
    }

    /// The field being read: where a parse error is.
    fn context(&self) -> String {
        match self.stack.last() {
            None => String::new(),
            Some((Frame::Seq { next }, path, _)) => format!("{path}[{next}]"),
            Some((Frame::Map { key: Some(k) }, path, _)) if path.is_empty() => k.clone(),
            Some((Frame::Map { key: Some(k) }, path, _)) => format!("{path}.{k}"),
            Some((Frame::Map { key: None }, path, _)) => path.clone(),
        }
    }

    fn record(&mut self, path: &str, mark: Marker) {
        self.map.entry(path.to_string()).or_insert(position(mark));
    }

    fn on_event(&mut self, ev: Event, mark: Marker) -> Result<(), Rejected> {
        let oversized = |path: &str, message: String| Rejected {
            line: mark.line(),
            column: mark.col() + 1,
            field: path.to_string(),
            message,
        };
        match ev {
            Event::Scalar(text, ..) => match self.value_path() {
                Some(p) => {
                    self.record(&p, mark);
                    self.at.entry(position(mark)).or_insert_with(|| p.clone());
                    self.scalars.insert(p, text);
                }
                None => {
                    if let Some((Frame::Map { key }, path, _)) = self.stack.last_mut() {
                        let field = if path.is_empty() {
                            text.clone()
                        } else {
                            format!("{path}.{text}")
                        };
                        self.at.entry(position(mark)).or_insert(field);
                        *key = Some(text);
                    }
                }
            },
            Event::SequenceStart(..) | Event::MappingStart(..) => {
                let path = match self.value_path() {
                    Some(p) => p,
                    // a collection as a mapping key: no model field is one
                    None => {
                        let parent = self.stack.last().map(|f| f.1.clone()).unwrap_or_default();
                        return Err(oversized(
                            &parent,
                            "a mapping key must be a plain name, not a list or a mapping".into(),
                        ));
                    }
                };
                if self.stack.len() >= MAX_DEPTH {
                    return Err(oversized(
                        &path,
                        format!(
                            "nested deeper than {MAX_DEPTH} levels; no model field nests so deep"
                        ),
                    ));
                }
                self.record(&path, mark);
                let frame = if matches!(ev, Event::SequenceStart(..)) {
                    Frame::Seq { next: 0 }
                } else {
                    Frame::Map { key: None }
                };
                self.stack.push((frame, path, position(mark)));
            }
            Event::SequenceEnd | Event::MappingEnd => {
                if let Some((_, path, start)) = self.stack.pop() {
                    // a block collection ends where the next token starts; include its line
                    let end = position(mark);
                    self.extents.push((start, (end.0, end.1 + 1), path));
                }
            }
            Event::Alias(_) => {
                if let Some(p) = self.value_path() {
                    self.record(&p, mark);
                }
            }
            _ => {}
        }
        if let Some((Frame::Seq { next }, parent, _)) = self.stack.last() {
            if *next > MAX_SEQUENCE {
                return Err(oversized(
                    parent,
                    format!("a list may have at most {MAX_SEQUENCE} items"),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_fields() {
        let src = "name: x\nlinks:\n  - name: a\n    mass: 1.0\n  - name: b\n    mass: -2\n";
        let loc = Locations::index(src).unwrap();
        assert_eq!(loc.find("links[1].mass"), (6, 11));
        assert_eq!(loc.find("links[0].name"), (3, 11));
        // a missing field falls back to its parent
        assert_eq!(loc.find("links[1].inertia").0, 5);
    }
}
