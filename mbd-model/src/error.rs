//! Load errors that point into the model file (STYLE.md rule 8).

use crate::locate::{self, SpecPath};
use miette::{
    Diagnostic, LabeledSpan, MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents,
};
use std::fmt;
use std::ops::Range;
use std::path::PathBuf;

/// What went wrong, for matching; the message says it in words.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The file could not be read.
    Io,
    /// The file is larger than the loader reads (`MAX_MODEL_BYTES`).
    TooLarge,
    /// The file is not UTF-8 text.
    Encoding,
    /// RON syntax, or a value of the wrong type or shape (from ron).
    Syntax,
    /// An unsupported `format` version.
    Format,
    /// A name that refers to no marker.
    UnknownMarker,
    /// A name that refers to no body.
    UnknownBody,
    /// A `User` constraint type that is not registered.
    UnknownUserType,
    /// An output channel that the model does not have.
    UnknownChannel,
    /// Two elements of one kind share a name.
    DuplicateName,
    /// A zero axis, or x and z axes that are parallel.
    DegenerateAxis,
    /// A physically impossible or out-of-range value (mass, inertia, times, tolerances,
    /// non-finite numbers).
    InvalidValue,
    /// A user constructor refused its arguments.
    UserConstraint,
    /// The core refused the model (see the message).
    Model,
    /// A parameter override (`--set PATH=VALUE`) names nothing in the model, or no number.
    Override,
}

/// A problem found after parsing, located by its spec path; resolved into a [`LoadError`].
#[derive(Debug, Clone)]
pub(crate) struct Problem {
    pub kind: ErrorKind,
    pub message: String,
    /// The offending value, labelled with `label`.
    pub path: SpecPath,
    pub label: String,
    pub help: Option<String>,
    /// Secondary labels (e.g. "first defined here").
    pub related: Vec<(SpecPath, String)>,
}

impl Problem {
    pub fn new(
        kind: ErrorKind,
        path: SpecPath,
        message: impl Into<String>,
        label: impl Into<String>,
    ) -> Self {
        Problem {
            kind,
            message: message.into(),
            path,
            label: label.into(),
            help: None,
            related: Vec::new(),
        }
    }

    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    pub fn related(mut self, path: SpecPath, label: impl Into<String>) -> Self {
        self.related.push((path, label.into()));
        self
    }
}

/// A model file that could not be loaded: the file, line and column, the element by name, and
/// what was expected. Renders with source and labels through [`miette`].
pub struct LoadError(Box<Inner>);

impl fmt::Debug for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LoadError")
            .field("kind", &self.0.kind)
            .field("message", &self.0.message)
            .field("file", &self.0.file)
            .field("location", &self.0.location)
            .field("spec_path", &self.0.spec_path)
            .field("help", &self.0.help)
            .finish_non_exhaustive()
    }
}

#[derive(Debug)]
struct Inner {
    kind: ErrorKind,
    message: String,
    file: String,
    location: Option<(usize, usize)>,
    spec_path: Option<String>,
    labels: Vec<(Range<usize>, String)>,
    help: Option<String>,
    source_code: Option<RonSource>,
    io: Option<std::io::Error>,
}

impl LoadError {
    /// The file could not be read.
    pub(crate) fn io(path: &std::path::Path, e: std::io::Error) -> Self {
        LoadError(Box::new(Inner {
            kind: ErrorKind::Io,
            message: format!("cannot read the model file: {e}"),
            file: path.display().to_string(),
            location: None,
            spec_path: None,
            labels: Vec::new(),
            help: None,
            source_code: None,
            io: Some(e),
        }))
    }

    /// The file is larger than `limit` bytes: `length` from its metadata, `None` for a stream
    /// that delivered more.
    pub(crate) fn too_large(path: &std::path::Path, length: Option<u64>, limit: u64) -> Self {
        let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
        let size = match length {
            Some(n) => format!("is {n} bytes ({:.1} MiB), more than", mib(n)),
            None => "delivers more than".to_string(),
        };
        LoadError(Box::new(Inner {
            kind: ErrorKind::TooLarge,
            message: format!(
                "the model file {size} the {limit} bytes ({:.0} MiB) a model may have",
                mib(limit)
            ),
            file: path.display().to_string(),
            location: None,
            spec_path: None,
            labels: Vec::new(),
            help: Some("is this the model file? (see docs/model-format.md, \"Size\")".to_string()),
            source_code: None,
            io: None,
        }))
    }

