//! `solver.rotation_tolerance` reaches the simulation options.

mod common;

use mbd_core::RotationTolerance;
use mbd_model::load_str;

fn with_solver(solver: &str) -> String {
    let src = std::fs::read_to_string(
        common::workspace().join("mbd-model/tests/malformed/rtol_too_large.ron"),
    )
    .unwrap();
    src.lines()
        .skip(1)
        .map(|l| {
            if l.trim_start().starts_with("solver:") {
                format!("    solver: {solver},")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn rotation_tolerance_is_model_unless_given() {
    let registry = common::registry();
    let cases = [
        ("(end_time: 1.0)", RotationTolerance::Model),
        (
            "(end_time: 1.0, rotation_tolerance: Model)",
            RotationTolerance::Model,
        ),
        (
            "(end_time: 1.0, rotation_tolerance: BodySize)",
            RotationTolerance::BodySize,
        ),
    ];
    for (solver, expected) in cases {
        let loaded = load_str(&with_solver(solver), "solver.ron", &registry)
            .unwrap_or_else(|e| panic!("{solver}: {e}"));
        assert_eq!(loaded.options.rotation_tolerance, expected, "{solver}");
    }
}
