//! The engine-mounts command refuses bad flags at parse time (exit 2, the flag and its range
//! in the message, nothing written); a good value would start a run, so only refusals run.

use std::process::Command;

#[test]
fn engine_mounts_flags_are_checked_at_parse_time() {
    let dir = std::env::temp_dir().join(format!("engine-mounts-flags-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (args, want) in [
        (
            &["--rpm", "100"][..],
            &["'--rpm <RPM>'", "[600, 2300] rpm"][..],
        ),
        (&["--rpm", "NaN"], &["'--rpm <RPM>'", "not a finite number"]),
        (&["--load", "-5"], &["'--load <LOAD>'", "[100, 3000] N m"]),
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
