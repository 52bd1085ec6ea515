//! The `mbd` binary (moved here from mbd-model with it): exit status 0 / 1 / 2, its reports, and a failed run keeping its CSV.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn mbd(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mbd"))
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .output()
        .expect("running mbd")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mbd-model-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn model(rel: &str) -> String {
    workspace().join(rel).display().to_string()
}

fn test_model(name: &str) -> String {
    workspace()
        .join("mbd-model/tests")
        .join(name)
        .display()
        .to_string()
}

#[test]
fn check_reports_a_good_model_and_exits_0() {
    let dir = scratch("check-ok");
    let o = mbd(&["check", &model("examples/models/slider_crank.ron")], &dir);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    for want in [
        "bodies: 3",
        "constraints: 4 (17 equations)",
        "crankpin      in-line        2 equations  crank.pin -> conrod.big_end",
        "degrees of freedom: 1 (Grübler count 6 × 3 − 17 = 1)",
        "redundant constraints: none",
        "assembly residual: ",
        "initial conditions: consistent",
    ] {
        assert!(out.contains(want), "missing {want:?} in\n{out}");
    }
}

#[test]
fn check_names_the_redundant_joints_of_an_all_revolute_four_bar_and_exits_1() {
    let dir = scratch("check-redundant");
    let o = mbd(
        &["check", &test_model("models/four_bar_revolutes.ron")],
        &dir,
    );
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}\n{err}");
    assert!(out.contains("Grübler count 6 × 3 − 21 = -3"), "{out}");
    assert!(
        out.contains(
            r#"redundant constraints: "d" (equation 3), "d" (equation 4), "d" (equation 5)"#
        ),
        "{out}"
    );
    assert!(err.contains("InLine"), "{err}");
}

#[test]
fn check_of_a_model_that_cannot_be_assembled_exits_1() {
    let dir = scratch("check-unassemblable");
    let o = mbd(&["check", &test_model("models/unassemblable.ron")], &dir);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}\n{err}");
    assert!(out.contains("initial conditions: FAILED"), "{out}");
    assert!(err.contains("cannot be assembled at t = 0 s"), "{err}");
}

