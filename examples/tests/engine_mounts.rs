//! The engine-mounts command refuses bad flags at parse time (exit 2, the flag and its range
//! in the message, nothing written); a good value would start a run, so only refusals run.

use std::process::Command;

/// The user example engine: a 2.0 L inline four on four mounts, without a modal test.
const FOUR: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/user-models/inline_four_on_mounts.ron"
);

#[test]
fn engine_mounts_flags_are_checked_at_parse_time() {
    let dir = std::env::temp_dir().join(format!("engine-mounts-flags-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (args, want) in [
        (
            &["--rpm", "50"][..],
            &["'--rpm <RPM>'", "[100, 10000] rpm"][..],
        ),
        // Inside any engine's range, outside this one's (half its lowest operating point's
        // speed to 1.1 times its highest).
        (
            &["--rpm", "500"],
            &["--rpm 500 is outside the bundled description's range [600, 2310"],
        ),
        (&["--rpm", "NaN"], &["'--rpm <RPM>'", "not a finite number"]),
        (&["--load", "-5"], &["'--load <LOAD>'", "[1, 20000] N m"]),
        (
            &["--load", "5000"],
            &["--load 5000 is outside the bundled description's range [103.05, 3091.5] N m"],
        ),
        (
            &["--engine", FOUR, "--mounts", "identified"],
            &[
                "--mounts identified needs measured modes",
                "has no modal_test",
            ],
        ),
        (
            &["--engine", FOUR, "--fit-inertia"],
            &["--fit-inertia needs measured modes"],
        ),
        (
            &["--engine", FOUR, "--rpm", "5000"],
            &["inline_four_on_mounts.ron's range [875, 4400"],
        ),
        (
            &["--params", "best"],
            &["'--params <PARAMS>'", "optimized, original"],
        ),
        (
            &["--plot", "all"],
            &["'--plot <PLOT>'", "fcm, owcm, perfect, imperfect"],
        ),
        (
            &["--cycles", "0"],
            &["'--cycles <CYCLES>'", "0 is not in 1..=1000"],
        ),
        (
            &["--points-per-cycle", "4"],
            &["'--points-per-cycle <POINTS_PER_CYCLE>'"],
        ),
        (&["--rtol", "2"], &["'--rtol <RTOL>'"]),
        (&["--settle-rtol", "0"], &["'--settle-rtol <SETTLE_RTOL>'"]),
        (
            &["--threads", "65"],
            &["'--threads <THREADS>'", "65 is not in 0..=64"],
        ),
        (
            &["--rpm", "1500"],
            &["not an operating point", "give --load"],
        ),
        (
            &["--settling-speed-gain", "-1"],
            &["'--settling-speed-gain <SETTLING_SPEED_GAIN>'", "[0, 1000]"],
        ),
        (
            &["--settle-cycles", "3", "--shooting-cycles", "3"],
            &["--shooting-cycles (3) must be 0 or fewer than --settle-cycles (3)"],
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_engine-mounts"))
            .args(["--out", "never-written"])
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        for w in want {
            assert!(err.contains(w), "{args:?}: missing {w:?} in\n{err}");
        }
    }
    assert!(!dir.join("never-written").exists());
}

/// A user's own description runs through the whole command (`--engine`, `--set`): the four
/// on its four mounts at the chosen positions (it has no modal test: no eq 1 figures), a
/// grid row per mount, and the physics of a flat-crank four, whose excitations are of the
/// second order: the sum of the four vertical mount forces (what the block's vertical free
/// force passes on, `engine-models/tests/free_forces.rs`) and their left-minus-right part
/// (the reaction of its second-order torque about the crank axis, the firing and the
/// pistons' inertia) both have the second order as their largest. Short run (2 settling
/// cycles, 1 analysed, 72 points a cycle): the ranking of the orders, not their settled
/// values, is checked.
#[test]
fn engine_mounts_runs_a_user_engine() {
    let out = std::env::temp_dir().join(format!("engine-mounts-four-{}", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_engine-mounts"))
        .args(["--engine", FOUR, "--rpm", "1750", "--settle-cycles", "2"])
        .args([
            "--shooting-cycles",
            "1",
            "--cycles",
            "1",
            "--points-per-cycle",
            "72",
        ])
        .args(["--set", "dynamometer.speed_gain=0.6", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["mount_positions_run"], "chosen");
    assert!(summary["modal_frequency_rms_error"].is_null());
    assert!(summary["identified_mount_positions_m"].is_null());
    assert_eq!(summary["modes"].as_array().unwrap().len(), 6);
    let orders = summary["mount_force_orders"].as_object().unwrap();
    assert_eq!(orders.len(), 4, "{orders:?}");
    // The vertical force's complex amplitude of every order, per mount.
    let phasors = |mount: &str| -> Vec<(f64, f64, f64)> {
        orders[mount]["z"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| {
                let (a, p) = (
                    o["amplitude"].as_f64().unwrap(),
                    o["phase"].as_f64().unwrap(),
                );
                (o["order"].as_f64().unwrap(), a * p.cos(), a * p.sin())
            })
            .collect()
    };
    let (fl, fr, rl, rr) = (
        phasors("mount_fl"),
        phasors("mount_fr"),
        phasors("mount_rl"),
        phasors("mount_rr"),
    );
    // (sign of the left mounts, sign of the right ones): the sum, then left minus right.
    for (left, right) in [(1.0, 1.0), (1.0, -1.0)] {
        let largest = (0..fl.len())
            .map(|k| {
                let re = left * (fl[k].1 + rl[k].1) + right * (fr[k].1 + rr[k].1);
                let im = left * (fl[k].2 + rl[k].2) + right * (fr[k].2 + rr[k].2);
                (fl[k].0, re.hypot(im))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert_eq!(largest.0, 2.0, "signs {left} {right}: {largest:?}");
    }
    for png in [
        "mount_orders.png",
        "mount_orders_fcm_vs_owcm.png",
        "mount_orders_perfect_vs_imperfect.png",
        "mount_forces_time.png",
    ] {
        assert!(out.join(png).is_file(), "{png}");
    }
    std::fs::remove_dir_all(&out).ok();
}
