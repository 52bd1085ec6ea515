//! `mbd run`'s long-run warning (`mbd_model::accuracy`): a pendulum of period 1.18 s (the
//! `examples/models/pendulum.ron` bar) run for many periods at a loose tolerance is flagged,
//! a short run or a tight tolerance is not.

use mbd_core::Simulation;
use mbd_model::accuracy::{fastest_motion, long_run_warning};
use mbd_model::{Registry, load_file};
use std::path::{Path, PathBuf};
use std::process::Command;

fn pendulum() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/models/pendulum.ron")
}

/// The fastest motion is the pendulum's one mode (at its 30° start, released from rest, the
/// frozen linearization gives about `sqrt(m g l cos 30° / I_o)`, 7 % below the
/// small-oscillation frequency `f0`: checked to lie within 15 % below and 5 % above `f0`),
/// and the warning follows `0.25 N² rtol^0.8 > 0.1` for `N` periods: at rtol 1e-4, 1000 s
/// (about 800 periods) is flagged, 10 s is not; at rtol 1e-8, 1000 s is not.
#[test]
fn long_runs_at_loose_tolerances_are_flagged() {
    let loaded = load_file(pendulum(), &Registry::new()).unwrap();
    let mut sim = Simulation::new(&loaded.model, &loaded.options).unwrap();
    let fastest = fastest_motion(&mut sim).unwrap();
    let (m, g, l, izz): (f64, f64, f64, f64) = (1.2, 9.81, 0.5, 0.02509);
    let i_o = izz + m * 0.25 * l * l;
    let f0 = (m * g * 0.5 * l / i_o).sqrt() / (2.0 * std::f64::consts::PI);
    println!("fastest motion {fastest:?}, small-oscillation frequency {f0} Hz");
    let ratio = fastest.frequency_hz / f0;
    assert!(ratio > 0.85 && ratio < 1.05, "{fastest:?}");
    let long = long_run_warning(&mut sim, 1e-4, 1000.0).expect("a warning");
    println!("{long}");
    assert!(long.starts_with("warning: ") && !long.contains('\n'));
    assert!(
        long.contains("mode 1") && long.contains("rtol 1.0e-4"),
        "{long}"
    );
    assert_eq!(long_run_warning(&mut sim, 1e-4, 10.0), None);
    assert_eq!(long_run_warning(&mut sim, 1e-8, 1000.0), None);
}

/// Through the binary: `mbd run --t-end 40` at the model's rtol 1e-8 prints no warning;
/// the same model with rtol 1e-3 does (one stderr line), and the run still succeeds.
#[test]
fn mbd_run_prints_the_warning_on_stderr() {
    let dir = std::env::temp_dir().join(format!("mbd-accuracy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(pendulum()).unwrap();
    let loose = dir.join("loose.ron");
    std::fs::write(&loose, text.replace("rtol: 1e-8", "rtol: 1e-3")).unwrap();
    let run = |model: &Path| {
        let out = dir.join("out.csv");
        Command::new(env!("CARGO_BIN_EXE_mbd"))
            .args([
                "run",
                &model.display().to_string(),
                "--t-end",
                "40",
                "--out",
            ])
            .arg(&out)
            .env("NO_COLOR", "1")
            .output()
            .unwrap()
    };
    let tight = run(&pendulum());
    let stderr = String::from_utf8_lossy(&tight.stderr);
    assert_eq!(tight.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("warning:"), "{stderr}");
    let flagged = run(&loose);
    let stderr = String::from_utf8_lossy(&flagged.stderr);
    println!("{stderr}");
    assert_eq!(flagged.status.code(), Some(0), "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| l.contains("warning:")).collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(lines[0].contains("periods of mode 1"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