#[test]
fn bad_input_exits_2_with_a_located_message() {
    let dir = scratch("bad-input");
    let file = test_model("malformed/unknown_marker.ron");
    for cmd in ["check", "run"] {
        let o = mbd(&[cmd, &file], &dir);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {out}\n{err}");
        assert!(err.contains("unknown_marker.ron:19:55"), "{err}");
        assert!(err.contains(r#"did you mean "rod.pivot"?"#), "{err}");
        assert!(err.contains("not defined"), "{err}");
    }
    let o = mbd(&["check", "no/such/model.ron"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).1.contains("cannot read the model file"),
        "{}",
        text(&o).1
    );
    let o = mbd(
        &[
            "run",
            &model("examples/models/pendulum.ron"),
            "--t-end",
            "-1",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).1.contains(
            "invalid value '-1' for '--t-end <T_END>': out of range: -1 is not in (0, 1e150] s"
        ),
        "{}",
        text(&o).1
    );
    let o = mbd(&["frobnicate"], &dir);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn run_writes_csv_and_summary_and_exits_0() {
    let dir = scratch("run-ok");
    let o = mbd(
        &[
            "run",
            &model("examples/models/pendulum.ron"),
            "--t-end",
            "0.2",
            "--out",
            "out/p.csv",
            "--summary",
            "out/p.json",
        ],
        &dir,
    );
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    let csv = std::fs::read_to_string(dir.join("out/p.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    // The file selects "rod.*" and "pivot.*"; time comes first.
    assert!(
        lines[0].starts_with("time,rod.x,rod.y,rod.z,rod.psi"),
        "{}",
        lines[0]
    );
    assert!(lines[0].ends_with("pivot.angle_rate"), "{}", lines[0]);
    assert_eq!(lines.len(), 1 + 21, "header + 21 rows at 0.01 s to 0.2 s");
    assert!(lines[21].starts_with("2e-1,"), "{}", lines[21]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/p.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "ok");
    assert_eq!(json["t_end_s"], 0.2);
    assert_eq!(json["final_state"]["time"], 0.2);
    assert!(json["statistics"]["steps"].as_u64().unwrap() > 0);
    assert!(json["max_constraint_residual"].as_f64().unwrap() < 1e-8);
    assert!(json["wall_time_s"].as_f64().unwrap() > 0.0);
    // Every channel's last value, also those the CSV leaves out.
    let final_vy = json["final_state"]["rod.vy"].as_f64().unwrap();
    assert!(final_vy.is_finite());
    // time, 18 body channels, 12 reaction channels and 2 read-outs of the revolute.
    assert!(json["final_state"].as_object().unwrap().len() == 1 + 18 + 12 + 2);
}

/// The locking slider-crank fails at t = 0.0524 s (crank angle 30°): exit 1, a message with
/// the simulated time and the cause, and the CSV kept up to the last output before it.
#[test]
fn failing_run_exits_1_and_keeps_its_csv() {
    let dir = scratch("run-fail");
    let o = mbd(
        &[
            "run",
            &test_model("models/locking_slider_crank.ron"),
            "--out",
            "lock.csv",
            "--summary",
            "lock.json",
        ],
        &dir,
    );
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}\n{err}");
    assert!(err.contains("simulation failed"), "{err}");
    assert!(err.contains("t = 0.0523"), "{err}");
    assert!(
        err.contains("results up to t = 0.05 s (11 rows) are in lock.csv"),
        "{err}"
    );
    let csv = std::fs::read_to_string(dir.join("lock.csv")).unwrap();
    let times: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(times.len(), 11);
    assert!((times[10] - 0.05).abs() < 1e-12, "{times:?}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("lock.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "failed");
    assert!(
        json["error"].as_str().unwrap().contains("t = 0.0523"),
        "{}",
        json["error"]
    );
    assert_eq!(json["final_state"]["time"], 0.05);
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `mbd modes` on the spring-mass example (a `SpringDamper` holding a mass on a vertical
/// guide under gravity): the JSON gives `sqrt(k/m)/2π` and `ζ = c/(2 sqrt(km))` within 1e-6,
/// the damped frequency `f sqrt(1 − ζ²)`, and the static deflection `m g / k`.
#[test]
fn modes_of_the_spring_mass_example_match_the_closed_form() {
    let dir = scratch("modes-spring");
    let o = mbd(
        &[
            "modes",
            &model("examples/models/spring_mass.ron"),
            "--json",
            "out/modes.json",
        ],
        &dir,
    );
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    assert!(
        out.contains("1 mode about the static equilibrium at t = 0 s (1 degree of freedom)"),
        "{out}"
    );
    assert!(out.contains("mass  100.00 %"), "{out}");
    let j = json(&dir.join("out/modes.json"));
    let (m, k, c, g): (f64, f64, f64, f64) = (0.8, 2000.0, 6.0, 9.81);
    let f = (k / m).sqrt() / (2.0 * std::f64::consts::PI);
    let zeta = c / (2.0 * (k * m).sqrt());
    assert_eq!(j["dof"], 1);
    assert_eq!(j["operating_point"]["kind"], "static equilibrium");
    let mode = &j["modes"][0];
    let got_f = mode["frequency_hz"].as_f64().unwrap();
    let got_zeta = mode["damping_ratio"].as_f64().unwrap();
    let got_fd = mode["damped_frequency_hz"].as_f64().unwrap();
    println!(
        "spring-mass: {got_f:.9} Hz (exact {f:.9}, rel. error {:.1e}), ζ {got_zeta:.9} (exact {zeta:.9}, error {:.1e}), damped {got_fd:.9} Hz",
        (got_f / f - 1.0).abs(),
        (got_zeta - zeta).abs()
    );
    assert!((got_f / f - 1.0).abs() < 1e-6, "{got_f} Hz vs {f} Hz");
    assert!((got_zeta - zeta).abs() < 1e-6, "ζ {got_zeta} vs {zeta}");
    assert!((got_fd / (f * (1.0 - zeta * zeta).sqrt()) - 1.0).abs() < 1e-6);
    let s = mode["eigenvalue"]["re"].as_f64().unwrap();
    assert!(
        (s + zeta * 2.0 * std::f64::consts::PI * f).abs() < 1e-6 * f,
        "{s}"
    );
    let z = j["operating_point"]["bodies"][0]["position"][2]
        .as_f64()
        .unwrap();
    assert!((z / (-m * g / k) - 1.0).abs() < 1e-9, "equilibrium z = {z}");
    let body = &mode["bodies"][0];
    assert_eq!(body["name"], "mass");
    assert!((body["energy_fraction"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert!((body["energy_translation"][2].as_f64().unwrap() - 1.0).abs() < 1e-9);
    assert!((body["translation"][2].as_f64().unwrap().abs() - 1.0).abs() < 1e-9);

    // About the running state (the mass released from its unstretched position and
    // oscillating at t = 0.3 s), the linear system has the same mode.
    let o = mbd(
        &[
            "modes",
            &model("examples/models/spring_mass.ron"),
            "--at-time",
            "0.3",
            "--json",
            "running.json",
        ],
        &dir,
    );
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    assert!(
        out.contains("about the running state at t = 0.3 s"),
        "{out}"
    );
    let j = json(&dir.join("running.json"));
    assert_eq!(j["operating_point"]["kind"], "running state");
    assert_eq!(j["operating_point"]["t_s"], 0.3);
    let vz = j["operating_point"]["bodies"][0]["velocity"][2]
        .as_f64()
        .unwrap();
    assert!(vz.abs() > 1e-3, "the mass is moving at 0.3 s: vz = {vz}");
    let got_f = j["modes"][0]["frequency_hz"].as_f64().unwrap();
    assert!((got_f / f - 1.0).abs() < 1e-6, "{got_f} Hz vs {f} Hz");
}

/// `mbd modes` on the pendulum example, released 30° off: the equilibrium hangs straight
/// down and its mode is `sqrt(m g l / I_o) / 2π` within 1e-6.
#[test]
fn modes_of_the_pendulum_example_match_the_small_oscillation_frequency() {
    let dir = scratch("modes-pendulum");
    let o = mbd(
        &[
            "modes",
            &model("examples/models/pendulum.ron"),
            "--json",
            "p.json",
        ],
        &dir,
    );
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    let j = json(&dir.join("p.json"));
    let (m, g, l, izz): (f64, f64, f64, f64) = (1.2, 9.81, 0.25, 0.02509);
    let i_o = izz + m * l * l;
    let f = (m * g * l / i_o).sqrt() / (2.0 * std::f64::consts::PI);
    let got = j["modes"][0]["frequency_hz"].as_f64().unwrap();
    println!(
        "pendulum: {got:.9} Hz, exact {f:.9} Hz, rel. error {:.1e}",
        (got / f - 1.0).abs()
    );
    assert!((got / f - 1.0).abs() < 1e-6, "{got} Hz vs {f} Hz");
    assert_eq!(j["modes"][0]["damping_ratio"], 0.0);
    assert_eq!(j["modes"][0]["largest_energy"]["body"], "rod");
    let p = &j["operating_point"]["bodies"][0]["position"];
    assert!(p[0].as_f64().unwrap().abs() < 1e-10, "{p}");
    assert!((p[1].as_f64().unwrap() + l).abs() < 1e-10, "{p}");
}

#[test]
fn modes_exit_codes() {
    let dir = scratch("modes-codes");
    // Bad input: 2.
    let pendulum = model("examples/models/pendulum.ron");
    for args in [
        vec!["modes", pendulum.as_str(), "--at-time", "-1"],
        vec!["modes", pendulum.as_str(), "--at-time", "NaN"],
    ] {
        let o = mbd(&args, &dir);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {:?}", text(&o));
        assert!(
            text(&o).1.contains("for '--at-time <AT_TIME>'") && text(&o).1.contains("[0, 1e150] s"),
            "{:?}",
            text(&o)
        );
    }
    let bad = test_model("malformed/unknown_marker.ron");
    let o = mbd(&["modes", &bad], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("unknown_marker.ron:19:55"));
    let o = mbd(
        &["modes", &pendulum, "--json", "/dev/null/no/such/dir/m.json"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
    // No equilibrium (a free body under gravity): 1, with the reason.
    std::fs::write(
        dir.join("falling.ron"),
        r#"(
    format: 1,
    gravity: (0.0, 0.0, -9.81),
    bodies: [(name: "stone", mass: 1.0, inertia: Diagonal(1e-3, 1e-3, 1e-3),
              position: (0.0, 0.0, 1.0), orientation: Global)],
    solver: (end_time: 1.0),
)"#,
    )
    .unwrap();
    let o = mbd(&["modes", "falling.ron"], &dir);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}\n{err}");
    assert!(err.contains("no static equilibrium found"), "{err}");
    assert!(err.contains("--at-time"), "{err}");
    // Linearized while falling, it has six rigid-body (zero-frequency) modes: 0.
    let o = mbd(&["modes", "falling.ron", "--at-time", "0.1"], &dir);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    assert!(out.contains("(6 degrees of freedom)"), "{out}");
}

/// The spring-mass example with its body renamed to `name` (markers and channels follow).
fn spring_mass_named(dir: &Path, name: &str) -> PathBuf {
    let src = std::fs::read_to_string(model("examples/models/spring_mass.ron")).unwrap();
    let path = dir.join("named.ron");
    std::fs::write(&path, src.replace("\"mass", &format!("\"{name}"))).unwrap();
    path
}

/// Issue 17 item 7: a 70 000-character body name (beyond the 65 535 a `{:width$}` width
/// allows) panicked `mbd check` and `mbd modes`; the name column is now capped at
/// `NAME_COLUMN_MAX` characters and longer names overflow it.
#[test]
fn a_70000_character_name_is_printed_without_a_panic() {
    let dir = scratch("long-name");
    let name = "m".repeat(70_000);
    let file = spring_mass_named(&dir, &name);
    let file = file.to_str().unwrap();
    let o = mbd(&["check", file], &dir);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        out.contains(&format!("\n  {name}  mass 0.8 kg  at (0, 0, 0) m\n")),
        "{}",
        &out[..out.len().min(400)]
    );
    // Short names are still padded to one column.
    assert!(
        out.contains("\n  guide   "),
        "{}",
        &out[..out.len().min(400)]
    );
    let o = mbd(&["modes", file], &dir);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        out.contains(&format!("  {name}  100.00 %")),
        "{}",
        &out[..400]
    );
}

/// Issue 17 items 9 and 13: every numeric flag of `mbd run` and `mbd modes` is checked when
/// the arguments are parsed: exit 2, the flag and its allowed range named, nothing written.
#[test]
fn numeric_flags_out_of_their_range_exit_2_naming_flag_and_range() {
    let dir = scratch("flag-ranges");
    let pendulum = model("examples/models/pendulum.ron");
    for (flag, value, range) in [
        ("--t-end", "-1", "(0, 1e150] s"),
        ("--t-end", "0", "(0, 1e150] s"),
        ("--t-end", "inf", "(0, 1e150] s"),
        ("--t-end", "1e300", "(0, 1e150] s"),
        ("--rtol", "0", "[1e-13, 0.1)"),
        ("--rtol", "2", "[1e-13, 0.1)"),
        ("--rtol", "0.1", "[1e-13, 0.1)"),
        ("--rtol", "1e-300", "[1e-13, 0.1)"),
        ("--rtol", "NaN", "[1e-13, 0.1)"),
        ("--rtol", "tight", "[1e-13, 0.1)"),
        ("--max-step", "0", "[1e-9, 1e150] s"),
        ("--max-step", "-5", "[1e-9, 1e150] s"),
        ("--max-step", "1e-300", "[1e-9, 1e150] s"),
    ] {
        let o = mbd(&["run", &pendulum, flag, value, "--out", "never.csv"], &dir);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {out}\n{err}");
        assert!(
            err.contains(&format!("invalid value '{value}' for '{flag} <")),
            "{flag} {value}: {err}"
        );
        assert!(err.contains(range), "{flag} {value}: {err}");
        assert!(!dir.join("never.csv").exists(), "{flag} {value} wrote");
    }
    for value in ["-1", "NaN", "-inf"] {
        let o = mbd(&["modes", &pendulum, "--at-time", value], &dir);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "--at-time {value}: {err}");
        assert!(
            err.contains("'--at-time <AT_TIME>'") && err.contains("[0, 1e150] s"),
            "{err}"
        );
    }
}

/// Issue 17 item 13: `--rtol` and `--max-step` override the model's solver settings; the
/// summary states the values used, and the run changes with them (a tolerance 1000 times
/// tighter than the file's 1e-8 needs more steps; a 1 ms step cap at least 100 steps for
/// 0.1 s).
#[test]
fn rtol_and_max_step_override_the_model() {
    let dir = scratch("overrides");
    let pendulum = model("examples/models/pendulum.ron");
    let summary = |name: &str, extra: &[&str]| {
        let mut args = vec![
            "run",
            pendulum.as_str(),
            "--t-end",
            "0.1",
            "--out",
            "p.csv",
            "--summary",
            name,
        ];
        args.extend_from_slice(extra);
        let o = mbd(&args, &dir);
        assert_eq!(o.status.code(), Some(0), "{:?}", text(&o));
        json(&dir.join(name))
    };
    let own = summary("own.json", &[]);
    assert_eq!(own["rtol"], 1e-8);
    assert!(own["max_step_s"].is_null());
    let tight = summary("tight.json", &["--rtol", "1e-11"]);
    assert_eq!(tight["rtol"], 1e-11);
    let (steps_own, steps_tight) = (
        own["statistics"]["steps"].as_u64().unwrap(),
        tight["statistics"]["steps"].as_u64().unwrap(),
    );
    println!("pendulum to 0.1 s: {steps_own} steps at rtol 1e-8, {steps_tight} at 1e-11");
    assert!(steps_tight > steps_own, "{steps_tight} vs {steps_own}");
    let capped = summary("capped.json", &["--max-step", "1e-3"]);
    assert_eq!(capped["max_step_s"], 1e-3);
    assert_eq!(capped["rtol"], 1e-8);
    let steps = capped["statistics"]["steps"].as_u64().unwrap();
    assert!(steps >= 100, "{steps} steps of at most 1 ms for 0.1 s");
}

/// Issue 20 item 2: `--set PATH=VALUE` changes a number of the model before it is checked
/// and compiled. The pendulum's bar with its mass doubled (inertia kept) has the small-
/// oscillation frequency sqrt(m g (l/2) / (I_zz + m l²/4)) / 2π = 0.92278 Hz (0.86302 Hz as
/// written), to 1e-9 relative (the eigenproblem's round-off is ~1e-15); a path that names
/// nothing is exit 2 located in the file with the names it could mean; a clash of `--rtol`
/// with `--set solver.rtol` and a malformed `--set` are exit 2.
#[test]
fn set_overrides_a_number_of_the_model() {
    let dir = scratch("set");
    let pendulum = model("examples/models/pendulum.ron");
    let frequency = |extra: &[&str], name: &str| {
        let mut args = vec!["modes", pendulum.as_str(), "--json", name];
        args.extend_from_slice(extra);
        let o = mbd(&args, &dir);
        assert_eq!(o.status.code(), Some(0), "{:?}", text(&o));
        json(&dir.join(name))["modes"][0]["frequency_hz"]
            .as_f64()
            .unwrap()
    };
    let f =
        |m: f64| (m * 9.81 * 0.25 / (0.02509 + m * 0.0625)).sqrt() / (2.0 * std::f64::consts::PI);
    let own = frequency(&[], "own.json");
    let heavy = frequency(&["--set", "bodies[rod].mass=2.4"], "heavy.json");
    assert!((own / f(1.2) - 1.0).abs() < 1e-9, "{own}");
    assert!((heavy / f(2.4) - 1.0).abs() < 1e-9, "{heavy}");

    let o = mbd(
        &["check", pendulum.as_str(), "--set", "bodies[bar].mass=2"],
        &dir,
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("pendulum.ron:8:13"), "{err}");
    assert!(err.contains("no element named \"bar\""), "{err}");
    assert!(err.contains("its names: \"rod\""), "{err}");

    let o = mbd(
        &[
            "run",
            pendulum.as_str(),
            "--rtol",
            "1e-9",
            "--set",
            "solver.rtol=1e-10",
            "--out",
            "x.csv",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("name the same value"), "{:?}", text(&o));
    let o = mbd(
        &[
            "check",
            pendulum.as_str(),
            "--set",
            "bodies[rod].mass=heavy",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("is not a number"), "{:?}", text(&o));
}

/// Issue 17 item 11: an output that is the model file, or two outputs that are one file, are
/// refused with exit 2 before anything is written, also through other spellings of the
/// path, a symbolic link and a hard link.
#[test]
fn outputs_that_are_the_model_or_each_other_are_refused() {
    let dir = scratch("same-file");
    let src = std::fs::read_to_string(model("examples/models/pendulum.ron")).unwrap();
    std::fs::write(dir.join("model.ron"), &src).unwrap();
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(dir.join("model.ron"), dir.join("link.ron")).unwrap();
        std::fs::hard_link(dir.join("model.ron"), dir.join("hard.ron")).unwrap();
    }
    let mut model_spellings = vec!["model.ron", "./model.ron", "sub/../model.ron"];
    let absolute = dir.join("model.ron").display().to_string();
    model_spellings.push(&absolute);
    if cfg!(unix) {
        model_spellings.extend(["link.ron", "hard.ron"]);
    }
    for out in &model_spellings {
        for args in [
            vec!["run", "model.ron", "--out", out],
            vec!["run", "model.ron", "--out", "r.csv", "--summary", out],
            vec!["modes", "model.ron", "--json", out],
        ] {
            let o = mbd(&args, &dir);
            let (_, err) = text(&o);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert!(
                err.contains(&format!("{out} is the model file model.ron")),
                "{args:?}: {err}"
            );
            assert!(err.contains("would overwrite the model file"), "{err}");
        }
    }
    for (csv, summary) in [
        ("r.csv", "r.csv"),
        ("r.csv", "./sub/../r.csv"),
        ("new/r.csv", "new/./r.csv"),
        ("new/r.csv", "sub/../new/r.csv"),
    ] {
        let args = ["run", "model.ron", "--out", csv, "--summary", summary];
        let o = mbd(&args, &dir);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(&format!("the summary file {summary} is the CSV file {csv}")),
            "{err}"
        );
        assert!(err.contains("overwrite each other"), "{err}");
    }
    assert_eq!(std::fs::read_to_string(dir.join("model.ron")).unwrap(), src);
    assert!(!dir.join("r.csv").exists() && !dir.join("new").exists());
    // Distinct files still run.
    let o = mbd(
        &[
            "run",
            "model.ron",
            "--t-end",
            "0.02",
            "--out",
            "r.csv",
            "--summary",
            "r.json",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{:?}", text(&o));
}

/// A pendulum model with `pad` bytes of comment after it.
fn padded_pendulum(path: &Path, pad: usize) {
    use std::io::Write;
    let src = std::fs::read_to_string(model("examples/models/pendulum.ron")).unwrap();
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    f.write_all(src.as_bytes()).unwrap();
    let line = format!("// {}\n", "x".repeat(96));
    for _ in 0..pad / line.len() {
        f.write_all(line.as_bytes()).unwrap();
    }
}

/// Issue 17 item 12: a model beyond 256 MiB is refused from its length before it is read, a
/// stream (`/dev/zero`) after 256 MiB + 1 byte; a 50 MB model still loads.
#[test]
fn model_size_is_bounded() {
    let dir = scratch("size");
    let big = dir.join("big.ron");
    let f = std::fs::File::create(&big).unwrap();
    // A sparse file: its length says 257 MiB, no block of it is written.
    f.set_len(257 * 1024 * 1024).unwrap();
    drop(f);
    let o = mbd(&["check", "big.ron"], &dir);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("the model file is 269484032 bytes (257.0 MiB), more than the 268435456 bytes (256 MiB) a model may have"),
        "{err}"
    );
    #[cfg(target_os = "linux")]
    {
        let o = mbd(&["run", "/dev/zero", "--out", "z.csv"], &dir);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains(
                "the model file delivers more than the 268435456 bytes (256 MiB) a model may have"
            ),
            "{err}"
        );
    }
    let fifty = dir.join("fifty.ron");
    padded_pendulum(&fifty, 50_000_000);
    assert!(std::fs::metadata(&fifty).unwrap().len() > 49_900_000);
    let o = mbd(&["check", "fifty.ron"], &dir);
    assert_eq!(o.status.code(), Some(0), "{:?}", text(&o));
    assert!(text(&o).0.contains("initial conditions: consistent"));
}

/// Issue 17 item 12: a model that is not UTF-8 is refused with the line and column of its
/// first invalid byte.
#[test]
fn a_non_utf8_model_gets_a_located_error() {
    let dir = scratch("encoding");
    let src = std::fs::read_to_string(model("examples/models/pendulum.ron")).unwrap();
    // "30°" in line 2, column 42: the Latin-1 degree sign 0xB0 instead of UTF-8's 0xC2 0xB0.
    let bytes = src.replacen("30°", "30\u{1}", 1).into_bytes();
    let k = bytes.iter().position(|&b| b == 1).unwrap();
    let mut bytes = bytes;
    bytes[k] = 0xB0;
    std::fs::write(dir.join("latin1.ron"), &bytes).unwrap();
    for cmd in ["check", "run", "modes"] {
        let o = mbd(&[cmd, "latin1.ron"], &dir);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains("latin1.ron:2:42") && err.contains("not UTF-8"),
            "{cmd}: {err}"
        );
        assert!(err.contains("(0xB0)"), "{err}");
    }
}

/// Issue 17 item 12: `mbd check` refuses absurd finite values too, naming the field.
#[test]
fn check_refuses_values_the_solver_cannot_represent() {
    let dir = scratch("absurd");
    let src = std::fs::read_to_string(model("examples/models/pendulum.ron")).unwrap();
    for (from, to, want) in [
        (
            "gravity: (0.0, -9.81, 0.0)",
            "gravity: (0.0, -1e308, 0.0)",
            "gravity: every component must be at most 1e150 in magnitude",
        ),
        (
            "rtol: 1e-8",
            "rtol: 1e-300",
            "solver: rtol must be at least 1e-13",
        ),
        (
            "output_step: 0.01",
            "output_step: 1e-300",
            "solver: output_step must be at least 1e-9 s",
        ),
    ] {
        std::fs::write(dir.join("m.ron"), src.replace(from, to)).unwrap();
        let o = mbd(&["check", "m.ron"], &dir);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(err.contains(want), "{to}: {err}");
        assert!(err.contains("m.ron:"), "{err}");
    }
}

/// Issue 17 items 9/12: the output rows are bounded (`mbd_model::run::MAX_OUTPUT_ROWS`, 1e8):
/// a model whose `end_time / output_step` asks for more is refused by `check` and `run`,
/// located at `output_step`, and so is a `--t-end` that does, naming both and the limit; a
/// run of exactly the limit's order (1e7 rows, the signal test's) is not.
#[test]
fn more_than_1e8_output_rows_are_refused_naming_the_fields() {
    let dir = scratch("rows");
    let src = std::fs::read_to_string(model("examples/models/pendulum.ron")).unwrap();
    let start = src.find("end_time:").unwrap();
    let end = start + src[start..].find(',').unwrap();
    std::fs::write(
        dir.join("m.ron"),
        format!("{}end_time: 2e6{}", &src[..start], &src[end..]),
    )
    .unwrap();
    for cmd in ["check", "run"] {
        let o = mbd(&[cmd, "m.ron"], &dir);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {err}");
        for want in [
            "m.ron:",
            "solver.end_time = 2e6 s",
            "solver.output_step = 1e-2 s",
            "2.000e8 output rows",
            "output_step to at least 2.01e-2 s",
            "limit of 1e8",
        ] {
            assert!(err.contains(want), "{cmd}: {want}: {err}");
        }
    }
    let o = mbd(
        &[
            "run",
            &model("examples/models/pendulum.ron"),
            "--t-end",
            "1e7",
            "--out",
            "x.csv",
        ],
        &dir,
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--t-end = 1e7 s with solver.output_step = 1e-2 s"),
        "{err}"
    );
    assert!(!dir.join("x.csv").exists(), "no CSV for a refused run");
}

/// Start `mbd run` on `model_path` (by default the pendulum) for 1e5 s (10 million rows: it
/// would run for hours), wait until it has written `rows` rows, send `signal` with `kill`,
/// and return the exit status, the CSV and the summary.
#[cfg(unix)]
fn interrupted_run(
    dir: &Path,
    signal: &str,
    model_path: &str,
    rows: usize,
) -> (Option<i32>, String, serde_json::Value) {
    use std::time::{Duration, Instant};
    let mut child = Command::new(env!("CARGO_BIN_EXE_mbd"))
        .args([
            "run",
            model_path,
            "--t-end",
            "1e5",
            "--out",
            "long.csv",
            "--summary",
            "long.json",
        ])
        .current_dir(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("starting mbd");
    let csv = dir.join("long.csv");
    let start = Instant::now();
    // Rows are flushed one by one: wait for the header and the rows.
    let lines =
        |p: &Path| std::fs::read(p).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count());
    while lines(&csv) < rows + 1 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "not {rows} rows after 120 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("mbd did not stop within 60 s of {signal}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let csv = std::fs::read_to_string(csv).unwrap();
    (status.code(), csv, json(&dir.join("long.json")))
}

/// Issue 17 item 10: SIGINT and SIGTERM stop `mbd run` cleanly: exit 130 / 143, every CSV row
/// complete (as many fields as the header, ending in a newline), and the summary written
/// with `"interrupted": true` and the time of the last row.
#[cfg(unix)]
#[test]
fn sigint_and_sigterm_stop_a_run_cleanly() {
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let dir = scratch(&format!("signal{signal}"));
        let pendulum = model("examples/models/pendulum.ron");
        let (status, csv, summary) = interrupted_run(&dir, signal, &pendulum, 20);
        assert_eq!(status, Some(code), "{signal}");
        assert!(csv.ends_with('\n'), "{signal}: the last row is cut");
        let mut lines = csv.lines();
        let columns = lines.next().unwrap().split(',').count();
        let rows: Vec<&str> = lines.collect();
        assert!(rows.len() >= 20, "{signal}: {} rows", rows.len());
        for r in &rows {
            assert_eq!(r.split(',').count(), columns, "{signal}: row {r:?}");
        }
        let last_t: f64 = rows
            .last()
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(summary["interrupted"], true, "{signal}");
        assert_eq!(summary["status"], "interrupted");
        assert_eq!(summary["rows"].as_u64(), Some(rows.len() as u64));
        // serde_json reads floats to within an ulp or so (without its float_roundtrip
        // feature), hence 4 ulps rather than equality.
        let t_end = summary["t_end_s"].as_f64().unwrap();
        assert!(
            (t_end - last_t).abs() <= 4.0 * f64::EPSILON * last_t,
            "{signal}: summary t = {t_end}, last row t = {last_t}"
        );
        assert_eq!(summary["t_end_requested_s"].as_f64(), Some(1e5));
        assert!(last_t > 0.0 && last_t < 1e5, "{last_t}");
        println!(
            "{signal}: exit {code}, stopped at t = {last_t} s after {} rows",
            rows.len()
        );
    }
}

/// Issue 17 item 10: a signal is noticed inside a long output interval too. The squeezer
/// mechanism with one output row every 1e4 s: its first interval would take the 100 000
/// internal steps of an interval's budget (measured: 4.8 s in the debug build, then the run
/// fails); SIGINT sent once the row at t = 0 is written stops the run at once with exit
/// 130, the one complete row and an interrupted summary (before this, the signal was
/// noticed only at the next output row, so the run failed with exit 1).
#[cfg(unix)]
#[test]
fn a_signal_inside_a_long_output_interval_stops_the_run() {
    let dir = scratch("signal-long-interval");
    let src = std::fs::read_to_string(model("examples/models/andrews_squeezer.ron")).unwrap();
    let sparse = src.replace("output_step: 1e-4", "output_step: 1e4");
    assert_ne!(sparse, src);
    std::fs::write(dir.join("sparse.ron"), sparse).unwrap();
    let (status, csv, summary) = interrupted_run(&dir, "-INT", "sparse.ron", 1);
    assert_eq!(status, Some(130), "{}", summary["error"]);
    assert_eq!(csv.lines().count(), 2, "{csv}");
    assert_eq!(summary["status"], "interrupted", "{}", summary["error"]);
    assert_eq!(summary["rows"].as_u64(), Some(1));
    assert_eq!(summary["t_end_s"].as_f64(), Some(0.0));
}

/// `mbd modes --at-time` about a moving state warns that its modes are frozen-time, not
/// those of a relative equilibrium: on the spun hoop (a bead on a hoop spun at Ω = 10 rad/s,
/// riding at its steady angle) the frozen-time mode is the spin rate Ω/2π = 1.591549 Hz, as
/// the warning says, where the small oscillation about the steady rotation is
/// `Ω sin θ0 / 2π` = 1.38694 Hz (`tests/tests/relative_equilibrium.rs`). A static equilibrium, and a
/// running state at rest, get no warning.
#[test]
fn modes_about_a_moving_state_warn_that_they_are_frozen_time() {
    let dir = scratch("modes-moving");
    let hoop = test_model("models/spun_hoop.ron");
    let o = mbd(
        &["modes", &hoop, "--at-time", "0.5", "--json", "m.json"],
        &dir,
    );
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    assert!(err.contains("warning: "), "{err}");
    assert!(err.contains("is moving (fastest body \"bead\""), "{err}");
    assert!(err.contains("these are frozen-time modes"), "{err}");
    assert!(
        err.contains("not the small oscillations about a steady rotation"),
        "{err}"
    );
    assert!(
        err.contains("with marker I on ground: \"spindle\", \"spin\""),
        "{err}"
    );
    let j = json(&dir.join("m.json"));
    assert_eq!(j["operating_point"]["moving"], true);
    assert_eq!(j["warnings"].as_array().unwrap().len(), 1);
    let f = j["modes"][0]["frequency_hz"].as_f64().unwrap();
    let spin = 10.0 / (2.0 * std::f64::consts::PI);
    assert!(
        (f / spin - 1.0).abs() < 1e-6,
        "frozen-time {f} Hz vs the spin rate {spin} Hz"
    );
    // Named, the spin's co-rotating frame gives the relative equilibrium's mode, without a
    // warning. Bound 1e-6: the file's bead position has 8 digits (measured 4e-7).
    let o = mbd(
        &[
            "modes",
            &hoop,
            "--at-time",
            "0.5",
            "--spin",
            "spin",
            "--json",
            "r.json",
        ],
        &dir,
    );
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
    assert!(!err.contains("warning"), "{err}");
    assert!(
        out.contains(
            "about the relative equilibrium at t = 0.5 s, in the frame turning with \"spin\" at 10"
        ),
        "{out}"
    );
    let j = json(&dir.join("r.json"));
    assert_eq!(j["operating_point"]["kind"], "relative equilibrium");
    assert_eq!(j["operating_point"]["spin"]["name"], "spin");
    let theta0 = (9.81f64 / (0.2 * 100.0)).acos();
    let exact = 10.0 * theta0.sin() / (2.0 * std::f64::consts::PI);
    let f = j["modes"][0]["frequency_hz"].as_f64().unwrap();
    assert!((f / exact - 1.0).abs() < 1e-6, "{f} Hz vs {exact} Hz");
    // A joint without marker I on ground, an unknown name, --spin without --at-time: exit 2.
    for (args, says) in [
        (
            vec!["modes", &hoop, "--at-time", "0.5", "--spin", "arm"],
            "needs markers I on ground",
        ),
        (
            vec!["modes", &hoop, "--at-time", "0.5", "--spin", "spn"],
            "no joint or motion \"spn\"",
        ),
        (vec!["modes", &hoop, "--spin", "spin"], "--at-time"),
    ] {
        let o = mbd(&args, &dir);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {out}\n{err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    for args in [
        vec!["modes", "SPRING", "--json", "s.json"],
        vec!["modes", "SPRING", "--at-time", "0", "--json", "s.json"],
    ] {
        let spring = model("examples/models/spring_mass.ron");
        let args: Vec<&str> = args
            .iter()
            .map(|a| if *a == "SPRING" { spring.as_str() } else { a })
            .collect();
        let o = mbd(&args, &dir);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(0), "{out}\n{err}");
        assert!(!err.contains("warning"), "{args:?}: {err}");
        let j = json(&dir.join("s.json"));
        assert_eq!(j["operating_point"]["moving"], false, "{args:?}");
        assert_eq!(j["warnings"].as_array().unwrap().len(), 0, "{args:?}");
    }
}
