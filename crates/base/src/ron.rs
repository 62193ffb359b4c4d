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
/// reported with its line and column. Where ron's message alone is cryptic, it is kept and
/// preceded by what the text at the error says ([`Syntax::in_text`]).
pub fn parse<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, Syntax> {
    ron::from_str(text).map_err(|e| Syntax::in_text(e, text))
}

impl Syntax {
    /// ron's error with what is wrong said from the text at its position, ron's own message
    /// kept in parentheses: `nx: 16.0` for an integer reads `expected an integer, found 16.0`
    /// (ron: "Expected comma", at the `.`, having read `16`), `orientation: MinusY` for an
    /// `Option` reads ``expected `Some(MinusY)` or `None`: this field is optional``. A number is
    /// then located at its first character. Other errors are ron's unchanged.
    pub fn in_text(e: ron::error::SpannedError, text: &str) -> Self {
        use ron::error::Error;
        let plain = Syntax::from(e.clone());
        let Some(at) = char_index(text, plain.line, plain.column) else {
            return plain;
        };
        let chars: Vec<char> = text.chars().collect();
        let found = |i: usize| token(&chars, i);
        // ron may point at the blank before a value: what was found starts after it.
        let value = skip_blank(&chars, at);
        let expected = |what: &str| (format!("expected {what}, found {}", found(value)), value);
        let (explained, start) = match &e.code {
            // ron read the digits of `16.0` as an integer and stopped at the `.`.
            Error::ExpectedComma | Error::ExpectedStructLikeEnd
                if matches!(chars.get(at), Some('.' | 'e' | 'E')) =>
            {
                match integer_before(&chars, at) {
                    Some(start) => (integer_found(&found(start)), start),
                    None => return plain,
                }
            }
            Error::InvalidIntegerDigit { .. } => {
                let start = number_start(&chars, at);
                (integer_found(&found(start)), start)
            }
            Error::IntegerOutOfBounds => {
                let start = number_start(&chars, at);
                let t = found(start);
                let what = if t.starts_with('-') {
                    format!("expected an integer >= 0, found {t}")
                } else {
                    format!("integer too large for this field, found {t}")
                };
                (what, start)
            }
            Error::ExpectedOption => {
                let t = found(value);
                let inner = if t.chars().count() <= 40 {
                    t
                } else {
                    "…".into()
                };
                (
                    format!("expected `Some({inner})` or `None`: this field is optional"),
                    value,
                )
            }
            Error::ExpectedInteger => expected("an integer"),
            Error::ExpectedFloat => expected("a number"),
            Error::ExpectedBoolean => expected("`true` or `false`"),
            Error::ExpectedString => expected("a string in double quotes"),
            Error::ExpectedArray => expected("a list `[…]`"),
            _ => return plain,
        };
        let (line, column) = line_col(&chars, start);
        Syntax {
            line,
            column,
            message: format!("{explained} (ron: {})", plain.message),
        }
    }
}

/// The first index at or after `i` that is not white space.
fn skip_blank(chars: &[char], mut i: usize) -> usize {
    while chars.get(i).is_some_and(|c| c.is_whitespace()) {
        i += 1;
    }
    i
}

/// The 1-based line and column (in characters) of index `i`.
fn line_col(chars: &[char], i: usize) -> (usize, usize) {
    let before = &chars[..i.min(chars.len())];
    let line = 1 + before.iter().filter(|&&c| c == '\n').count();
    let column = 1 + before.iter().rev().take_while(|&&c| c != '\n').count();
    (line, column)
}

/// The index into `text.chars()` of 1-based `line` and `column` (ron counts characters), or
/// `None` when the position is not in the text (ron may point past its end).
fn char_index(text: &str, line: usize, column: usize) -> Option<usize> {
    let mut i = 0;
    for (n, row) in text.split('\n').enumerate() {
        let len = row.chars().count();
        if n + 1 == line {
            return (column >= 1 && column <= len).then(|| i + column - 1);
        }
        i += len + 1;
    }
    None
}

