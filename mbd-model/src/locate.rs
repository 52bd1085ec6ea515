//! Where a value of the spec sits in the source text.
//!
//! ron reports spans only for syntax and type errors. A semantic error ("unknown marker") is
//! found after deserialization and carries the *path* of the offending value,
//! `joints[0].j`; this module parses the (already valid) text once more into a tree of spans
//! and resolves the path in it. The parse is lenient and total: on anything it does not
//! understand it gives up and the error is reported without a label, never with a wrong one.
//! A path resolves only if every step matches exactly one node, so a location is either
//! unique or not given.

use std::fmt;
use std::ops::Range;

/// One step of a path into the spec.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    /// A named field: `.mass`.
    Field(String),
    /// A list or tuple element: `[3]`.
    Index(usize),
    /// A map entry by its string key: `{"distance"}`.
    Key(String),
}

/// The path of a value in the spec, e.g. `joints[0].j`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SpecPath(pub Vec<Step>);

impl SpecPath {
    /// The path of the whole file.
    pub fn root() -> Self {
        SpecPath(Vec::new())
    }
    /// This path followed by field `name`.
    pub fn field(&self, name: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Step::Field(name.to_string()));
        p
    }
    /// This path followed by element `i`.
    pub fn index(&self, i: usize) -> Self {
        let mut p = self.clone();
        p.0.push(Step::Index(i));
        p
    }
    /// This path followed by map key `k`.
    pub fn key(&self, k: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Step::Key(k.to_string()));
        p
    }
}

impl fmt::Display for SpecPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(file)");
        }
        for (n, s) in self.0.iter().enumerate() {
            match s {
                Step::Field(name) if n == 0 => write!(f, "{name}")?,
                Step::Field(name) => write!(f, ".{name}")?,
                Step::Index(i) => write!(f, "[{i}]")?,
                Step::Key(k) => write!(f, "{{{k:?}}}")?,
            }
        }
        Ok(())
    }
}

/// A value in the source: its byte range and its children.
#[derive(Debug, Clone)]
pub struct Node {
    /// Byte range of the whole value (including a struct or variant name).
    pub span: Range<usize>,
    pub(crate) kind: Kind,
}

#[derive(Debug, Clone)]
pub(crate) enum Kind {
    /// `Name(a: .., b: ..)` or `(a: .., b: ..)`.
    Fields(Vec<(String, Node)>),
    /// `Name(x, y)`, `(x, y)`, `[x, y]`, `Some(x)`.
    Items(Vec<Node>),
    /// `{k: v}`.
    Entries(Vec<(Node, Node)>),
    /// Anything else; `text` is set for strings (their unescaped-as-written contents).
    Leaf { text: Option<String> },
}

impl Node {
    /// The node at `path` below this one, if it resolves uniquely.
    pub fn find(&self, path: &SpecPath) -> Option<&Node> {
        let mut node = self;
        for step in &path.0 {
            node = node.child(step, 0)?;
        }
        Some(node)
    }

    fn child(&self, step: &Step, depth: usize) -> Option<&Node> {
        if depth > 8 {
            return None;
        }
        match (&self.kind, step) {
            (Kind::Fields(fields), Step::Field(name)) => {
                let mut hits = fields.iter().filter(|(n, _)| n == name);
                let first = hits.next()?;
                hits.next().is_none().then_some(&first.1)
            }
            (Kind::Items(items), Step::Index(i)) => items.get(*i),
            // A one-element wrapper (`Some(..)`, a newtype variant) is transparent.
            (Kind::Items(items), _) if items.len() == 1 => items[0].child(step, depth + 1),
            (Kind::Entries(entries), Step::Key(k)) => {
                let mut hits = entries.iter().filter(|(key, _)| match &key.kind {
                    Kind::Leaf { text: Some(t) } => t == k,
                    _ => false,
                });
                let first = hits.next()?;
                hits.next().is_none().then_some(&first.1)
            }
            _ => None,
        }
    }
}

/// Parse `src` (valid RON) into a span tree; `None` if it cannot be followed.
pub fn parse(src: &str) -> Option<Node> {
    let mut p = Parser {
        s: src.as_bytes(),
        pos: 0,
        depth: 0,
    };
    p.ws();
    while p.peek() == Some(b'#') {
        p.attribute()?;
        p.ws();
    }
    let node = p.value()?;
    p.ws();
    (p.pos == p.s.len()).then_some(node)
}

