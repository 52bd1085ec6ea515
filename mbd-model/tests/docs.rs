//! Every ```ron block of docs/model-format.md is valid: a complete model loads, and an
//! element example deserializes as the element it shows (STYLE.md rule 10).

mod common;

use mbd_model::spec::*;
use mbd_model::{load_str, ron_options};

fn parses_as<T: serde::de::DeserializeOwned>(src: &str) -> bool {
    ron_options().from_str::<T>(src).is_ok()
}

#[test]
fn every_ron_example_in_the_format_doc_is_valid() {
    let doc = std::fs::read_to_string(common::workspace().join("docs/model-format.md")).unwrap();
    let mut blocks = Vec::new();
    let mut lines = doc.lines();
    while let Some(line) = lines.next() {
        if line.trim() == "```ron" {
            let body: Vec<&str> = lines.by_ref().take_while(|l| l.trim() != "```").collect();
            blocks.push(body.join("\n"));
        }
    }
    assert!(blocks.len() >= 25, "only {} ron blocks", blocks.len());
    let registry = common::registry();
    for b in &blocks {
        if b.contains("format:") {
            if let Err(e) = load_str(b, "doc.ron", &registry) {
                panic!("complete model in the doc does not load: {e}\n{b}");
            }
            continue;
        }
        let ok = parses_as::<BodySpec>(b)
            || parses_as::<MarkerSpec>(b)
            || parses_as::<JointSpec>(b)
            || parses_as::<MotionSpec>(b)
            || parses_as::<ForceSpec>(b)
            || parses_as::<CouplerSpec>(b)
            || parses_as::<ElementSpec>(b)
            || parses_as::<SectionSpec>(b)
            || parses_as::<SolverSpec>(b)
            || parses_as::<OutputSpec>(b)
            || parses_as::<InertiaSpec>(b)
            || parses_as::<OrientationSpec>(b)
            || parses_as::<ComponentsSpec>(b);
        assert!(ok, "this doc example is no valid element:\n{b}");
    }
}