    /// The file's `bytes` are not UTF-8 (`e`): located at the first invalid byte, the text
    /// shown with invalid bytes replaced by U+FFFD.
    pub(crate) fn encoding(path: &std::path::Path, bytes: &[u8], e: std::str::Utf8Error) -> Self {
        let good = e.valid_up_to();
        let shown = String::from_utf8_lossy(bytes).into_owned();
        // The lossy text equals the input up to `good`, where the replacement (3 bytes) starts.
        let (line, col) = locate::line_col(&shown, good);
        let file = path.display().to_string();
        let bad: Vec<String> = bytes[good..]
            .iter()
            .take(e.error_len().unwrap_or(bytes.len() - good).max(1))
            .map(|b| format!("0x{b:02X}"))
            .collect();
        let mut err = LoadError(Box::new(Inner {
            kind: ErrorKind::Encoding,
            message: format!(
                "the model file is not UTF-8 text: byte {} ({}) at line {line}, column {col} is \
                 not valid UTF-8",
                good + 1,
                bad.join(" ")
            ),
            file: file.clone(),
            location: Some((line, col)),
            spec_path: None,
            labels: vec![(good..good + '\u{FFFD}'.len_utf8(), "not UTF-8".to_string())],
            help: Some(
                "model files are UTF-8 text; re-save the file as UTF-8 (e.g. `iconv -f \
                 latin1 -t utf-8`)"
                    .to_string(),
            ),
            source_code: Some(RonSource::new(&file, &shown)),
            io: None,
        }));
        err.normalize(&shown);
        err
    }

    /// A ron error, located by its span (a blank span is moved past blanks and comments
    /// onto the offending token).
    pub(crate) fn syntax(src: &str, file: &str, e: &ron::error::SpannedError) -> Self {
        let mut start = locate::offset_of(src, e.span.start.line, e.span.start.col);
        let mut end = locate::offset_of(src, e.span.end.line, e.span.end.col).max(start);
        if src[start..end].trim().is_empty() && e.code != ron::Error::Eof {
            start = skip_blanks(src, start);
            end = token_end(src, start);
        }
        let found = src[start..end].chars().take(40).collect::<String>();
        let field = context_field(src, start);
        let element = enclosing_name(src, start);
        let variant = enclosing_variant(src, start);
        let (message, label, help) = describe_ron(
            &e.code,
            field.as_deref(),
            element.as_deref(),
            variant.as_deref(),
            &found,
        );
        let mut err = LoadError(Box::new(Inner {
            kind: ErrorKind::Syntax,
            message,
            file: file.to_string(),
            location: Some(locate::line_col(src, start)),
            spec_path: None,
            labels: vec![(start..end, label)],
            help,
            source_code: Some(RonSource::new(file, src)),
            io: None,
        }));
        err.normalize(src);
        err
    }

    /// A semantic problem, its path located in `tree` if it resolves there.
    pub(crate) fn from_problem(
        src: &str,
        file: &str,
        tree: Option<&locate::Node>,
        p: Problem,
    ) -> Self {
        let find = |path: &SpecPath| tree.and_then(|t| t.find(path)).map(|n| n.span.clone());
        let mut labels = Vec::new();
        if let Some(span) = find(&p.path) {
            labels.push((span, p.label.clone()));
        }
        if !labels.is_empty() {
            for (path, text) in &p.related {
                if let Some(span) = find(path) {
                    labels.push((span, text.clone()));
                }
            }
        }
        let location = labels.first().map(|(s, _)| locate::line_col(src, s.start));
        let mut err = LoadError(Box::new(Inner {
            kind: p.kind,
            message: p.message,
            file: file.to_string(),
            location,
            spec_path: Some(p.path.to_string()),
            labels,
            help: p.help,
            source_code: Some(RonSource::new(file, src)),
            io: None,
        }));
        err.normalize(src);
        err
    }

