//! Parse-time checks of the example programs' numeric flags (clap `value_parser` functions):
//! a value outside its range is refused before any work, clap exits with status 2 and its
//! message names the flag and the range, e.g.
//! `error: invalid value '-5' for '--rpm <RPM>': out of range: -5 is not in [300, 8000] rpm`.
//! The ranges shared with `mbd` (tolerances, time steps) are [`mbd_model::cli::flags`]'s.

use engine_models::runs::whoop::WhoopCase;
pub use mbd_model::cli::flags::{Allowed, number, rtol};
use mbd_model::cli::flags::{TIME_STEP, time_step};

/// Engine speeds, rpm: 300 (below a diesel's cranking-to-idle range, about 150-700 rpm, the
/// seed engine's governor and combustion model are not meant for it) to 8000 (above the
/// rated speed of any production diesel, the seed's is 4000-4500 rpm).
pub const RPM: Allowed = Allowed::closed(300.0, 8000.0, "rpm");

/// Simulated time of a run, s: positive, at most 1000 s (the seed shows 0.5 s; the
/// flywheel-whirl run takes about 2 s of wall time per simulated second).
pub const T_END: Allowed = Allowed {
    min_included: false,
    ..Allowed::closed(0.0, 1000.0, "s")
};

/// Pressure scale of one cylinder: 0 (a misfire) to 2 (twice the others' pressure; the
/// spread between the cylinders of a healthy diesel is a few per cent).
pub const CYLINDER_SCALE: Allowed = Allowed::closed(0.0, 2.0, "");

/// The least rate estimate of Newton's first correction (`mbd_core::ida::NEWTON_RATE_FLOOR`):
/// 0 (IDA's own test) to 9, the `s = ρ/(1 − ρ)` of the rate ρ = 0.9 that IDA takes for
/// divergence.
pub const NEWTON_RATE_FLOOR: Allowed = Allowed::closed(0.0, 9.0, "");

/// The most points of a speed sweep (a sweep point takes about a second of wall time).
pub const MAX_SWEEP_POINTS: usize = 1000;

/// Whole engine cycles held, 1 to 1000.
pub const CYCLES: std::ops::RangeInclusive<i64> = 1..=1000;

/// The settling damper's rate of `engine-mounts`, 1/s: 0 (none) to 1000 (ζ = α/2ω above 1
/// for every mount mode below 80 Hz: more only slows the settling).
pub const SETTLING_DAMPING: Allowed = Allowed::closed(0.0, 1000.0, "1/s");

/// A settling damper's rate ([`SETTLING_DAMPING`]).
pub fn settling_damping(s: &str) -> Result<f64, String> {
    SETTLING_DAMPING.parse(s)
}

/// The settling dynamometer's gain of `engine-mounts`, a multiple of the dynamometer's: 0
/// (none) to 1000 (a crank-speed time constant of 0.3 ms on the bundled engine, far below
/// its cycle: more cannot settle it sooner).
pub const SETTLING_SPEED_GAIN: Allowed = Allowed::closed(0.0, 1000.0, "");

/// A settling dynamometer's gain ([`SETTLING_SPEED_GAIN`]).
pub fn settling_speed_gain(s: &str) -> Result<f64, String> {
    SETTLING_SPEED_GAIN.parse(s)
}

/// An engine speed ([`RPM`]).
pub fn rpm(s: &str) -> Result<f64, String> {
    RPM.parse(s)
}

/// A simulated time ([`T_END`]).
pub fn t_end(s: &str) -> Result<f64, String> {
    T_END.parse(s)
}

/// A cylinder pressure scale ([`CYLINDER_SCALE`]).
pub fn cylinder_scale(s: &str) -> Result<f64, String> {
    CYLINDER_SCALE.parse(s)
}

/// A Newton rate floor ([`NEWTON_RATE_FLOOR`]).
pub fn newton_rate_floor(s: &str) -> Result<f64, String> {
    NEWTON_RATE_FLOOR.parse(s)
}

/// An output step, s (at least 1e-9 s; [`check_output_step`] bounds it by the run).
pub fn output_step(s: &str) -> Result<f64, String> {
    time_step(s)
}

/// A count in `range` (cycles, iterations, BDF orders), with the range in the message.
pub fn count(range: std::ops::RangeInclusive<i64>) -> clap::builder::RangedI64ValueParser<usize> {
    clap::builder::RangedI64ValueParser::<usize>::new().range(range)
}

