//! Sweeps end to end: the points of a grid, a list and a Latin hypercube, located errors in
//! a bad sweep file, a failed point that leaves the sweep going, resuming, a table that does
//! not depend on the threads, and outputs against a closed form and against `mbd run`'s.

use mbd_sweep::{SweepOptions, SweepSpec, run_point, run_sweep};
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn sweeps() -> PathBuf {
    workspace().join("examples/sweeps")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mbd-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn spring_sweep() -> SweepSpec {
    SweepSpec::from_file(sweeps().join("spring_mass.ron"))
        .unwrap()
        .resolve(&sweeps())
        .unwrap()
}

fn options(threads: usize) -> SweepOptions {
    SweepOptions {
        threads: Some(threads),
        ..Default::default()
    }
}

#[test]
fn grid_points_vary_the_last_axis_fastest() {
    let spec = SweepSpec::from_str(
        r#"(base: Model(file: "m.ron"), parameters: Grid([
            (path: "a", values: [1.0, 2.0]),
            (path: "b", range: (10.0, 30.0, 3)),
        ]))"#,
        "grid.ron",
    )
    .unwrap();
    let p = spec.points();
    let v: Vec<(f64, f64)> = p.iter().map(|p| (p.values[0].1, p.values[1].1)).collect();
    assert_eq!(
        v,
        [
            (1.0, 10.0),
            (1.0, 20.0),
            (1.0, 30.0),
            (2.0, 10.0),
            (2.0, 20.0),
            (2.0, 30.0)
        ]
    );
    assert_eq!(p[5].id, "p5");
    assert_eq!(p[0].values[0].0, "a");
}

#[test]
fn list_points_are_the_listed_ones() {
    let spec = SweepSpec::from_str(
        r#"(base: Model(file: "m.ron"), parameters: List(paths: ["a", "b"],
            points: [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0], [9.0, 10.0],
                     [11.0, 12.0], [13.0, 14.0], [15.0, 16.0], [17.0, 18.0], [19.0, 20.0],
                     [21.0, 22.0]]))"#,
        "list.ron",
    )
    .unwrap();
    let p = spec.points();
    assert_eq!(p.len(), 11);
    assert_eq!(
        p[10].values,
        [("a".to_string(), 21.0), ("b".to_string(), 22.0)]
    );
    // Ids padded to the widest index.
    assert_eq!(p[3].id, "p03");
}

#[test]
fn latin_hypercube_has_one_point_per_stratum_and_repeats_with_its_seed() {
    let text = |seed: u64| {
        format!(
            r#"(base: ClutchWhoop(), parameters: LatinHypercube(n: 20, seed: {seed}, bounds: [
                (path: "case.rpm", low: 1500.0, high: 4500.0),
                (path: "clutch.lever_mass", low: 0.1, high: 0.3),
                (path: "engine.shaft.web_width", low: 0.05, high: 0.07),
            ]))"#
        )
    };
    let spec = SweepSpec::from_str(&text(42), "lhs.ron").unwrap();
    let p = spec.points();
    assert_eq!(p.len(), 20);
    let bounds = [(1500.0, 4500.0), (0.1, 0.3), (0.05, 0.07)];
    for (j, (lo, hi)) in bounds.iter().enumerate() {
        let mut strata: Vec<usize> = p
            .iter()
            .map(|q| {
                let u = (q.values[j].1 - lo) / (hi - lo);
                assert!((0.0..1.0).contains(&u));
                (u * 20.0).floor() as usize
            })
            .collect();
        strata.sort();
        assert_eq!(strata, (0..20).collect::<Vec<_>>(), "parameter {j}");
    }
    assert_eq!(
        SweepSpec::from_str(&text(42), "lhs.ron").unwrap().points(),
        p
    );
    assert_ne!(
        SweepSpec::from_str(&text(43), "lhs.ron").unwrap().points(),
        p
    );
    // Random: within the bounds, reproducible with the seed.
    let random = text(42).replace("LatinHypercube", "Random");
    let r = SweepSpec::from_str(&random, "random.ron").unwrap().points();
    assert_eq!(
        r,
        SweepSpec::from_str(&random, "random.ron").unwrap().points()
    );
    assert!(r.iter().all(|q| (1500.0..4500.0).contains(&q.values[0].1)));
    assert_ne!(r, p);
}

