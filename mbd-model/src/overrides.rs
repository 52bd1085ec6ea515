//! Parameter overrides: `PATH=VALUE` names one number of a RON description and replaces it.
//!
//! ```text
//! bodies[crank].mass=12.5                 the element of `bodies` whose name is "crank"
//! elements[mount_rl].stiffness[2]=2e6     the third component of a tuple
//! elements[mount_rl].stiffness.z=2e6      .x .y .z: aliases for [0] [1] [2] of a tuple
//! bodies[0].position.x=0.1                a list element by its index
//! solver.rtol=1e-8                        a field (written into the struct if it is omitted)
//! ```
//!
//! A path is a field name followed by steps: `.field`, `[index]`, `[name]` (the list element
//! whose `name` field is that string; quote it, `["3"]`, for a name that is all digits) and
//! `.x` / `.y` / `.z` on a tuple. One-element wrappers (`Some(..)`, `Deg(..)`, a newtype
//! variant) are transparent, so `motions[stroke].harmonics[0].phase=30` sets the degrees of
//! `phase: Deg(..)`: the value is in the unit the file writes there.
//!
//! **Where they apply.** To the model *text*, before it is parsed: the number as written is
//! replaced, and a field the file omits is written into its struct (`solver.max_step`);
//! then the text is parsed, checked and compiled exactly as a file would be, so an override
//! gets every check a value in the file gets (a negative mass is refused as such). This
//! works for any RON description the framework reads (a model, an engine). A path that
//! names nothing, or names something that is not a number, is an error located in the file
//! at the deepest element the path did reach, with the names it could have meant.

use crate::error::{ErrorKind, LoadError};
use crate::locate::{self, Kind, Node};
use std::fmt;
use std::ops::Range;

/// One step of an override path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PathStep {
    /// `.name`.
    Field(String),
    /// `[3]`.
    Index(usize),
    /// `[crank]` or `["3"]`: the list element whose `name` is this.
    Named(String),
}

/// `PATH=VALUE`: a number of a RON description to replace (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The path as written.
    pub path: String,
    /// Its steps.
    pub steps: Vec<PathStep>,
    /// The new value.
    pub value: f64,
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.path, self.value)
    }
}

impl std::str::FromStr for Override {
    type Err = String;

