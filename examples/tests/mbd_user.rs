//! The user's own `mbd` (with the worked fixed-distance primitive registered) checks and runs
//! a model that uses it (the plain `mbd` refuses the unknown type: `mbd-model/tests/registry.rs`).

use std::process::Command;

fn model() -> String {
    format!(
        "{}/user-models/rod_pendulum.ron",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn user_mbd_checks_and_runs_the_user_primitive() {
    let check = Command::new(env!("CARGO_BIN_EXE_mbd-user"))
        .args(["check", &model()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&check.stdout);
    assert!(
        check.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&check.stderr)
    );
    assert!(out.contains("degrees of freedom: 5"), "{out}");
    let csv = std::env::temp_dir().join(format!("rod-{}.csv", std::process::id()));
    let run = Command::new(env!("CARGO_BIN_EXE_mbd-user"))
        .args(["run", &model(), "--out", csv.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    std::fs::remove_file(&csv).ok();
    // Header plus 2001 rows (0 to 2 s every 1 ms); the ball stays on its 0.8 m circle.
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 2002);
    let header: Vec<&str> = rows[0].split(',').collect();
    let (ix, iy) = (
        header.iter().position(|h| *h == "ball.x").unwrap(),
        header.iter().position(|h| *h == "ball.y").unwrap(),
    );
    for row in rows.iter().skip(1).step_by(97) {
        let v: Vec<f64> = row.split(',').map(|x| x.parse().unwrap()).collect();
        let r = v[ix].hypot(v[iy]);
        assert!((r - 0.8).abs() < 1e-8, "radius {r}");
    }
}