#[test]
fn a_bad_sweep_file_is_an_error_with_its_line_and_column() {
    // A misspelt field: a syntax error located by ron.
    let e = SweepSpec::from_str(
        "(\n    base: Model(file: \"m.ron\"),\n    parameters: Grid([(path: \"a\", valuse: [1.0])]),\n)",
        "bad.ron",
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("bad.ron:3:"), "{msg}");
    assert!(msg.contains("valuse"), "{msg}");
    // A semantic error: an axis with both values and a range, located at the axis.
    let e = SweepSpec::from_str(
        "(\n    base: Model(file: \"m.ron\"),\n    parameters: Grid([\n        (path: \"a\", values: [1.0], range: (0.0, 1.0, 2)),\n    ]),\n)",
        "both.ron",
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("both.ron:4:9:"), "{msg}");
    assert!(msg.contains("exactly one of"), "{msg}");
    // A path that is no override path, located at the string.
    let e = SweepSpec::from_str(
        "(base: Model(file: \"m.ron\"), parameters: List(paths: [\"a..b\"], points: [[1.0]]))",
        "path.ron",
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("path.ron:1:55:"), "{e}");
    // A parameter also in `set`: refused at the `set` entry.
    let e = SweepSpec::from_str(
        "(base: ClutchWhoop(), set: [\"case.rpm=3000\"],\n parameters: Grid([(path: \"case.rpm\", values: [2000.0])]))",
        "twice.ron",
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("twice.ron:1:29:"), "{e}");
    assert!(e.to_string().contains("both set here and swept"), "{e}");
    // From a file: the file's name in the message.
    let dir = scratch("bad-file");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("s.ron");
    std::fs::write(&f, "(base: Model(file: \"m.ron\"), parameters: Grid([]))").unwrap();
    let e = SweepSpec::from_file(&f).unwrap_err();
    assert!(
        e.to_string().starts_with(&format!("{}:1:", f.display())),
        "{e}"
    );
    assert!(e.to_string().contains("at least one axis"), "{e}");
}