    /// An out-of-range value in a RON file that another crate parsed (an engine description,
    /// say): the value at `path` is located in `src` when it resolves there, and the error
    /// names the file, line and column, and `message`.
    pub fn invalid_value(
        src: &str,
        file: &str,
        path: SpecPath,
        message: impl Into<String>,
        label: impl Into<String>,
    ) -> Self {
        let tree = locate::parse(src);
        Self::from_problem(
            src,
            file,
            tree.as_ref(),
            Problem::new(ErrorKind::InvalidValue, path, message, label),
        )
    }

    /// A problem at byte range `span` of `src` (or the whole file without one), for errors
    /// found in the text rather than in the parsed spec (overrides).
    pub(crate) fn at_span(
        src: &str,
        file: &str,
        kind: ErrorKind,
        span: Option<Range<usize>>,
        message: impl Into<String>,
        label: impl Into<String>,
        help: Option<String>,
    ) -> Self {
        let label: String = label.into();
        let labels: Vec<_> = span.into_iter().map(|s| (s, label.clone())).collect();
        let location = labels.first().map(|(s, _)| locate::line_col(src, s.start));
        let mut err = LoadError(Box::new(Inner {
            kind,
            message: message.into(),
            file: file.to_string(),
            location,
            spec_path: None,
            labels,
            help,
            source_code: Some(RonSource::new(file, src)),
            io: None,
        }));
        err.normalize(src);
        err
    }

    /// Keep every label inside the text and on character boundaries.
    fn normalize(&mut self, src: &str) {
        for (span, _) in &mut self.0.labels {
            let start = locate::floor_char_boundary(src, span.start);
            let end = locate::floor_char_boundary(src, span.end).max(start);
            *span = start..end;
        }
    }

    /// What kind of problem.
    pub fn kind(&self) -> ErrorKind {
        self.0.kind
    }

    /// The message without the file and location.
    pub fn message(&self) -> &str {
        &self.0.message
    }

    /// The file name as given to the loader.
    pub fn file(&self) -> &str {
        &self.0.file
    }

    /// 1-based line of the offending text, if located.
    pub fn line(&self) -> Option<usize> {
        self.0.location.map(|l| l.0)
    }

    /// 1-based column (in characters) of the offending text, if located.
    pub fn column(&self) -> Option<usize> {
        self.0.location.map(|l| l.1)
    }

    /// Path of the offending value in the spec, e.g. `joints[0].j` (semantic errors only).
    pub fn spec_path(&self) -> Option<&str> {
        self.0.spec_path.as_deref()
    }

    /// Byte range of the primary label, if located.
    pub fn span(&self) -> Option<Range<usize>> {
        self.0.labels.first().map(|(s, _)| s.clone())
    }

    /// The hint, if any ("did you mean ...").
    pub fn help_text(&self) -> Option<&str> {
        self.0.help.as_deref()
    }

    /// The path of the file that could not be read (I/O errors only).
    pub fn io_path(&self) -> Option<PathBuf> {
        self.0.io.as_ref().map(|_| PathBuf::from(&self.0.file))
    }
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.0.location, &self.0.spec_path) {
            (Some((line, col)), _) => write!(f, "{}:{line}:{col}: {}", self.0.file, self.0.message),
            (None, Some(path)) => write!(f, "{} (at {path}): {}", self.0.file, self.0.message),
            (None, None) => write!(f, "{}: {}", self.0.file, self.0.message),
        }
    }
}

impl std::error::Error for LoadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.io.as_ref().map(|e| e as _)
    }
}