struct Parser<'a> {
    s: &'a [u8],
    pos: usize,
    depth: usize,
}

const MAX_DEPTH: usize = 256;

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.pos).copied()
    }

    fn peek_at(&self, k: usize) -> Option<u8> {
        self.s.get(self.pos + k).copied()
    }

    /// Skip whitespace and comments.
    fn ws(&mut self) {
        loop {
            match (self.peek(), self.peek_at(1)) {
                (Some(c), _) if c.is_ascii_whitespace() => self.pos += 1,
                (Some(b'/'), Some(b'/')) => {
                    while let Some(c) = self.peek() {
                        if c == b'\n' {
                            break;
                        }
                        self.pos += 1;
                    }
                }
                (Some(b'/'), Some(b'*')) => {
                    self.pos += 2;
                    let mut level = 1;
                    while level > 0 {
                        match (self.peek(), self.peek_at(1)) {
                            (None, _) => return,
                            (Some(b'/'), Some(b'*')) => {
                                level += 1;
                                self.pos += 2;
                            }
                            (Some(b'*'), Some(b'/')) => {
                                level -= 1;
                                self.pos += 2;
                            }
                            _ => self.pos += 1,
                        }
                    }
                }
                _ => return,
            }
        }
    }

    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    /// `#![enable(...)]`: skipped to its closing bracket.
    fn attribute(&mut self) -> Option<()> {
        self.pos += 1;
        self.eat(b'!');
        self.ws();
        if !self.eat(b'[') {
            return None;
        }
        while let Some(c) = self.peek() {
            self.pos += 1;
            if c == b']' {
                return Some(());
            }
        }
        None
    }

    fn is_ident_start(c: u8) -> bool {
        c.is_ascii_alphabetic() || c == b'_'
    }

    fn is_ident_char(c: u8) -> bool {
        c.is_ascii_alphanumeric() || c == b'_' || c == b'+' || c == b'-' || c == b'.'
    }

    /// An identifier (`name`, `r#type`); returns its text without `r#`.
    fn ident(&mut self) -> Option<String> {
        let start = self.pos;
        if self.peek() == Some(b'r') && self.peek_at(1) == Some(b'#') {
            self.pos += 2;
            let from = self.pos;
            while self.peek().is_some_and(Self::is_ident_char) {
                self.pos += 1;
            }
            return (self.pos > from).then(|| lossy(&self.s[from..self.pos]));
        }
        if !self.peek().is_some_and(Self::is_ident_start) {
            return None;
        }
        while self
            .peek()
            .is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_')
        {
            self.pos += 1;
        }
        Some(lossy(&self.s[start..self.pos]))
    }

    fn value(&mut self) -> Option<Node> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return None;
        }
        let v = self.value_inner();
        self.depth -= 1;
        v
    }

    fn value_inner(&mut self) -> Option<Node> {
        self.ws();
        let start = self.pos;
        let c = self.peek()?;
        match c {
            b'(' => self.parens(start),
            b'[' => {
                self.pos += 1;
                let items = self.sequence(b']')?;
                Some(Node {
                    span: start..self.pos,
                    kind: Kind::Items(items),
                })
            }
            b'{' => {
                self.pos += 1;
                let mut entries = Vec::new();
                loop {
                    self.ws();
                    if self.eat(b'}') {
                        break;
                    }
                    let k = self.value()?;
                    self.ws();
                    if !self.eat(b':') {
                        return None;
                    }
                    let v = self.value()?;
                    entries.push((k, v));
                    self.ws();
                    if !self.eat(b',') {
                        self.ws();
                        if !self.eat(b'}') {
                            return None;
                        }
                        break;
                    }
                }
                Some(Node {
                    span: start..self.pos,
                    kind: Kind::Entries(entries),
                })
            }
            b'"' => {
                let text = self.string()?;
                Some(leaf(start..self.pos, Some(text)))
            }
            b'\'' => {
                self.pos += 1;
                loop {
                    match self.peek()? {
                        b'\\' => self.pos += 2,
                        b'\'' => {
                            self.pos += 1;
                            break;
                        }
                        _ => self.pos += 1,
                    }
                }
                Some(leaf(start..self.pos.min(self.s.len()), None))
            }
            b'b' if self.peek_at(1) == Some(b'"') => {
                self.pos += 1;
                self.string()?;
                Some(leaf(start..self.pos, None))
            }
            b'r' if matches!(self.peek_at(1), Some(b'"')) => {
                let text = self.raw_string()?;
                Some(leaf(start..self.pos, Some(text)))
            }
            b'r' if self.peek_at(1) == Some(b'#')
                && self.s[self.pos + 1..]
                    .iter()
                    .find(|&&c| c != b'#')
                    .is_some_and(|&c| c == b'"') =>
            {
                let text = self.raw_string()?;
                Some(leaf(start..self.pos, Some(text)))
            }
            b'b' if self.peek_at(1) == Some(b'r')
                && matches!(self.peek_at(2), Some(b'"') | Some(b'#')) =>
            {
                self.pos += 1;
                self.raw_string()?;
                Some(leaf(start..self.pos, None))
            }
            c if c == b'-' || c == b'+' || c == b'.' || c.is_ascii_digit() => {
                self.pos += 1;
                while let Some(c) = self.peek() {
                    let prev = self.s[self.pos - 1];
                    let exponent_sign = (c == b'-' || c == b'+') && (prev == b'e' || prev == b'E');
                    if c.is_ascii_alphanumeric() || c == b'_' || c == b'.' || exponent_sign {
                        self.pos += 1;
                    } else {
                        break;
                    }
                }
                Some(leaf(start..self.pos, None))
            }
            c if Self::is_ident_start(c) => {
                self.ident()?;
                self.ws();
                if self.peek() == Some(b'(') {
                    self.parens(start)
                } else {
                    Some(leaf(start..self.pos, None))
                }
            }
            _ => None,
        }
    }

    /// `( ... )` after an optional name starting at `start`: fields or items.
    fn parens(&mut self, start: usize) -> Option<Node> {
        if !self.eat(b'(') {
            return None;
        }
        self.ws();
        // Fields if the first thing is `ident :` (and not `ident ::`).
        let save = self.pos;
        let is_fields = self.ident().is_some() && {
            self.ws();
            self.peek() == Some(b':') && self.peek_at(1) != Some(b':')
        };
        self.pos = save;
        if !is_fields {
            let items = self.sequence(b')')?;
            return Some(Node {
                span: start..self.pos,
                kind: Kind::Items(items),
            });
        }
        let mut fields = Vec::new();
        loop {
            self.ws();
            if self.eat(b')') {
                break;
            }
            let name = self.ident()?;
            self.ws();
            if !self.eat(b':') {
                return None;
            }
            let v = self.value()?;
            fields.push((name, v));
            self.ws();
            if !self.eat(b',') {
                self.ws();
                if !self.eat(b')') {
                    return None;
                }
                break;
            }
        }
        Some(Node {
            span: start..self.pos,
            kind: Kind::Fields(fields),
        })
    }

    /// Comma-separated values up to `close` (consumed).
    fn sequence(&mut self, close: u8) -> Option<Vec<Node>> {
        let mut items = Vec::new();
        loop {
            self.ws();
            if self.eat(close) {
                return Some(items);
            }
            items.push(self.value()?);
            self.ws();
            if !self.eat(b',') {
                self.ws();
                return self.eat(close).then_some(items);
            }
        }
    }

    /// `"..."`: the text between the quotes as written (escapes for `\"` and `\\` resolved).
    fn string(&mut self) -> Option<String> {
        if !self.eat(b'"') {
            return None;
        }
        let mut out = Vec::new();
        loop {
            match self.peek()? {
                b'\\' => {
                    let e = self.peek_at(1)?;
                    match e {
                        b'"' | b'\\' | b'/' => out.push(e),
                        b'n' => out.push(b'\n'),
                        b't' => out.push(b'\t'),
                        b'r' => out.push(b'\r'),
                        _ => out.extend([b'\\', e]),
                    }
                    self.pos += 2;
                }
                b'"' => {
                    self.pos += 1;
                    return Some(lossy(&out));
                }
                c => {
                    out.push(c);
                    self.pos += 1;
                }
            }
        }
    }

    /// `r"..."`, `r#"..."#`: the contents.
    fn raw_string(&mut self) -> Option<String> {
        if !self.eat(b'r') {
            return None;
        }
        let mut hashes = 0;
        while self.eat(b'#') {
            hashes += 1;
        }
        if !self.eat(b'"') {
            return None;
        }
        let from = self.pos;
        loop {
            if self.peek()? == b'"' && (1..=hashes).all(|k| self.peek_at(k) == Some(b'#')) {
                let text = lossy(&self.s[from..self.pos]);
                self.pos += 1 + hashes;
                return Some(text);
            }
            self.pos += 1;
        }
    }
}

