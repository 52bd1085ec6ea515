//! `mbd sweep`: a sweep's table against single `mbd run`s of its points, its exit status
//! for bad input, and a rerun that runs nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn mbd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mbd"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("running mbd")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mbd-cli-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn a_sweep_row_is_what_mbd_run_gives_for_its_point() {
    let dir = scratch("table");
    let spec = workspace().join("examples/sweeps/spring_mass.ron");
    let o = mbd(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("6 points: 6 run now, 0 done before, 0 failed"),
        "{stdout}"
    );
    let table = std::fs::read_to_string(dir.join("table.csv")).unwrap();
    let row: Vec<&str> = table.lines().nth(4).unwrap().split(',').collect();
    assert_eq!(&row[..4], ["3", "p3", "0.8", "4000"]);
    // The same point by `mbd run`.
    let summary = dir.join("run.json");
    let o = mbd(&[
        "run",
        workspace()
            .join("examples/models/spring_mass.ron")
            .to_str()
            .unwrap(),
        "--set",
        "solver.end_time=0.5",
        "--set",
        "bodies[mass].mass=0.8",
        "--set",
        "elements[spring].stiffness=4000",
        "--out",
        dir.join("run.csv").to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let z = s["final_state"]["mass.z"].as_f64().unwrap();
    assert_eq!(row[4].parse::<f64>().unwrap(), z, "z_final");
    let steps = s["statistics"]["steps"].as_f64().unwrap();
    assert_eq!(row[8].parse::<f64>().unwrap(), steps, "steps");
    // The sweep's own summary of the point is mbd run's, but for the wall time and name.
    let mine: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("runs/p3/summary.json")).unwrap())
            .unwrap();
    assert_eq!(mine["final_state"], s["final_state"]);
    assert_eq!(mine["statistics"], s["statistics"]);
    // A rerun runs nothing.
    let o = mbd(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("0 run now, 6 done before"), "{stdout}");
}

#[test]
fn bad_input_exits_with_status_2_and_says_where() {
    let dir = scratch("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("s.ron");
    std::fs::write(
        &f,
        "(\n  base: Model(file: \"m.ron\"),\n  parameters: Grid([(path: \"a\", values: [1.0])]),\n  outputs: [Summary(ky: \"x\")],\n)\n",
    )
    .unwrap();
    let o = mbd(&[
        "sweep",
        f.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("s.ron:4:"), "{stderr}");
    // A missing base file: named.
    std::fs::write(
        &f,
        "(base: Model(file: \"missing.ron\"), parameters: Grid([(path: \"a\", values: [1.0])]))",
    )
    .unwrap();
    let o = mbd(&[
        "sweep",
        f.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("missing.ron"), "{stderr}");
    // --threads checked when parsed.
    let o = mbd(&["sweep", f.to_str().unwrap(), "--out", "x", "--threads", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--threads"));
}
