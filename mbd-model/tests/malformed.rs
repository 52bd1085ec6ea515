//! The malformed-model corpus: every `tests/malformed/*.ron` is refused with the message,
//! location and hint its first line states:
//!
//! ```text
//! // expect: LINE:COL | fragment | fragment ...
//! ```
//!
//! (`-:-` for an error without a location). Fragments are matched against the rendered
//! error: the one-line message (with file:line:col), the help, and the miette report.

mod common;

use mbd_model::load_str;
use miette::{GraphicalReportHandler, GraphicalTheme};
use std::path::PathBuf;

struct Expectation {
    location: Option<(usize, usize)>,
    fragments: Vec<String>,
}

fn expectation(path: &std::path::Path, src: &str) -> Expectation {
    let first = src.lines().next().unwrap_or_default();
    let spec = first
        .strip_prefix("// expect:")
        .unwrap_or_else(|| panic!("{}: first line must be `// expect: ...`", path.display()));
    let mut parts = spec.split('|').map(str::trim);
    let loc = parts.next().unwrap_or_default();
    let location = if loc == "-:-" {
        None
    } else {
        let (l, c) = loc
            .split_once(':')
            .unwrap_or_else(|| panic!("{}: bad location {loc:?}", path.display()));
        Some((l.parse().expect("line"), c.parse().expect("column")))
    };
    Expectation {
        location,
        fragments: parts.map(str::to_string).collect(),
    }
}

fn render(e: &mbd_model::LoadError) -> String {
    let mut out = String::new();
    GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(200)
        .render_report(&mut out, e)
        .expect("rendering a report");
    out
}

#[test]
fn malformed_models_are_refused_with_their_messages() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/malformed");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    assert!(files.len() >= 70, "the corpus has {} files", files.len());
    let registry = common::registry();
    let mut failures = Vec::new();
    for path in &files {
        let src = std::fs::read_to_string(path).unwrap();
        let want = expectation(path, &src);
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let err = match load_str(&src, &name, &registry) {
            Ok(_) => {
                failures.push(format!("{name}: loaded without error"));
                continue;
            }
            Err(e) => e,
        };
        let report = render(&err);
        let text = format!(
            "{err}\nhelp: {}\n{report}",
            err.help_text().unwrap_or_default()
        );
        if std::env::var_os("MBD_SHOW_ERRORS").is_some() {
            println!("==== {name}\n{text}");
        }
        let got = err.line().zip(err.column());
        if got != want.location {
            failures.push(format!(
                "{name}: location {got:?}, expected {:?}\n{text}",
                want.location
            ));
        }
        if let Some((line, col)) = want.location {
            let prefix = format!("{name}:{line}:{col}: ");
            if !err.to_string().starts_with(&prefix) {
                failures.push(format!(
                    "{name}: message does not start with {prefix:?}: {err}"
                ));
            }
        }
        for f in &want.fragments {
            if !text.contains(f.as_str()) {
                failures.push(format!("{name}: missing {f:?} in\n{text}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
