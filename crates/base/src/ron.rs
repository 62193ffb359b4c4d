//! RON input: parsing with errors at line and column, and the position of a field path in a
//! RON text. Semantic errors found after parsing name a field path
//! (`pieces[0].kind.HexLayer.diameter`); [`FieldMap`] maps the path back to a line and column,
//! so every error can point into the file the user wrote.

use std::collections::HashMap;

/// A RON text that did not parse: where, and what ron reported (naming the field where it can).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Syntax {
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// ron's message.
    pub message: String,
}

impl std::fmt::Display for Syntax {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}: {}", self.line, self.column, self.message)
    }
}

impl From<ron::error::SpannedError> for Syntax {
    fn from(e: ron::error::SpannedError) -> Self {
        Self {
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        }
    }
}

/// Parses RON text into `T`; a syntax error, an unknown or missing field or a wrong type is
/// reported with its line and column.
pub fn parse<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, Syntax> {
    ron::from_str(text).map_err(Syntax::from)
}

/// A tokenised RON text with each value's start position by path.
#[derive(Debug, Default)]
pub struct FieldMap {
    positions: HashMap<String, (usize, usize)>,
}

struct Scanner<'a> {
    chars: Vec<char>,
    i: usize,
    line: usize,
    col: usize,
    _text: &'a str,
}

impl<'a> Scanner<'a> {
    fn new(text: &'a str) -> Self {
        Self {
            chars: text.chars().collect(),
            i: 0,
            line: 1,
            col: 1,
            _text: text,
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.i).copied()
    }

    fn peek2(&self) -> Option<char> {
        self.chars.get(self.i + 1).copied()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.i += 1;
        if c == '\n' {
            self.line += 1;
            self.col = 1;
        } else {
            self.col += 1;
        }
        Some(c)
    }

    /// Skips white space and comments (line and nested block comments).
    fn skip(&mut self) {
        loop {
            match (self.peek(), self.peek2()) {
                (Some(c), _) if c.is_whitespace() => {
                    self.bump();
                }
                (Some('/'), Some('/')) => {
                    while let Some(c) = self.bump() {
                        if c == '\n' {
                            break;
                        }
                    }
                }
                (Some('/'), Some('*')) => {
                    self.bump();
                    self.bump();
                    let mut depth = 1;
                    while depth > 0 {
                        match (self.bump(), self.peek()) {
                            (Some('*'), Some('/')) => {
                                self.bump();
                                depth -= 1;
                            }
                            (Some('/'), Some('*')) => {
                                self.bump();
                                depth += 1;
                            }
                            (None, _) => return,
                            _ => {}
                        }
                    }
                }
                _ => return,
            }
        }
    }

    fn ident(&mut self) -> Option<String> {
        let start = self.i;
        while let Some(c) = self.peek() {
            if c.is_alphanumeric() || c == '_' {
                self.bump();
            } else {
                break;
            }
        }
        (self.i > start).then(|| self.chars[start..self.i].iter().collect())
    }

    fn string(&mut self) {
        let quote = self.bump();
        while let Some(c) = self.bump() {
            if c == '\\' {
                self.bump();
            } else if Some(c) == quote {
                break;
            }
        }
    }
}

impl FieldMap {
    /// Scans a RON text. Malformed text yields a partial map (the caller already has a parse
    /// error with its own position in that case).
    pub fn new(text: &str) -> Self {
        let mut map = Self::default();
        let mut s = Scanner::new(text);
        s.skip();
        map.value(&mut s, String::new(), 0);
        map
    }

    fn record(&mut self, path: &str, at: (usize, usize)) {
        self.positions.entry(path.to_owned()).or_insert(at);
    }

    fn join(path: &str, segment: &str) -> String {
        if path.is_empty() {
            segment.to_owned()
        } else {
            format!("{path}.{segment}")
        }
    }