impl Diagnostic for LoadError {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        let code = match self.0.kind {
            ErrorKind::Io => "mbd::io",
            ErrorKind::TooLarge => "mbd::too_large",
            ErrorKind::Encoding => "mbd::encoding",
            ErrorKind::Syntax => "mbd::syntax",
            ErrorKind::Format => "mbd::format",
            ErrorKind::UnknownMarker => "mbd::unknown_marker",
            ErrorKind::UnknownBody => "mbd::unknown_body",
            ErrorKind::UnknownUserType => "mbd::unknown_user_type",
            ErrorKind::UnknownChannel => "mbd::unknown_channel",
            ErrorKind::DuplicateName => "mbd::duplicate_name",
            ErrorKind::DegenerateAxis => "mbd::degenerate_axis",
            ErrorKind::InvalidValue => "mbd::invalid_value",
            ErrorKind::UserConstraint => "mbd::user_constraint",
            ErrorKind::Model => "mbd::model",
            ErrorKind::Override => "mbd::override",
        };
        Some(Box::new(code))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.0.help.as_ref().map(|h| Box::new(h) as _)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        if self.0.labels.is_empty() {
            None
        } else {
            self.0.source_code.as_ref().map(|s| s as _)
        }
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        if self.0.labels.is_empty() {
            return None;
        }
        Some(Box::new(self.0.labels.iter().enumerate().map(
            |(k, (s, t))| {
                let span = (s.start, s.end - s.start);
                if k == 0 {
                    LabeledSpan::new_primary_with_span(Some(t.clone()), span)
                } else {
                    LabeledSpan::new_with_span(Some(t.clone()), span)
                }
            },
        )))
    }
}

/// The model text for miette, with columns counted in characters (as ron and the messages
/// count them; miette's own `str` source counts bytes in its location header).
#[derive(Debug)]
struct RonSource {
    name: String,
    text: String,
}

impl RonSource {
    fn new(name: &str, text: &str) -> Self {
        RonSource {
            name: name.to_string(),
            text: text.to_string(),
        }
    }
}

impl SourceCode for RonSource {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let inner = self
            .text
            .read_span(span, context_lines_before, context_lines_after)?;
        let start = inner.span().offset().min(self.text.len());
        let line_start = self.text[..locate::floor_char_boundary(&self.text, start)]
            .rfind('\n')
            .map_or(0, |k| k + 1);
        let column = self.text[line_start..locate::floor_char_boundary(&self.text, start)]
            .chars()
            .count();
        Ok(Box::new(
            MietteSpanContents::new_named(
                self.name.clone(),
                inner.data(),
                *inner.span(),
                inner.line(),
                column,
                inner.line_count(),
            )
            .with_language("ron"),
        ))
    }
}

/// Offset of the first character at or after `i` that is not blank or in a comment.
fn skip_blanks(src: &str, mut i: usize) -> usize {
    let b = src.as_bytes();
    loop {
        match (b.get(i), b.get(i + 1)) {
            (Some(c), _) if c.is_ascii_whitespace() => i += 1,
            (Some(b'/'), Some(b'/')) => {
                while b.get(i).is_some_and(|&c| c != b'\n') {
                    i += 1;
                }
            }
            _ => return i,
        }
    }
}

/// End of the token starting at `i` (a string, or up to a delimiter or blank), at most one
/// line; empty at the end of the text.
fn token_end(src: &str, i: usize) -> usize {
    let rest = &src[i..];
    let mut chars = rest.char_indices();
    match chars.next() {
        None => i,
        Some((_, '"')) => {
            let mut escaped = false;
            for (k, c) in chars {
                match c {
                    '\n' => return i + k,
                    '\\' if !escaped => escaped = true,
                    '"' if !escaped => return i + k + 1,
                    _ => escaped = false,
                }
            }
            src.len()
        }
        Some((_, c)) if "()[]{},:".contains(c) => i + c.len_utf8(),
        Some(_) => {
            let stop = rest
                .char_indices()
                .find(|(_, c)| c.is_whitespace() || "()[]{},:".contains(*c))
                .map_or(rest.len(), |(k, _)| k);
            i + stop
        }
    }
}