#[test]
fn the_spring_mass_minimum_matches_the_closed_form_and_a_failed_point_does_not_stop_the_sweep() {
    let mut spec = spring_sweep();
    // A seventh point with a negative mass: refused by the loader, a row with its error.
    if let mbd_sweep::Parameters::Grid(axes) = &mut spec.parameters {
        axes[0].values.as_mut().unwrap().push(-1.0);
    }
    let dir = scratch("failed-point");
    let report = run_sweep(&spec, &dir, &options(2)).unwrap();
    assert_eq!(report.rows.len(), 8);
    assert_eq!(report.failed, 2, "the two points of mass −1");
    let (g, c) = (9.81, 6.0);
    for r in &report.rows {
        let (m, k) = (r.parameters[0].1, r.parameters[1].1);
        if m < 0.0 {
            let e = r.error.as_deref().unwrap();
            assert!(e.contains("mass"), "{e}");
            assert!(r.output("mass.z:min").is_none());
            continue;
        }
        assert_eq!(r.error, None);
        // Released at the free length: the first minimum is the static deflection times
        // 1 + exp(−πζ/√(1−ζ²)); sampled every 1 ms, the sampled minimum is within
        // A (1 − cos(ω Δt / 2)) of it, under 1e-3 of the deflection here.
        let zeta = c / (2.0 * (k * m).sqrt());
        let d = m * g / k;
        let expected =
            -d * (1.0 + (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp());
        let min = r.output("mass.z:min").unwrap();
        assert!(
            (min - expected).abs() < 1e-3 * d,
            "m {m}, k {k}: min {min} against {expected}"
        );
        assert!(r.output("statistics.steps").unwrap() > 10.0);
        assert!(dir.join("runs").join(&r.id).join("summary.json").is_file());
    }
    let table = std::fs::read_to_string(dir.join("table.csv")).unwrap();
    assert_eq!(table.lines().count(), 9);
    assert!(table.starts_with(
        "index,id,bodies[mass].mass,elements[spring].stiffness,z_final,mass.z:min,mass.z:mean,mass.z:p2p,statistics.steps,error,wall_time_s\n"
    ));
}

/// The table without its last column (wall time).
fn without_wall_time(table: &str) -> String {
    table
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_table_is_the_same_with_one_and_two_threads_and_a_rerun_skips_done_points() {
    let spec = spring_sweep();
    let (one, two) = (scratch("threads-1"), scratch("threads-2"));
    let a = run_sweep(&spec, &one, &options(1)).unwrap();
    let b = run_sweep(&spec, &two, &options(2)).unwrap();
    assert_eq!((a.ran, b.ran, a.failed), (6, 6, 0));
    let ta = std::fs::read_to_string(&a.table).unwrap();
    let tb = std::fs::read_to_string(&b.table).unwrap();
    // Byte for byte but the wall time.
    assert_eq!(without_wall_time(&ta), without_wall_time(&tb));
    // Resume: remove two points' records, as if killed before they finished; the rerun runs
    // those two only and gives the same table.
    for id in ["p1", "p4"] {
        std::fs::remove_dir_all(two.join("runs").join(id)).unwrap();
    }
    let c = run_sweep(&spec, &two, &options(2)).unwrap();
    assert_eq!((c.ran, c.skipped), (2, 4));
    let tc = std::fs::read_to_string(&c.table).unwrap();
    // The rows kept from before are read back from disk bit for bit (serde_json's
    // `float_roundtrip`: without it a read-back number was off by one unit in the last place).
    assert_eq!(without_wall_time(&tc), without_wall_time(&tb));
    // A rerun with everything done runs nothing.
    assert_eq!(run_sweep(&spec, &two, &options(2)).unwrap().ran, 0);
    // Another spec into the same folder is refused, naming both.
    let mut other = spec.clone();
    other.set.push("solver.rtol=1e-7".into());
    let e = run_sweep(&other, &two, &options(1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("another sweep"), "{e}");
}

#[test]
fn a_point_gives_what_mbd_run_gives() {
    let spec = spring_sweep();
    let point = &spec.points()[3];
    let row = run_point(&spec, point);
    assert_eq!(row.error, None);
    // The same model and overrides through mbd_model's loader and runner, as `mbd run`.
    let model = workspace().join("examples/models/spring_mass.ron");
    let mut sets: Vec<mbd_model::Override> = spec.set.iter().map(|s| s.parse().unwrap()).collect();
    for (p, v) in &point.values {
        sets.push(mbd_model::Override::new(p, *v).unwrap());
    }
    let loaded = mbd_model::load_file_with(&model, &mbd_model::Registry::new(), &sets).unwrap();
    let mut h = mbd_core::results::History::default();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let (summary, failure) =
        mbd_model::run::run(&loaded, "m", loaded.end_time, &mut h, &stop, |_| {});
    assert!(failure.is_none());
    assert_eq!(
        row.output("z_final"),
        summary.final_state.get("mass.z"),
        "the final position"
    );
    let z = h.channel("mass.z").unwrap();
    let min = z.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(row.output("mass.z:min"), Some(min));
    assert_eq!(
        row.output("statistics.steps"),
        Some(summary.statistics.steps as f64)
    );
}

#[test]
fn the_resolved_spec_carries_the_model_text_and_reads_back() {
    let spec = spring_sweep();
    let text = spec.to_ron_string().unwrap();
    assert!(
        text.contains("SpringDamper"),
        "the model's text is embedded"
    );
    let back = SweepSpec::from_str(&text, "resolved.ron").unwrap();
    assert_eq!(back, spec);
    assert!(back.is_resolved());
    // A resolved spec runs from its text alone (a worker without the files).
    let row = run_point(
        &back.resolve(Path::new("/nonexistent")).unwrap(),
        &back.points()[0],
    );
    assert_eq!(row.error, None);
}

#[test]
fn the_example_sweeps_parse() {
    for name in ["whoop_speed.ron", "spring_mass.ron"] {
        let spec = SweepSpec::from_file(sweeps().join(name)).unwrap();
        assert!(!spec.points().is_empty(), "{name}");
    }
    let whoop = SweepSpec::from_file(sweeps().join("whoop_speed.ron")).unwrap();
    let rpm: Vec<f64> = whoop.points().iter().map(|p| p.values[0].1).collect();
    assert_eq!(rpm.len(), 16);
    assert_eq!((rpm[0], rpm[15]), (1500.0, 4500.0));
}

/// A resolved clutch-whoop sweep with an embedded clutch description reads back equal from
/// its own text (`to_ron_string`; written without implicit `Some` it did not), and a
/// description naming a file that is not embedded is an error, not the bundled one.
#[test]
fn a_resolved_whoop_spec_reads_back_and_an_unresolved_one_is_refused() {
    let dir = std::env::temp_dir().join(format!("mbd-sweep-readback-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("clutch.ron"),
        engine_models::clutch::SEED_CLUTCH_RON,
    )
    .unwrap();
    let text = r#"(
        base: ClutchWhoop(clutch: (file: "clutch.ron")),
        parameters: List(paths: ["case.rpm"], points: [[3000.0]]),
        outputs: [Summary(key: "whoop_frequency_hz")],
    )"#;
    let spec = match mbd_sweep::SweepSpec::from_str(text, "whoop.ron") {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    let resolved = spec.resolve(&dir).unwrap();
    let written = resolved.to_ron_string().unwrap();
    let back =
        mbd_sweep::SweepSpec::from_str(&written, "resolved.ron").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back, resolved);
    // Unresolved: the named file's text is not there.
    let point = &spec.points()[0];
    let row = mbd_sweep::run_point(&spec, point);
    let err = row.error.expect("an unresolved description is an error");
    assert!(
        err.contains("clutch.ron") && err.contains("not embedded"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