    fn value(&mut self, s: &mut Scanner<'_>, path: String, depth: usize) {
        if depth > 200 {
            return;
        }
        s.skip();
        let at = (s.line, s.col);
        self.record(&path, at);
        match s.peek() {
            Some('(') => {
                s.bump();
                self.contents(s, &path, ')', depth);
            }
            Some('[') => {
                s.bump();
                self.contents(s, &path, ']', depth);
            }
            Some('"') | Some('\'') => s.string(),
            Some(c) if c.is_alphabetic() || c == '_' => {
                let name = s.ident().unwrap_or_default();
                s.skip();
                if s.peek() == Some('(') {
                    s.bump();
                    if name == "Some" {
                        // `Some(x)` is transparent: x sits at the same path.
                        self.value(s, path.clone(), depth + 1);
                        s.skip();
                        if s.peek() == Some(')') {
                            s.bump();
                        }
                    } else {
                        // A variant name is a path segment.
                        let inner = Self::join(&path, &name);
                        self.record(&inner, at);
                        self.contents(s, &inner, ')', depth);
                    }
                }
            }
            Some(_) => {
                // A number or other scalar: up to the next delimiter.
                while let Some(c) = s.peek() {
                    if matches!(c, ',' | ')' | ']' | '}') || c.is_whitespace() {
                        break;
                    }
                    s.bump();
                }
            }
            None => {}
        }
    }

    /// The items of a struct, tuple or list up to `close`: `name: value` items extend the path
    /// by the name; positional items by `[index]`.
    fn contents(&mut self, s: &mut Scanner<'_>, path: &str, close: char, depth: usize) {
        let mut index = 0;
        loop {
            s.skip();
            match s.peek() {
                None => return,
                Some(c) if c == close => {
                    s.bump();
                    return;
                }
                Some(',') => {
                    s.bump();
                    index += 1;
                    continue;
                }
                _ => {}
            }
            // A field `name: value`, or a positional value.
            let save = (s.i, s.line, s.col);
            let field = s.ident();
            s.skip();
            if let (Some(name), Some(':')) = (field.clone(), s.peek()) {
                s.bump();
                self.value(s, Self::join(path, &name), depth + 1);
            } else {
                (s.i, s.line, s.col) = save;
                self.value(s, format!("{path}[{index}]"), depth + 1);
            }
            let before = s.i;
            s.skip();
            if s.i == before && !matches!(s.peek(), Some(',') | None) && s.peek() != Some(close) {
                // Unexpected character: step over it so the scan always ends.
                s.bump();
            }
        }
    }

    /// Line and column (1-based) of the value at `path`, or of its closest enclosing value that is
    /// in the text (a defaulted field is not written, so its parent is the place to look).
    pub fn locate(&self, path: &str) -> Option<(usize, usize)> {
        let mut p = path.to_owned();
        loop {
            if let Some(&at) = self.positions.get(&p) {
                return Some(at);
            }
            // A path relative to a piece: match it as a suffix of a recorded one.
            if let Some((_, &at)) = self
                .positions
                .iter()
                .filter(|(k, _)| k.ends_with(&format!(".{p}")))
                .min_by_key(|(k, _)| k.len())
            {
                return Some(at);
            }
            match p.rfind(['.', '[']) {
                Some(cut) => p.truncate(cut),
                None => return None,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::FieldMap;

    const TEXT: &str = "// a bed\n(\n    pieces: [\n        (\n            kind: HexLayer(nx: 16, ny: 16, diameter: -0.008),\n            material: \"steel\", /* note */\n        ),\n        (kind: Spheres(spheres: [(centre: (0.0, 0.0, 1.0), diameter: 0.008)]), material: \"a\"),\n    ],\n    placement: Some((grain_diameter: 0.008)),\n)\n";

    #[test]
    fn fields_are_found_where_they_are_written() {
        let map = FieldMap::new(TEXT);
        assert_eq!(
            map.locate("pieces[0].kind.HexLayer.diameter"),
            Some((5, 54))
        );
        assert_eq!(map.locate("pieces[0].kind.HexLayer.nx"), Some((5, 32)));
        assert_eq!(map.locate("pieces[0].material"), Some((6, 23)));
        assert_eq!(
            map.locate("pieces[1].kind.Spheres.spheres[0].diameter"),
            Some((8, 70))
        );
        assert_eq!(map.locate("placement.grain_diameter"), Some((10, 38)));
        // A field left at its default points at the enclosing value.
        assert_eq!(map.locate("pieces[0].kind.HexLayer.gap"), Some((5, 19)));
        assert_eq!(map.locate("nowhere"), None);
    }
}