/// The field whose value contains byte `i`: the identifier before the nearest `name:` that
/// encloses it (a hint for messages only).
fn context_field(src: &str, i: usize) -> Option<String> {
    let before = &src[..i];
    let ident_before_colon = |text: &str| -> Option<String> {
        let t = text.trim_end();
        let t = t.strip_suffix(':')?;
        let t = t.trim_end();
        let start = t
            .char_indices()
            .rev()
            .take_while(|(_, c)| c.is_ascii_alphanumeric() || *c == '_')
            .last()
            .map(|(k, _)| k)?;
        let name = &t[start..];
        (!name.is_empty() && !name.starts_with(|c: char| c.is_ascii_digit()))
            .then(|| name.to_string())
    };
    if let Some(name) = ident_before_colon(before) {
        return Some(name);
    }
    // Walk out of the innermost unclosed bracket, then past a variant name.
    let mut depth = 0usize;
    for (k, c) in before.char_indices().rev() {
        match c {
            ')' | ']' | '}' => depth += 1,
            '(' | '[' | '{' if depth > 0 => depth -= 1,
            '(' | '[' | '{' => {
                let head = before[..k].trim_end();
                let head = head.trim_end_matches(|c: char| c.is_ascii_alphanumeric() || c == '_');
                return ident_before_colon(head);
            }
            _ => {}
        }
    }
    None
}

/// The element a ron struct name stands for, in the format's words.
fn element_word(outer: &str) -> Option<&'static str> {
    Some(match outer {
        "ModelSpec" => "the model",
        "BodySpec" => "body",
        "MarkerSpec" => "marker",
        "JointMarkers" | "Custom" => "joint",
        "User" => "user constraint",
        "Angle" | "Displacement" => "motion",
        "DisplacementHarmonicSpec" => "harmonic",
        "LoadSpec" => "force",
        "Gear" => "gear coupler",
        "Linear" => "coupler",
        "CouplerTermSpec" => "coupler term",
        "MarkerPair" => "marker pair",
        "Beam" => "beam",
        "Bushing" => "bushing",
        "SpringDamper" => "spring-damper",
        "TorsionSpring" => "torsion spring",
        "Impact" => "impact",
        "General" | "Circular" | "Tube" => "section",
        "SolverSpec" => "solver",
        "OutputSpec" => "output",
        "ComponentsSpec" => "velocity components",
        "HarmonicSpec" => "harmonic",
        "Euler313" | "Axes" => "orientation",
        _ => return None,
    })
}

/// What the variants of a ron enum name are, in the format's words.
fn variant_word(outer: &str) -> Option<&'static str> {
    Some(match outer {
        "JointSpec" => "joint type",
        "MotionSpec" => "motion type",
        "ForceSpec" => "force type",
        "Angle" => "angle unit",
        "AngularSpeed" => "speed unit",
        "InertiaSpec" => "inertia form",
        "OrientationSpec" => "orientation form",
        "DirectionSpec" => "direction",
        "PrimitiveSpec" => "primitive",
        "AxisSpec" => "axis",
        "TimeFunctionSpec" | "ScaleSpec" => "scale function",
        "ShapeSpec" => "function shape",
        "CouplerSpec" => "coupler type",
        "CoordinateSpec" => "joint coordinate",
        "ElementSpec" => "element type",
        "SectionSpec" => "section form",
        "RotationToleranceSpec" => "rotation tolerance",
        _ => return None,
    })
}

/// Which bytes of `b` are inside strings or `//` comments (their brackets do not count).
fn strings_and_comments(b: &[u8]) -> Vec<bool> {
    let mut skip = vec![false; b.len()];
    let mut k = 0;
    while k < b.len() {
        match b[k] {
            b'"' => {
                let from = k;
                k += 1;
                while k < b.len() && b[k] != b'"' {
                    k += if b[k] == b'\\' { 2 } else { 1 };
                }
                for s in skip.iter_mut().take((k + 1).min(b.len())).skip(from) {
                    *s = true;
                }
            }
            b'/' if b.get(k + 1) == Some(&b'/') => {
                while k < b.len() && b[k] != b'\n' {
                    skip[k] = true;
                    k += 1;
                }
            }
            _ => {}
        }
        k += 1;
    }
    skip
}