/// A character of a number as written (digits, sign, point, exponent, radix letters, `_`).
fn numeric(c: char) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '+' | '-')
}

/// Where the number that position `at` is inside of begins (its sign included).
fn number_start(chars: &[char], at: usize) -> usize {
    let mut i = at;
    while i > 0 && (chars[i - 1].is_ascii_digit() || matches!(chars[i - 1], '_' | '+' | '-')) {
        i -= 1;
    }
    i
}

/// The start of the integer ron read just before `at` (digits, maybe a sign, not part of a
/// name or another number), or `None`.
fn integer_before(chars: &[char], at: usize) -> Option<usize> {
    let start = number_start(chars, at);
    let digits = chars[start..at].iter().any(char::is_ascii_digit);
    let clean = start == 0 || !(chars[start - 1].is_alphanumeric() || chars[start - 1] == '.');
    (digits && clean).then_some(start)
}

/// "expected an integer, found 16.0", with the integer to write when the number is one.
fn integer_found(t: &str) -> String {
    match t.parse::<f64>() {
        Ok(x) if x.fract() == 0.0 && x.abs() < 1e15 => {
            format!("expected an integer, found {t} (write {x:.0})")
        }
        _ => format!("expected an integer, found {t}"),
    }
}

/// The token that starts at `i`, as written: a string literal, a name with its parenthesised
/// contents, a parenthesised or bracketed group, a number, or one character; shortened past 60
/// characters.
fn token(chars: &[char], i: usize) -> String {
    let Some(&c) = chars.get(i) else {
        return "the end of the text".into();
    };
    let mut end = i + 1;
    let group = |open: usize| -> usize {
        // Balanced parentheses and brackets from `open`, skipping strings.
        let mut depth = 0i32;
        let mut j = open;
        let mut quoted = false;
        while let Some(&c) = chars.get(j) {
            match c {
                '"' => quoted = !quoted,
                '\\' if quoted => j += 1,
                '(' | '[' if !quoted => depth += 1,
                ')' | ']' if !quoted => {
                    depth -= 1;
                    if depth == 0 {
                        return j + 1;
                    }
                }
                _ => {}
            }
            j += 1;
        }
        j
    };
    if c == '"' {
        end = i + 1;
        while let Some(&d) = chars.get(end) {
            end += 1;
            if d == '\\' {
                end += 1;
            } else if d == '"' {
                break;
            }
        }
    } else if c == '(' || c == '[' {
        end = group(i);
    } else if c.is_alphabetic() || c == '_' {
        while chars
            .get(end)
            .is_some_and(|&d| d.is_alphanumeric() || d == '_')
        {
            end += 1;
        }
        let mut k = end;
        while chars.get(k).is_some_and(|d| d.is_whitespace()) {
            k += 1;
        }
        if chars.get(k) == Some(&'(') {
            end = group(k);
        }
    } else if numeric(c) {
        while chars.get(end).is_some_and(|&d| numeric(d)) {
            end += 1;
        }
    }
    let end = end.min(chars.len());
    let t: String = chars[i..end].iter().collect();
    if t.chars().count() > 60 {
        let head: String = t.chars().take(57).collect();
        format!("{head}…")
    } else {
        t
    }
}

/// A tokenised RON text with each value's position by path.
///
/// Paths are written as the text nests: `studies[1].Threshold[0].tolerance` for the `tolerance`
/// of `Threshold((..))`, the second study. Each is also known without its newtype-variant
/// segments (`studies[1].tolerance`), the way a study names its own fields.
#[derive(Debug, Default)]
pub struct FieldMap {
    positions: HashMap<String, Spot>,
}

/// Where a value sits: 1-based line and column of its first character, and its extent in
/// characters of the text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Spot {
    line: usize,
    col: usize,
    start: usize,
    end: usize,
}