fn leaf(span: Range<usize>, text: Option<String>) -> Node {
    Node {
        span,
        kind: Kind::Leaf { text },
    }
}

fn lossy(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// 1-based line and column (in characters, as ron counts them) of byte `offset`.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = floor_char_boundary(src, offset.min(src.len()));
    let before = &src[..offset];
    let line = 1 + before.bytes().filter(|&b| b == b'\n').count();
    let line_start = before.rfind('\n').map_or(0, |k| k + 1);
    let col = 1 + before[line_start..].chars().count();
    (line, col)
}

/// Byte offset of a 1-based line and column (characters), clamped to the text.
pub fn offset_of(src: &str, line: usize, col: usize) -> usize {
    let mut start = 0;
    for _ in 1..line.max(1) {
        match src[start..].find('\n') {
            Some(k) => start += k + 1,
            None => return src.len(),
        }
    }
    let line_text = &src[start..];
    let line_end = line_text.find('\n').unwrap_or(line_text.len());
    let within = line_text[..line_end]
        .char_indices()
        .nth(col.saturating_sub(1))
        .map_or(line_end, |(k, _)| k);
    start + within
}

/// The largest char boundary at or below `i`.
pub fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = r##"#![enable(implicit_some)]
// a comment with ( and "
(
    format: 1, /* nested /* block */ comment */
    bodies: [(name: "crank", mass: 4.2, inertia: Diagonal(0.1, 0.2, 0.3))],
    joints: [Revolute(name: "main", i: "ground.a", j: "crank.axs"), User(type: "h", name: "u", i: "x", params: {"h": 1.5e-3, "k": -2})],
    output: Some((csv: r#"a"b.csv"#)),
)
"##;

    fn text<'a>(src: &'a str, p: &SpecPath) -> Option<&'a str> {
        parse(src)?.find(p).map(|n| &src[n.span.clone()])
    }

    #[test]
    fn paths_resolve_to_their_values() {
        let root = SpecPath::root();
        let j0 = root.field("joints").index(0);
        assert_eq!(text(SRC, &j0.field("j")), Some("\"crank.axs\""));
        assert_eq!(
            text(SRC, &root.field("bodies").index(0).field("inertia")),
            Some("Diagonal(0.1, 0.2, 0.3)")
        );
        let u = root.field("joints").index(1);
        assert_eq!(text(SRC, &u.field("params").key("h")), Some("1.5e-3"));
        assert_eq!(text(SRC, &u.field("params").key("k")), Some("-2"));
        assert_eq!(
            text(SRC, &root.field("output").field("csv")),
            Some("r#\"a\"b.csv\"#")
        );
        assert_eq!(text(SRC, &root.field("nothing")), None);
        assert_eq!(j0.field("j").to_string(), "joints[0].j");
    }

    #[test]
    fn line_and_column_round_trip() {
        let src = "ab\nçd\u{1F600}x\n";
        for (off, lc) in [(0, (1, 1)), (3, (2, 1)), (5, (2, 2)), (10, (2, 4))] {
            assert_eq!(line_col(src, off), lc);
            assert_eq!(offset_of(src, lc.0, lc.1), off);
        }
        assert_eq!(offset_of(src, 9, 9), src.len());
    }

    #[test]
    fn garbage_gives_up_without_panicking() {
        for s in [
            "", "(", "(a: ", "\"abc", "r#\"x", "[1, 2", "{1: }", "((((", "'a", "/*",
        ] {
            let _ = parse(s);
        }
        let deep = "(".repeat(10_000);
        assert!(parse(&deep).is_none());
    }
}