/// The name of the innermost named value (`Displacement(..)`, `Beam(..)`) enclosing byte
/// `i`, `Some(..)` wrappers left out (a hint for messages only).
fn enclosing_variant(src: &str, i: usize) -> Option<String> {
    let b = &src.as_bytes()[..i.min(src.len())];
    let skip = strings_and_comments(b);
    let mut depth = 0usize;
    for k in (0..b.len()).rev() {
        if skip[k] {
            continue;
        }
        match b[k] {
            b')' | b']' | b'}' => depth += 1,
            b'(' | b'[' | b'{' if depth > 0 => depth -= 1,
            b'(' => {
                let head = src[..k].trim_end();
                let start = head
                    .char_indices()
                    .rev()
                    .take_while(|(_, c)| c.is_ascii_alphanumeric() || *c == '_')
                    .last()
                    .map(|(s, _)| s);
                if let Some(s) = start {
                    let name = &head[s..];
                    if name != "Some" && !name.starts_with(|c: char| c.is_ascii_digit()) {
                        return Some(name.to_string());
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// The `name: "..."` of the innermost parenthesized element enclosing byte `i`, if it is
/// written before `i` (a hint for messages only).
fn enclosing_name(src: &str, i: usize) -> Option<String> {
    let b = &src.as_bytes()[..i.min(src.len())];
    let skip = strings_and_comments(b);
    let mut depth = 0usize;
    let mut open = None;
    for k in (0..b.len()).rev() {
        if skip[k] {
            continue;
        }
        match b[k] {
            b')' | b']' | b'}' => depth += 1,
            b'(' | b'[' | b'{' if depth > 0 => depth -= 1,
            b'(' => {
                open = Some(k);
                break;
            }
            b'[' | b'{' => return None,
            _ => {}
        }
    }
    let open = open?;
    // `name:` at the element's own level, followed by a string.
    let mut depth = 0usize;
    let mut k = open + 1;
    while k < b.len() {
        if !skip[k] {
            match b[k] {
                b'(' | b'[' | b'{' => depth += 1,
                b')' | b']' | b'}' => depth = depth.saturating_sub(1),
                b'n' if depth == 0
                    && b[k..].starts_with(b"name")
                    && (k == 0 || !(b[k - 1].is_ascii_alphanumeric() || b[k - 1] == b'_')) =>
                {
                    let rest = src[k + 4..i.min(src.len())].trim_start();
                    let rest = rest.strip_prefix(':')?.trim_start();
                    let rest = rest.strip_prefix('"')?;
                    let end = rest.find('"')?;
                    return Some(rest[..end].to_string());
                }
                _ => {}
            }
        }
        k += 1;
    }
    None
}

/// What a field of the format expects, for hints; `variant` is the named value the field
/// is in (`Displacement`, `Beam`, ...), where the same field name means different things.
fn expected_form(field: &str, variant: Option<&str>) -> Option<&'static str> {
    let translational = matches!(variant, Some("Displacement" | "DisplacementHarmonicSpec"));
    let vector = matches!(variant, Some("Bushing"));
    let shape = matches!(variant, Some("Harmonic" | "Step"));
    Some(match field {
        "amplitude" | "offset" | "omega" | "h0" | "h1" if shape => "a number",
        "start" | "amplitude" if translational => "a number, m",
        "speed" if translational => "a number, m/s",
        "psi" | "theta" | "phi" | "start" | "amplitude" | "phase" | "offset" | "free_angle" => {
            "an angle with its unit: `Deg(30.0)` or `Rad(0.5236)`"
        }
        "speed" => {
            "an angular speed with its unit: `Rpm(3000.0)`, `RadPerS(314.16)` or `DegPerS(90.0)`"
        }
        "inertia" => {
            "`Diagonal(ixx, iyy, izz)` or `Full((ixx, ixy, ixz), (ixy, iyy, iyz), (ixz, iyz, izz))`, kg m²"
        }
        "orientation" => {
            "`Global`, `Euler313(psi: Deg(..), theta: Deg(..), phi: Deg(..))` or `Axes(x: (..), z: (..))`"
        }
        "direction" => "`Global` or `Marker`",
        "scale" => {
            "`Table([(time, factor), ...])`, `Time(shape)`, `Angle(i: \"..\", j: \"..\", shape: ..)` or `Speed(i: \"..\", j: \"..\", shape: ..)`"
        }
        "shape" => {
            "`Table([..])`, `Spline([..])`, `PeriodicSpline(period: .., points: [..])`, `Step(x0: .., h0: .., x1: .., h1: ..)` or `Harmonic(amplitude: .., omega: .., phase: Deg(..), offset: ..)`"
        }
        "period" | "x0" | "x1" | "points" => {
            "the abscissa: a number (s, or rad/s for `Speed`), an angle with its unit (`Deg(..)`, `Rad(..)`) for `Angle`"
        }
        "coordinate" => "`Rotation` or `Translation`",
        "section" => {
            "`General(e: .., g: .., area: .., ixx: .., iyy: .., izz: ..)`, `Circular(e: .., g: .., diameter: ..)` or `Tube(e: .., g: .., outer_diameter: .., inner_diameter: ..)`"
        }
        "driver" | "driven" => "the markers of a joint: `(i: \"..\", j: \"..\")`",
        "terms" => {
            "a list of 2 or 3 terms `(i: \"..\", j: \"..\", coordinate: Rotation, ratio: ..)`"
        }
        "table" => "a list of `(deflection m, force N)` points",
        "shear_area_ratios" => "two numbers `(asy, asz)`",
        "stiffness"
        | "damping"
        | "torsional_stiffness"
        | "torsional_damping"
        | "preload_force"
        | "preload_torque"
            if vector =>
        {
            "three numbers `(x, y, z)` in marker J's axes"
        }
        "position" | "origin" | "z_axis" | "x_axis" | "gravity" | "value" | "x" | "z" => {
            "three numbers `(x, y, z)`"
        }
        "velocity" | "angular_velocity" => {
            "components `(x: .., y: .., z: ..)`; leave out the free ones"
        }
        "mass" => "a number, kg",
        "end_time" | "output_step" | "max_step" => "a number, s",
        "length" | "free_length" | "diameter" | "outer_diameter" | "inner_diameter"
        | "penetration" | "trigger" => "a number, m",
        "name" | "body" | "marker" | "i" | "j" | "type" | "csv" => "a string in double quotes",
        _ => return None,
    })
}

/// A ron error in the model's words: message, label, help.
fn describe_ron(
    code: &ron::Error,
    field: Option<&str>,
    element: Option<&str>,
    variant: Option<&str>,
    found: &str,
) -> (String, String, Option<String>) {
    use ron::Error as E;
    let list = |names: &[&str]| {
        names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let within = |outer: &Option<String>| {
        let what = outer.as_deref().map(|o| element_word(o).unwrap_or(o));
        match (what, element) {
            (Some(w), Some(n)) => format!(" in {w} \"{n}\""),
            (Some(w), None) => format!(" in {w}"),
            (None, Some(n)) => format!(" in \"{n}\""),
            (None, None) => String::new(),
        }
    };
    let at = match (field, element) {
        (Some(f), Some(e)) => format!("`{f}` of \"{e}\": "),
        (Some(f), None) => format!("`{f}`: "),
        _ => String::new(),
    };
    let found_text = if found.is_empty() {
        "the end of the file".to_string()
    } else {
        format!("`{found}`")
    };
    let form = field.and_then(|f| expected_form(f, variant));
    let form_help = form.map(|f| format!("`{}` takes {f}", field.unwrap_or_default()));
    let expected = |what: &str| {
        (
            format!("{at}expected {what}, found {found_text}"),
            format!("expected {what}"),
            form_help.clone(),
        )
    };
    match code {
        E::NoSuchStructField {
            expected,
            found,
            outer,
        } => {
            let guess = closest(found, expected.iter().copied());
            (
                format!("unknown field `{found}`{}", within(outer)),
                "not a field here".into(),
                Some(match guess {
                    Some(g) => format!("did you mean `{g}`? (fields: {})", list(expected)),
                    None => format!("expected one of the fields {}", list(expected)),
                }),
            )
        }
        E::NoSuchEnumVariant {
            expected,
            found,
            outer,
        } => {
            let guess = closest(found, expected.iter().copied());
            let what = outer.as_deref().and_then(variant_word).unwrap_or("variant");
            (
                format!("{at}unknown {what} `{found}`"),
                "not a variant here".into(),
                Some(match guess {
                    Some(g) => format!("did you mean `{g}`? (variants: {})", list(expected)),
                    None => format!("expected one of {}", list(expected)),
                }),
            )
        }
        E::MissingStructField { field, outer } => (
            format!("missing field `{field}`{}", within(outer)),
            format!("`{field}` is required here"),
            Some(match expected_form(field, outer.as_deref().or(variant)) {
                Some(f) => format!("add `{field}: ...` with {f} (see docs/model-format.md)"),
                None => format!("add `{field}: ...` (see docs/model-format.md)"),
            }),
        ),
        E::DuplicateStructField { field, outer } => (
            format!("field `{field}` is given twice{}", within(outer)),
            "second occurrence".into(),
            None,
        ),
        E::ExpectedDifferentLength { expected, found } => (
            format!("{at}expected {expected}, found {found} elements"),
            "wrong number of elements".into(),
            form_help,
        ),
        E::InvalidValueForType { expected, found } => (
            format!("{at}expected {expected}, found {found}"),
            "wrong type".into(),
            form_help,
        ),
        E::InvalidIdentifier(_) | E::SuggestRawIdentifier(_) | E::ExpectedIdentifier => {
            match form {
                Some(f) => (
                    format!("{at}expected {f}, found {found_text}"),
                    "expected a typed value or variant".into(),
                    Some(
                        "quantities other than SI numbers are typed (`Deg(..)`, `Rpm(..)`, ...), \
                         see docs/model-format.md"
                            .into(),
                    ),
                ),
                None => expected("a name (a variant or field)"),
            }
        }
        E::ExpectedFloat | E::ExpectedInteger => expected("a number"),
        E::ExpectedString | E::ExpectedStringEnd => expected("a string in double quotes"),
        E::ExpectedBoolean => expected("`true` or `false`"),
        E::ExpectedArray => expected("a list `[...]`"),
        E::ExpectedArrayEnd => expected("`,` or the closing `]`"),
        E::ExpectedMap => expected("a map `{...}`"),
        E::ExpectedMapEnd => expected("`,` or the closing `}`"),
        E::ExpectedMapColon => expected("`:` after the map key"),
        E::ExpectedStructLike | E::ExpectedNamedStructLike(_) => {
            expected("a parenthesized value `(...)`")
        }
        E::ExpectedStructLikeEnd => expected("`,` or the closing `)`"),
        E::ExpectedComma => (
            format!("expected a comma, found {found_text}"),
            "a comma is missing before this".into(),
            Some("separate fields and list elements with `,`".into()),
        ),
        E::Eof => (
            "unexpected end of file".into(),
            "the file ends here".into(),
            Some("a bracket or parenthesis is not closed".into()),
        ),
        E::TrailingCharacters => (
            format!("unexpected text after the model: {found_text}"),
            "after the end of the model".into(),
            Some("the model is one parenthesized value; is a bracket closed too early?".into()),
        ),
        E::Message(m) => (format!("{at}{m}"), "here".into(), form_help),
        other => {
            let m = other.to_string();
            let mut c = m.chars();
            let m = match c.next() {
                Some(first) => first.to_lowercase().chain(c).collect(),
                None => m,
            };
            (format!("{at}{m}"), "here".into(), form_help)
        }
    }
}

/// The closest of `names` to `name`, for "did you mean": within an edit distance of a third
/// of the length (transpositions count once), or Jaro-Winkler similarity above 0.85.
pub(crate) fn closest<'a>(name: &str, names: impl Iterator<Item = &'a str>) -> Option<String> {
    let len = name.chars().count();
    names
        .filter(|n| *n != name)
        .map(|n| {
            let d = strsim::osa_distance(name, n);
            let jw = strsim::jaro_winkler(name, n);
            (d, jw, n)
        })
        .filter(|(d, jw, _)| *d <= (len / 3).max(1) || *jw > 0.85)
        .min_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)))
        .map(|(_, _, n)| n.to_string())
}