/// The speeds of a sweep `FROM:TO:STEP` (rpm): FROM and TO in [`RPM`], FROM ≤ TO, STEP
/// positive and finite, at most [`MAX_SWEEP_POINTS`] points.
pub fn sweep_points(s: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let [from, to, step] = parts[..] else {
        return Err("expected FROM:TO:STEP in rpm, e.g. 1500:4500:500".to_string());
    };
    let from = RPM.parse(from).map_err(|e| format!("FROM: {e}"))?;
    let to = RPM.parse(to).map_err(|e| format!("TO: {e}"))?;
    let step = Allowed::above(0.0, "rpm")
        .parse(step)
        .map_err(|e| format!("STEP: {e}"))?;
    if to < from {
        return Err(format!("TO {} is below FROM {}", number(to), number(from)));
    }
    // The count is at most (8000 − 300) / step + 1, finite for a positive finite step.
    let n = ((to - from) / step + 1e-9).floor() + 1.0;
    if n > MAX_SWEEP_POINTS as f64 {
        return Err(format!(
            "out of range: {n} points, at most {MAX_SWEEP_POINTS} (take a larger STEP)"
        ));
    }
    Ok((0..n as usize).map(|k| from + k as f64 * step).collect())
}

/// A sweep `FROM:TO:STEP`, checked by [`sweep_points`] and kept as written.
pub fn sweep(s: &str) -> Result<String, String> {
    sweep_points(s).map(|_| s.to_string())
}

/// The shortest clutch-whoop run, s: of the speed `rpm`, or of the fastest speed of `sweep`
/// (a run lasts a fixed time plus `cycles` engine cycles, see [`WhoopCase::schedule`]).
pub fn whoop_run_length(rpm: f64, cycles: usize, sweep: Option<&str>) -> f64 {
    let fastest = sweep
        .and_then(|s| sweep_points(s).ok())
        .and_then(|p| p.last().copied())
        .unwrap_or(rpm);
    WhoopCase {
        rpm: fastest,
        fix: false,
        cycles,
    }
    .schedule()
    .end
}

/// The check of `--output-step` against the run length (s) that only the parsed arguments
/// give: a step longer than the run is refused like a bad value, exiting with status 2
/// before any work.
pub fn check_output_step<C: clap::CommandFactory>(output_step: f64, run_length: f64) {
    if let Err(message) = output_step_within(output_step, run_length) {
        C::command()
            .error(clap::error::ErrorKind::ValueValidation, message)
            .exit();
    }
}

/// Why `output_step` (s) does not fit a run of `run_length` s, if it does not.
pub fn output_step_within(output_step: f64, run_length: f64) -> Result<(), String> {
    let allowed = Allowed::closed(TIME_STEP.min, run_length, "s");
    if allowed.contains(output_step) {
        Ok(())
    } else {
        Err(format!(
            "invalid value '{}' for '--output-step <OUTPUT_STEP>': out of range: longer than \
             the run ({} s); expected a number in {allowed}",
            number(output_step),
            number(run_length)
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweeps_are_bounded_and_finite() {
        assert_eq!(
            sweep_points("1500:2500:500").unwrap(),
            vec![1500.0, 2000.0, 2500.0]
        );
        assert_eq!(sweep_points("300:8000:7.71").unwrap().len(), 999);
        for (bad, why) in [
            ("1500:inf:500", "TO: inf is not a finite number"),
            (
                "1:1e12:1",
                "FROM: out of range: 1 is not in [300, 8000] rpm",
            ),
            ("300:8000:1", "out of range: 7701 points, at most 1000"),
            ("2000:1500:100", "TO 1500 is below FROM 2000"),
            (
                "1500:2000:0",
                "STEP: out of range: 0 is not in (0, 1e150] rpm",
            ),
            ("1500:2000", "expected FROM:TO:STEP"),
        ] {
            let e = sweep_points(bad).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }

    #[test]
    fn the_output_step_is_bounded_by_the_run() {
        // At 8000 rpm and one cycle the run is 0.04 + 0.4 + 0.015 + 0.002 + 0.1 s.
        let end = whoop_run_length(3000.0, 1, Some("1500:8000:500"));
        assert!((end - 0.557).abs() < 1e-12, "{end}");
        assert!(output_step_within(0.5, end).is_ok());
        let e = output_step_within(0.6, end).unwrap_err();
        assert!(e.contains("longer than the run (0.557 s)"), "{e}");
        assert!(output_step_within(1e-10, end).is_err());
    }
}