/// The path without its newtype-variant segments (`.Name[0]`, Name capitalised), or `None`
/// when it has none.
fn alias(path: &str) -> Option<String> {
    let mut out = String::with_capacity(path.len());
    let mut rest = path;
    let mut changed = false;
    while !rest.is_empty() {
        // The next segment, with the '.' that starts it.
        let cut = rest[1..].find(['.', '[']).map_or(rest.len(), |i| i + 1);
        let (seg, tail) = rest.split_at(cut);
        let name = seg.trim_start_matches('.');
        if (seg.starts_with('.') || out.is_empty() && !seg.starts_with('['))
            && name.chars().next().is_some_and(char::is_uppercase)
            && let Some(after) = tail.strip_prefix("[0]")
        {
            changed = true;
            rest = after;
            continue;
        }
        out.push_str(seg);
        rest = tail;
    }
    changed.then_some(out)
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

/// What a scan does with each value's path and position.
trait Record {
    /// One value at `path` (and, recorded separately, its alias), at `at`.
    fn record(&mut self, path: &str, at: Spot);
}

impl Record for FieldMap {
    fn record(&mut self, path: &str, at: Spot) {
        // The first value recorded at a path is kept (a later duplicate does not move it).
        self.positions.entry(path.to_owned()).or_insert(at);
    }
}

/// Records a value at `path` and at its alias without newtype-variant segments (the alias
/// first, as [`FieldMap`] always has).
fn record_both(r: &mut impl Record, path: &str, at: Spot) {
    if let Some(a) = alias(path) {
        r.record(&a, at);
    }
    r.record(path, at);
}

fn join(path: &str, segment: &str) -> String {
    if path.is_empty() {
        segment.to_owned()
    } else {
        format!("{path}.{segment}")
    }
}

/// Scans one value at `path`, recording it and everything inside it.
fn value(r: &mut impl Record, s: &mut Scanner<'_>, path: String, depth: usize) {
    if depth > 200 {
        return;
    }
    s.skip();
    let (line, col, start) = (s.line, s.col, s.i);
    let mut inner = None;
    match s.peek() {
        Some('(') => {
            s.bump();
            contents(r, s, &path, ')', depth);
        }
        Some('[') => {
            s.bump();
            contents(r, s, &path, ']', depth);
        }
        Some('"') | Some('\'') => s.string(),
        Some(c) if c.is_alphabetic() || c == '_' => {
            let name = s.ident().unwrap_or_default();
            s.skip();
            if s.peek() == Some('(') {
                s.bump();
                if name == "Some" {
                    // `Some(x)` is transparent: x sits at the same path.
                    value(r, s, path.clone(), depth + 1);
                    s.skip();
                    if s.peek() == Some(')') {
                        s.bump();
                    }
                } else {
                    // A variant name is a path segment.
                    let variant = join(&path, &name);
                    contents(r, s, &variant, ')', depth);
                    inner = Some(variant);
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
    let at = Spot {
        line,
        col,
        start,
        end: s.i,
    };
    record_both(r, &path, at);
    if let Some(variant) = inner {
        record_both(r, &variant, at);
    }
}

/// The items of a struct, tuple or list up to `close`: `name: value` items extend the path by
/// the name; positional items by `[index]`.
fn contents(r: &mut impl Record, s: &mut Scanner<'_>, path: &str, close: char, depth: usize) {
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
            value(r, s, join(path, &name), depth + 1);
        } else {
            (s.i, s.line, s.col) = save;
            value(r, s, format!("{path}[{index}]"), depth + 1);
        }
        let before = s.i;
        s.skip();
        if s.i == before && !matches!(s.peek(), Some(',') | None) && s.peek() != Some(close) {
            // Unexpected character: step over it so the scan always ends.
            s.bump();
        }
    }
}

/// Scans a whole text into `r`.
fn scan(r: &mut impl Record, text: &str) {
    let mut s = Scanner::new(text);
    s.skip();
    value(r, &mut s, String::new(), 0);
}

/// The paths [`FieldMap::spot`] may consult for `path`: `path` and each enclosing path,
/// innermost first.
fn levels(path: &str) -> Vec<String> {
    let mut out = vec![path.to_owned()];
    let mut p = path.to_owned();
    while let Some(cut) = p.rfind(['.', '[']) {
        p.truncate(cut);
        out.push(p.clone());
    }
    out
}

/// A [`FieldMap`] of only the paths that locating one path can consult (each level, exactly or
/// as a suffix): the same answer as the whole map's, in memory that does not grow with the
/// text.
struct Only<'a> {
    levels: &'a [String],
    suffixes: Vec<String>,
    map: FieldMap,
}

impl Record for Only<'_> {
    fn record(&mut self, path: &str, at: Spot) {
        if self.levels.iter().any(|l| l == path)
            || self.suffixes.iter().any(|s| path.ends_with(s.as_str()))
        {
            self.map.record(path, at);
        }
    }
}

impl FieldMap {
    /// Scans a RON text. Malformed text yields a partial map (the caller already has a parse
    /// error with its own position in that case).
    pub fn new(text: &str) -> Self {
        let mut map = Self::default();
        scan(&mut map, text);
        map
    }

    /// `FieldMap::new(text).locate(path)`, without holding the whole map: a text of millions of
    /// values (a long sphere list) would need a map entry, ~100 bytes, for each.
    pub fn locate_in(text: &str, path: &str) -> Option<(usize, usize)> {
        let levels = levels(path);
        let suffixes = levels.iter().map(|l| format!(".{l}")).collect();
        let mut only = Only {
            levels: &levels,
            suffixes,
            map: FieldMap::default(),
        };
        scan(&mut only, text);
        only.map.locate(path)
    }

    /// Line and column (1-based) of the value at `path`, or of its closest enclosing value that is
    /// in the text (a defaulted field is not written, so its parent is the place to look).
    pub fn locate(&self, path: &str) -> Option<(usize, usize)> {
        self.spot(path).map(|s| (s.line, s.col))
    }

    fn spot(&self, path: &str) -> Option<Spot> {
        let mut p = path.to_owned();
        loop {
            if let Some(&at) = self.positions.get(&p) {
                return Some(at);
            }
            // A path relative to a piece: match it as a suffix of a recorded one (the shortest,
            // then the first in the text, so the answer does not depend on the map's order).
            let suffix = format!(".{p}");
            if let Some((_, &at)) = self
                .positions
                .iter()
                .filter(|(k, _)| k.ends_with(&suffix))
                .min_by_key(|(k, at)| (k.len(), at.start))
            {
                return Some(at);
            }
            match p.rfind(['.', '[']) {
                Some(cut) => p.truncate(cut),
                None => return None,
            }
        }
    }

    /// The value written at exactly `path` (or its alias without newtype-variant segments).
    fn exact(&self, path: &str) -> Option<Spot> {
        self.positions.get(path).copied()
    }
}

/// The text with the value at `path` set to `value` (RON text): replaced where it is written,
/// else added to its enclosing struct (`name: value,`), creating enclosing structs that are not
/// written either. The command line's `--set control.step=Auto(safety: 0.5)`. Paths are as in
/// [`FieldMap`] (`studies[0].tolerance`); a field of an enclosing value that is not a struct
/// written `( … )` cannot be added, and says so.
pub fn set(text: &str, path: &str, value: &str) -> Result<String, String> {
    let map = FieldMap::new(text);
    let chars: Vec<char> = text.chars().collect();
    let splice = |start: usize, end: usize, with: &str| -> String {
        let mut out: String = chars[..start].iter().collect();
        out.push_str(with);
        out.extend(&chars[end..]);
        out
    };
    if let Some(at) = map.exact(path) {
        return Ok(splice(at.start, at.end, value));
    }
    // Not written: add it to the enclosing struct.
    let (parent, field) = match path.rfind('.') {
        Some(cut) => (&path[..cut], &path[cut + 1..]),
        None => ("", path),
    };
    if field.is_empty() || !field.chars().all(|c| c.is_alphanumeric() || c == '_') {
        return Err(format!(
            "`{path}` is not written in the scenario and is not a field name that could be added"
        ));
    }
    match map.exact(parent) {
        Some(at) if chars.get(at.start) == Some(&'(') => {
            let entry = format!("{field}: {value}, ");
            Ok(splice(at.start + 1, at.start + 1, &entry))
        }
        Some(_) => Err(format!(
            "`{parent}` is not a struct written `( … )`, so `{field}` cannot be added to it"
        )),
        None if !parent.is_empty() => set(text, parent, &format!("({field}: {value})")),
        None => Err(format!(
            "the scenario text has no top-level struct to add `{field}` to"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::{FieldMap, alias, set};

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

    /// `locate_in` gives what the whole map gives, for every path the map holds, their
    /// enclosing paths, relative paths (suffixes) and paths not written.
    #[test]
    fn locating_one_path_matches_the_whole_map() {
        for text in [TEXT, SCENARIO] {
            let map = FieldMap::new(text);
            let mut paths: Vec<String> = map.positions.keys().cloned().collect();
            paths.sort();
            for extra in [
                "pieces[0].kind.HexLayer.gap",
                "pieces[1].kind.Spheres.spheres[3].centre",
                "grain_diameter",
                "tolerance",
                "name",
                "nowhere",
                "placement.grain_diameter (why)",
            ] {
                paths.push(extra.to_owned());
            }
            for p in &paths {
                assert_eq!(FieldMap::locate_in(text, p), map.locate(p), "{p}");
            }
        }
    }

    /// A small RON schema: an integer, an optional enum, an optional struct, a number, a
    /// list and a flag.
    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Schema {
        nx: u32,
        #[serde(default)]
        orientation: Option<Orientation>,
        #[serde(default)]
        placement: Option<Grain>,
        #[serde(default)]
        diameter: f64,
        #[serde(default)]
        list: Vec<u32>,
        #[serde(default)]
        mobile: bool,
    }

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    enum Orientation {
        PlusY,
        MinusY,
    }

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Grain {
        grain_diameter: f64,
    }

    fn syntax(text: &str) -> super::Syntax {
        super::parse::<Schema>(text).unwrap_err()
    }

    /// Pins issue 17's messages: `nx: 16.0` where an integer is expected read "expected comma",
    /// and `orientation: MinusY` where an `Option` is expected "Expected option". Each now says
    /// what is wrong, from the text at the error, with ron's message kept; a number is located
    /// at its first character.
    #[test]
    fn cryptic_messages_say_what_is_wrong() {
        let e = syntax("(nx: 16.0)");
        assert_eq!(
            e.message,
            "expected an integer, found 16.0 (write 16) (ron: Expected comma)"
        );
        assert_eq!((e.line, e.column), (1, 6));
        let e = syntax("(\n  orientation: Some(PlusY),\n  nx: 2.5,\n)");
        assert_eq!(
            e.message,
            "expected an integer, found 2.5 (ron: Expected comma)"
        );
        assert_eq!((e.line, e.column), (3, 7));
        let e = syntax("(nx: 1e3)");
        assert!(
            e.message
                .starts_with("expected an integer, found 1e3 (write 1000) (ron: "),
            "{e}"
        );
        let e = syntax("(nx: 1, orientation: MinusY)");
        assert_eq!(
            e.message,
            "expected `Some(MinusY)` or `None`: this field is optional (ron: Expected option)"
        );
        assert_eq!((e.line, e.column), (1, 22));
        let e = syntax("(nx: 1, placement: (grain_diameter: 0.008))");
        assert!(
            e.message.starts_with(
                "expected `Some((grain_diameter: 0.008))` or `None`: this field is optional"
            ),
            "{e}"
        );
        let e = syntax("(nx: -3)");
        assert_eq!(
            e.message,
            "expected an integer >= 0, found -3 (ron: Integer is out of bounds)"
        );
        assert_eq!(e.column, 6);
        assert!(
            syntax("(nx: 99999999999)")
                .message
                .starts_with("integer too large for this field, found 99999999999")
        );
        let e = syntax("(nx: 1, diameter: \"8 mm\")");
        assert_eq!(
            e.message,
            "expected a number, found \"8 mm\" (ron: Expected float)"
        );
        assert!(
            syntax("(nx: \"a\")")
                .message
                .starts_with("expected an integer, found \"a\"")
        );
        assert!(
            syntax("(nx: 1, mobile: 1)")
                .message
                .starts_with("expected `true` or `false`, found 1")
        );
        assert!(
            syntax("(nx: 1, list: 3)")
                .message
                .starts_with("expected a list `[…]`, found 3")
        );
        // Messages that already say what is wrong are ron's, unchanged.
        let e = syntax("(nx: 1, orientation: Some(Minus))");
        assert!(
            e.message.starts_with("Unexpected variant named `Minus`"),
            "{e}"
        );
        let e = syntax("(nx: 1 orientation: None)");
        assert_eq!(e.message, "Expected comma");
        // A float field given a float with a stray point is not taken for an integer.
        let e = super::parse::<Grain>("(grain_diameter: 0.008.1)").unwrap_err();
        assert!(!e.message.contains("integer"), "{e}");
    }

    const SCENARIO: &str = "(\n    name: \"s\",\n    studies: [\n        Theory((name: \"t\", lambdas: [1.0])),\n        Threshold((name: \"u\", tolerance: 1e-3)),\n    ],\n)\n";

    /// A study's fields are found under the study's index, without its variant segment.
    #[test]
    fn newtype_variants_are_transparent_in_aliases() {
        assert_eq!(
            alias("studies[1].Threshold[0].tolerance").as_deref(),
            Some("studies[1].tolerance")
        );
        assert_eq!(alias("pieces[0].kind.HexLayer.nx"), None);
        let map = FieldMap::new(SCENARIO);
        assert_eq!(map.locate("studies[1].tolerance"), Some((5, 42)));
        assert_eq!(
            map.locate("studies[1].Threshold[0].tolerance"),
            Some((5, 42))
        );
        // Ambiguous suffixes resolve to the first in the text, whatever the map's order.
        assert_eq!(map.locate("name"), Some((2, 11)));
    }

    /// `set` replaces a written value, adds a missing field, creates missing structs, and says
    /// why when it cannot.
    #[test]
    fn values_are_set_where_written_or_added() {
        let t = set(SCENARIO, "studies[1].tolerance", "5e-4").unwrap();
        assert!(t.contains("tolerance: 5e-4)"), "{t}");
        let t = set(SCENARIO, "studies[0].f_over_w", "(0.5, 2.0, 3)").unwrap();
        assert!(
            t.contains("Theory((f_over_w: (0.5, 2.0, 3), name: \"t\""),
            "{t}"
        );
        let t = set(SCENARIO, "control.step", "Auto(safety: 0.5)").unwrap();
        assert!(
            t.starts_with("(control: (step: Auto(safety: 0.5)), "),
            "{t}"
        );
        let t = set(SCENARIO, "name", "\"other\"").unwrap();
        assert!(t.contains("name: \"other\","), "{t}");
        assert!(set(SCENARIO, "studies[0].lambdas.x", "1").is_err());
        assert!(set(SCENARIO, "control.a-b", "1").is_err());
    }
}