    /// Parse `PATH=VALUE` (for the command line: the message says what is wrong).
    fn from_str(s: &str) -> Result<Self, String> {
        let (path, value) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}`: expected PATH=VALUE, e.g. bodies[crank].mass=12.5"))?;
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| format!("`{s}`: the value `{value}` is not a number"))?;
        if !value.is_finite() {
            return Err(format!("`{s}`: the value must be finite"));
        }
        Override::new(path.trim(), value)
    }
}

impl Override {
    /// An override of `path` (module docs) to `value`.
    pub fn new(path: &str, value: f64) -> Result<Self, String> {
        Ok(Override {
            path: path.to_string(),
            steps: parse_path(path)?,
            value,
        })
    }
}

fn parse_path(path: &str) -> Result<Vec<PathStep>, String> {
    let bad = |why: &str| Err(format!("override path `{path}`: {why}"));
    let mut steps = Vec::new();
    let mut rest = path;
    let mut first = true;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix('[') {
            let Some(end) = r.find(']') else {
                return bad("a `[` without its `]`");
            };
            let sel = r[..end].trim();
            steps.push(
                if let Some(q) = sel.strip_prefix('"').and_then(|q| q.strip_suffix('"')) {
                    PathStep::Named(q.to_string())
                } else if let Ok(i) = sel.parse::<usize>() {
                    PathStep::Index(i)
                } else if sel.is_empty() {
                    return bad("an empty `[]`");
                } else {
                    PathStep::Named(sel.to_string())
                },
            );
            rest = &r[end + 1..];
        } else {
            let r = if first {
                rest
            } else if let Some(r) = rest.strip_prefix('.') {
                r
            } else {
                return bad("expected `.field` or `[..]` after each step");
            };
            let end = r.find(['.', '[']).unwrap_or(r.len());
            let name = &r[..end];
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return bad("a field name is letters, digits and `_`");
            }
            steps.push(PathStep::Field(name.to_string()));
            rest = &r[end..];
        }
        first = false;
    }
    if steps.is_empty() {
        return bad("empty");
    }
    Ok(steps)
}

/// What an override does to the text: replace `span` by `text`.
struct Edit {
    span: Range<usize>,
    text: String,
    /// For a field written into a struct that omits it: the struct's span and the field.
    inserted_into: Option<(Range<usize>, String)>,
}

/// `source` with every override applied (module docs); `file` names it in errors. The
/// overrides must name distinct values.
pub fn apply_overrides(
    source: &str,
    file: &str,
    overrides: &[Override],
) -> Result<String, LoadError> {
    Ok(edit(source, file, overrides)?.0)
}

/// [`apply_overrides`], then the text parsed as `T`: a field written into a struct that
/// does not have it (a misspelt `solver.rtoll`) is reported against the override, located
/// at the struct in the original file, with ron's reason (the fields it expected). Other
/// parse errors are left to the caller's loader, which locates them in the returned text.
pub fn apply_overrides_as<T: serde::de::DeserializeOwned>(
    source: &str,
    file: &str,
    overrides: &[Override],
) -> Result<String, LoadError> {
    let (text, placed) = edit(source, file, overrides)?;
    if let Err(e) = crate::loader::ron_options().from_str::<T>(&text) {
        let at = locate::offset_of(&text, e.span.start.line, e.span.start.col);
        for (range, o, structure) in &placed {
            if range.start <= at && at <= range.end {
                return Err(LoadError::at_span(
                    source,
                    file,
                    ErrorKind::Override,
                    Some(structure.clone()),
                    format!(
                        "--set {}: the field cannot be written here: {}",
                        o.path, e.code
                    ),
                    "into this element",
                    Some("check the field's spelling against docs/model-format.md".into()),
                ));
            }
        }
    }
    Ok(text)
}

/// The edited text and, for each field written into a struct, its range in that text,
/// its override and the struct's span in `source`.
type Placed<'o> = Vec<(Range<usize>, &'o Override, Range<usize>)>;

fn edit<'o>(
    source: &str,
    file: &str,
    overrides: &'o [Override],
) -> Result<(String, Placed<'o>), LoadError> {
    if overrides.is_empty() {
        return Ok((source.to_string(), Vec::new()));
    }
    let Some(tree) = locate::parse(source) else {
        // Not followable: let the parser report the syntax error of the file itself.
        crate::loader::parse_ron::<ron::Value>(source, file)?;
        return Err(LoadError::at_span(
            source,
            file,
            ErrorKind::Override,
            None,
            "overrides cannot be applied: the file's structure could not be followed",
            "",
            None,
        ));
    };
    let mut edits: Vec<(Edit, &Override)> = Vec::new();
    for o in overrides {
        let edit = resolve(source, file, &tree, o)?;
        if let Some((_, other)) = edits.iter().find(|(e, _)| overlaps(e, &edit)) {
            return Err(LoadError::at_span(
                source,
                file,
                ErrorKind::Override,
                Some(edit.span.clone()),
                format!(
                    "overrides `{}` and `{}` name the same value",
                    other.path, o.path
                ),
                "set twice",
                None,
            ));
        }
        edits.push((edit, o));
    }
    edits.sort_by_key(|(e, _)| e.span.start);
    let mut placed = Vec::new();
    let mut shift = 0isize;
    for (e, o) in &edits {
        let start = (e.span.start as isize + shift) as usize;
        if let Some((structure, _)) = &e.inserted_into {
            placed.push((start..start + e.text.len(), *o, structure.clone()));
        }
        shift += e.text.len() as isize - e.span.len() as isize;
    }
    let mut out = source.to_string();
    for (e, _) in edits.iter().rev() {
        out.replace_range(e.span.clone(), &e.text);
    }
    Ok((out, placed))
}

/// Whether two edits change the same value: overlapping replacements, or the same field
/// written into the same struct (two different fields written in at one place are fine).
fn overlaps(a: &Edit, b: &Edit) -> bool {
    match (&a.inserted_into, &b.inserted_into) {
        (Some((sa, fa)), Some((sb, fb))) => sa == sb && fa == fb,
        (None, None) => a.span.start < b.span.end && b.span.start < a.span.end,
        _ => false,
    }
}

/// The edit for `o`, or the located reason it names nothing.
fn resolve(src: &str, file: &str, tree: &Node, o: &Override) -> Result<Edit, LoadError> {
    let fail = |node: &Node, message: String, label: &str, help: Option<String>| {
        LoadError::at_span(
            src,
            file,
            ErrorKind::Override,
            Some(node.span.clone()),
            format!("--set {}: {message}", o.path),
            label,
            help,
        )
    };
    let mut node = tree;
    for (k, step) in o.steps.iter().enumerate() {
        match child(node, step) {
            Some(c) => node = c,
            None => {
                // A list indexed or named is reported as the list (even of one element);
                // a field is looked for through wrappers (`Some((..))`).
                let node_here = match (&node.kind, step) {
                    (Kind::Items(_), PathStep::Index(_) | PathStep::Named(_)) => node,
                    _ => unwrap(node),
                };
                // An omitted field of a struct, as the last step: write it in.
                if let (PathStep::Field(name), Kind::Fields(_), true) =
                    (step, &node_here.kind, k + 1 == o.steps.len())
                {
                    return insert_field(src, node_here, name, o.value).ok_or_else(|| {
                        fail(
                            node_here,
                            format!("cannot write `{name}` here"),
                            "here",
                            None,
                        )
                    });
                }
                let done = render(&o.steps[..k]);
                let (message, help) = missing(node_here, step, &done);
                return Err(fail(node_here, message, "the path ends here", help));
            }
        }
    }
    let node = unwrap(node);
    let text = &src[node.span.clone()];
    match &node.kind {
        Kind::Leaf { text: None } if parse_number(text).is_some() => Ok(Edit {
            span: node.span.clone(),
            text: number_text(text, o.value),
            inserted_into: None,
        }),
        _ => Err(fail(
            node,
            format!(
                "names `{}`, not a number",
                text.chars().take(60).collect::<String>()
            ),
            "not a number",
            Some("an override sets one number; name a component, e.g. `.x` or `[0]`".into()),
        )),
    }
}

/// A one-element wrapper's content (`Some(x)`, `Deg(x)`), repeatedly.
fn unwrap(mut node: &Node) -> &Node {
    for _ in 0..8 {
        match &node.kind {
            Kind::Items(items) if items.len() == 1 => node = &items[0],
            _ => break,
        }
    }
    node
}

/// The child `step` names, looking through one-element wrappers when `node` itself has none.
fn child<'n>(node: &'n Node, step: &PathStep) -> Option<&'n Node> {
    let direct = match (&node.kind, step) {
        (Kind::Fields(fields), PathStep::Field(name)) => {
            unique(fields.iter().filter(|(n, _)| n == name).map(|(_, v)| v))
        }
        (Kind::Items(items), PathStep::Field(axis)) if items.len() > 1 => {
            let i = ["x", "y", "z"].iter().position(|a| a == axis)?;
            items.get(i)
        }
        (Kind::Items(items), PathStep::Index(i)) => items.get(*i),
        (Kind::Items(items), PathStep::Named(name)) => {
            unique(items.iter().filter(|it| name_of(it) == Some(name.as_str())))
        }
        _ => None,
    };
    match (&node.kind, direct) {
        (_, Some(c)) => Some(c),
        (Kind::Items(items), None) if items.len() == 1 => child(&items[0], step),
        _ => None,
    }
}

fn unique<'n>(mut it: impl Iterator<Item = &'n Node>) -> Option<&'n Node> {
    let first = it.next()?;
    it.next().is_none().then_some(first)
}

/// The `name` field of a struct element (through wrappers), if it is a string.
fn name_of(node: &Node) -> Option<&str> {
    match &unwrap(node).kind {
        Kind::Fields(fields) => {
            fields
                .iter()
                .find(|(n, _)| n == "name")
                .and_then(|(_, v)| match &v.kind {
                    Kind::Leaf { text: Some(t) } => Some(t.as_str()),
                    _ => None,
                })
        }
        _ => None,
    }
}

/// Why `step` finds nothing in `node`, and what it could have been.
fn missing(node: &Node, step: &PathStep, done: &str) -> (String, Option<String>) {
    let at = if done.is_empty() {
        "the file".to_string()
    } else {
        format!("`{done}`")
    };
    let list = |names: Vec<String>| {
        let n = names.len();
        let mut shown: Vec<String> = names.into_iter().take(12).collect();
        if n > 12 {
            shown.push(format!("… ({n} in all)"));
        }
        shown.join(", ")
    };
    match (&node.kind, step) {
        (Kind::Fields(fields), _) => {
            let names: Vec<String> = fields.iter().map(|(n, _)| n.clone()).collect();
            (
                format!("{at} has no {}", describe(step)),
                Some(format!("its fields: {}", list(names))),
            )
        }
        (Kind::Items(items), PathStep::Named(name))
            if items
                .iter()
                .filter(|it| name_of(it) == Some(name.as_str()))
                .count()
                > 1 =>
        {
            let count = items
                .iter()
                .filter(|it| name_of(it) == Some(name.as_str()))
                .count();
            (
                format!("{at} has {count} elements named {name:?}"),
                Some(
                    "a name must pick one element; give them distinct names or use an index".into(),
                ),
            )
        }
        (Kind::Items(items), PathStep::Named(_)) => {
            let names: Vec<String> = items
                .iter()
                .filter_map(name_of)
                .map(|n| format!("{n:?}"))
                .collect();
            (
                format!("{at} has no element named {:?}", step_text(step)),
                Some(if names.is_empty() {
                    format!(
                        "its elements have no names; index them, [0] to [{}]",
                        items.len().saturating_sub(1)
                    )
                } else {
                    format!("its names: {}", list(names))
                }),
            )
        }
        (Kind::Items(items), _) => (
            format!("{at} has {} elements; no {}", items.len(), describe(step)),
            Some(if items.len() <= 3 {
                "a tuple's components are [0], [1], [2] or .x, .y, .z".into()
            } else {
                format!(
                    "indices run from [0] to [{}]",
                    items.len().saturating_sub(1)
                )
            }),
        ),
        _ => (
            format!("{at} is a single value; it has no {}", describe(step)),
            None,
        ),
    }
}

fn step_text(step: &PathStep) -> String {
    match step {
        PathStep::Field(n) | PathStep::Named(n) => n.clone(),
        PathStep::Index(i) => i.to_string(),
    }
}

fn describe(step: &PathStep) -> String {
    match step {
        PathStep::Field(n) => format!("field `{n}`"),
        PathStep::Index(i) => format!("element [{i}]"),
        PathStep::Named(n) => format!("element named {n:?}"),
    }
}

fn render(steps: &[PathStep]) -> String {
    let mut s = String::new();
    for (k, st) in steps.iter().enumerate() {
        match st {
            PathStep::Field(n) if k == 0 => s.push_str(n),
            PathStep::Field(n) => {
                s.push('.');
                s.push_str(n)
            }
            PathStep::Index(i) => s.push_str(&format!("[{i}]")),
            PathStep::Named(n) => s.push_str(&format!("[{n}]")),
        }
    }
    s
}

/// Write `name: value,` first in the struct `node` (after its opening parenthesis).
fn insert_field(src: &str, node: &Node, name: &str, value: f64) -> Option<Edit> {
    let open = node.span.start + src[node.span.clone()].find('(')? + 1;
    Some(Edit {
        span: open..open,
        text: format!("{name}: {}, ", number_text("0", value)),
        inserted_into: Some((node.span.clone(), name.to_string())),
    })
}

fn parse_number(text: &str) -> Option<f64> {
    let t = text.trim().replace('_', "");
    t.parse::<f64>()
        .ok()
        .or_else(|| t.parse::<i64>().ok().map(|i| i as f64))
}

/// `value` written the way the replaced `old` token was: an integer for an integer field
/// when the value is integral, else a float RON reads as one (always with `.` or `e`).
fn number_text(old: &str, value: f64) -> String {
    let integer = !old.contains(['.', 'e', 'E']) && !old.contains("inf") && !old.contains("NaN");
    if integer && value.fract() == 0.0 && value.abs() < 9.0e15 {
        return format!("{}", value as i64);
    }
    let s = format!("{value:?}");
    if s.contains(['.', 'e', 'E']) {
        s
    } else {
        format!("{s}.0")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = r#"(
    format: 1,
    bodies: [
        (name: "crank", mass: 2.0, position: (0.0, -0.25, 1e-3)),
        (name: "rod", mass: 1, inertia: Diagonal(0.1, 0.2, 0.3)),
    ],
    motions: [Displacement(name: "stroke", phase: Deg(30.0))],
    solver: (end_time: 1.0),
)"#;

    fn set(path: &str, v: f64) -> Result<String, LoadError> {
        apply_overrides(SRC, "m.ron", &[Override::new(path, v).unwrap()])
    }

    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Small {
        format: u32,
        solver: SmallSolver,
    }
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct SmallSolver {
        end_time: f64,
        #[serde(default)]
        rtol: Option<f64>,
    }

    #[test]
    fn a_field_written_in_must_exist() {
        let src = "(format: 1, solver: (end_time: 1.0))";
        let set =
            |p: &str| apply_overrides_as::<Small>(src, "s.ron", &[Override::new(p, 1e-9).unwrap()]);
        assert!(
            set("solver.rtol")
                .unwrap()
                .contains("(rtol: 1e-9, end_time")
        );
        let e = set("solver.rtoll").unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Override);
        assert!(
            e.message()
                .contains("--set solver.rtoll: the field cannot be written here"),
            "{e:?}"
        );
        assert!(e.message().contains("rtol"), "{e:?}");
        assert_eq!((e.line(), e.column()), (Some(1), Some(21)));
    }

    #[test]
    fn paths_reach_names_indices_components_and_wrappers() {
        assert!(
            set("bodies[crank].mass", 12.5)
                .unwrap()
                .contains("mass: 12.5, position")
        );
        assert!(
            set("bodies[1].mass", 3.0)
                .unwrap()
                .contains("\"rod\", mass: 3,")
        );
        assert!(
            set("bodies[1].mass", 3.5)
                .unwrap()
                .contains("\"rod\", mass: 3.5,")
        );
        assert!(
            set("bodies[crank].position.y", 0.1)
                .unwrap()
                .contains("(0.0, 0.1, 1e-3)")
        );
        assert!(
            set("bodies[crank].position[2]", -2e-3)
                .unwrap()
                .contains("(0.0, -0.25, -0.002)")
        );
        assert!(
            set("bodies[rod].inertia.z", 0.4)
                .unwrap()
                .contains("Diagonal(0.1, 0.2, 0.4)")
        );
        assert!(
            set("motions[stroke].phase", 45.0)
                .unwrap()
                .contains("Deg(45.0)")
        );
        assert!(
            set("solver.end_time", 2.0)
                .unwrap()
                .contains("(end_time: 2.0)")
        );
        assert!(
            set("solver.rtol", 1e-9)
                .unwrap()
                .contains("(rtol: 1e-9, end_time: 1.0)")
        );
        let order = set("solver.max_order", 3.0).unwrap();
        assert!(order.contains("(max_order: 3, end_time"), "{order}");
        // Two fields written into one struct (`--rtol` and `--max-step` on a file with
        // neither).
        let both = apply_overrides(
            SRC,
            "m.ron",
            &[
                Override::new("solver.rtol", 1e-9).unwrap(),
                Override::new("solver.max_step", 1e-3).unwrap(),
            ],
        )
        .unwrap();
        assert!(
            both.contains("(rtol: 1e-9, max_step: 0.001, end_time: 1.0)"),
            "{both}"
        );
        // The result is still RON.
        let out = set("bodies[crank].position.x", 1e20).unwrap();
        assert!(out.contains("(1e20, -0.25"), "{out}");
        ron::from_str::<ron::Value>(&out).unwrap();
    }

    #[test]
    fn a_path_that_names_nothing_is_located_with_what_it_could_be() {
        let e = set("bodies[crank2].mass", 1.0).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Override);
        assert!(e.message().contains("no element named \"crank2\""), "{e:?}");
        assert!(
            format!("{:?}", e).contains("\\\"crank\\\", \\\"rod\\\""),
            "{e:?}"
        );
        assert_eq!(e.line(), Some(3));
        let e = set("bodies[crank].position.w", 1.0).unwrap_err();
        assert!(
            e.message()
                .contains("`bodies[crank].position` has 3 elements; no field `w`"),
            "{e:?}"
        );
        assert_eq!(e.line(), Some(4));
        let e = set("bodies[crank].massive.x", 1.0).unwrap_err();
        assert!(
            e.message()
                .contains("`bodies[crank]` has no field `massive`"),
            "{e:?}"
        );
        let twice = SRC.replace("\"rod\"", "\"crank\"");
        let e = apply_overrides(
            &twice,
            "m.ron",
            &[Override::new("bodies[crank].mass", 1.0).unwrap()],
        )
        .unwrap_err();
        assert!(
            e.message().contains("has 2 elements named \"crank\""),
            "{e:?}"
        );
        let e = set("bodies[crank].name", 1.0).unwrap_err();
        assert!(e.message().contains("not a number"), "{e:?}");
        let e = set("bodies[crank].position", 1.0).unwrap_err();
        assert!(e.message().contains("not a number"), "{e:?}");
        let e = set("bodies[7].mass", 1.0).unwrap_err();
        assert!(e.message().contains("has 2 elements"), "{e:?}");
        let e = apply_overrides(
            SRC,
            "m.ron",
            &[
                Override::new("bodies[0].mass", 1.0).unwrap(),
                Override::new("bodies[crank].mass", 2.0).unwrap(),
            ],
        )
        .unwrap_err();
        assert!(e.message().contains("name the same value"), "{e:?}");
    }

    #[test]
    fn the_command_line_form_is_checked() {
        let o: Override = "bodies[crank].mass=12.5".parse().unwrap();
        assert_eq!(
            o.steps,
            vec![
                PathStep::Field("bodies".into()),
                PathStep::Named("crank".into()),
                PathStep::Field("mass".into())
            ]
        );
        assert_eq!(o.value, 12.5);
        let o: Override = r#"bodies["3"].mass=1"#.parse().unwrap();
        assert_eq!(o.steps[1], PathStep::Named("3".into()));
        for bad in [
            "bodies.mass",
            "=1",
            "a=b",
            "a=inf",
            "a[=1",
            "a..b=1",
            "a[]=1",
            "a b=1",
        ] {
            if bad == "bodies.mass" {
                assert!(
                    bad.parse::<Override>()
                        .unwrap_err()
                        .contains("expected PATH=VALUE")
                );
            } else {
                assert!(bad.parse::<Override>().is_err(), "{bad}");
            }
        }
    }
}
