//! The N-four-bar mechanism of the IFToMM benchmark library (problem A02,
//! `examples::parallelogram`): 40 parallelogram loops that are all flat whenever the rockers
//! are horizontal, where the constraint Jacobian loses one rank per loop.

use examples::parallelogram::{n_four_bar, reference_angles, reference_tip};
use mbd_core::{Simulation, SimulationOptions};

/// Runs the 40-loop mechanism at `rtol` to `t_end`, sampling every 0.05 s (the benchmark's
/// 400 output steps over 20 s), and returns the largest distance of the tip `B_0` from the
/// rigid parallelogram's, m, and the time reached (or the error).
fn tip_error(rtol: f64, t_end: f64) -> (f64, f64, Option<String>) {
    let (model, ids) = n_four_bar(40).unwrap();
    let mut sim = match Simulation::new(
        &model,
        &SimulationOptions {
            rtol,
            ..Default::default()
        },
    ) {
        Ok(s) => s,
        Err(e) => return (f64::NAN, 0.0, Some(e.to_string())),
    };
    let n_out = (t_end / 0.05).round() as usize;
    let times: Vec<f64> = (1..=n_out).map(|k| k as f64 * 0.05).collect();
    let reference = reference_angles(40, &times, 100_000);
    let mut worst: f64 = 0.0;
    for (t, (phi, _)) in times.iter().zip(&reference) {
        if let Err(e) = sim.advance_to(*t) {
            return (worst, sim.t(), Some(e.to_string()));
        }
        let b = sim.body(ids.rocker0);
        // B_0: the rocker's tip, half a length along its body x axis from the centre.
        let tip = b.position + b.orientation * mbd_core::math::Vec3::new(0.5, 0.0, 0.0);
        let (x, y) = reference_tip(*phi);
        worst = worst.max(((tip.x - x).powi(2) + (tip.y - y).powi(2)).sqrt());
    }
    (worst, sim.t(), None)
}

/// The first time the rigid parallelogram is flat (φ = 0), s.
fn first_flat_time() -> f64 {
    let times: Vec<f64> = (1..=10_000).map(|k| k as f64 * 1e-4).collect();
    let phi = reference_angles(40, &times, 100_000);
    let k = phi
        .iter()
        .position(|(p, _)| *p <= 0.0)
        .expect("flat within 1 s");
    times[k]
}

/// The tolerance table (issue 17 item 4), measured:
///
/// | rtol | result | tip `B_0` error |
/// |---|---|---|
/// | 1e-6 | 20 s | 0.36 m |
/// | 1e-8 | 20 s | 2.0e-3 m |
/// | 1e-10 | stops at 0.7196 s, the flat position at 0.7216 s | 6.1e-8 m up to there |
/// | 1e-12 | stops at 0.7147 s | 3.8e-10 m up to there |
///
/// At 1e-6 and 1e-8 the mechanism passes all the flat positions of 20 s (φ turns through 0
/// and π about 2 times a second) on the parallelogram branch (measured: no rocker leaves
/// rocker 0's angle by more than 6.6e-5 rad at 1e-6, 5.8e-7 rad at 1e-8); the tip error is
/// the phase error of the whole mechanism, growing smoothly with time, not a jump at the flat
/// positions. (The figures, 2.4e-3 and 0.28 m, with its own model.) The bounds are
/// 1.5x and 2.5x the measured errors and a fall of at least 100x from 1e-6 to 1e-8 (measured
/// 180x); the target, 1e-3 m at 1e-8, is not reached (see the report of issue 17).
#[test]
fn n_four_bar_passes_the_flat_positions_at_1e_6_and_1e_8() {
    let (loose, reached, failure) = tip_error(1e-6, 20.0);
    println!("rtol 1e-6: tip error {loose:.2e} m, reached {reached} s");
    assert!(failure.is_none(), "{failure:?}");
    assert!(loose < 0.54, "tip error {loose} m");
    let (error, reached, failure) = tip_error(1e-8, 20.0);
    println!("rtol 1e-8: tip error {error:.2e} m, reached {reached} s");
    assert!(failure.is_none(), "{failure:?}");
    assert!(error < 5e-3, "tip error {error} m");
    assert!(
        error < loose / 100.0,
        "{error} m at 1e-8 against {loose} m at 1e-6"
    );
}

/// At rtol 1e-10 and 1e-12 the run stops just before the first flat position (measured
/// 0.7196 s and 0.7147 s; the rigid parallelogram is flat at 0.7216 s), and the message says
/// why: the in-line closures of the 40 loops (`c0` ... `c39`, equation 1) are within 1e-3
/// of depending on the other rows of `Φ_q`, and the time. Up to there the tip is right to
/// 6.1e-8 m (1e-10) and 3.8e-10 m (1e-12); the bounds are 2x that. Why it stops (measured):
/// near the flat position the loops' folding modes (coupler `k` and rocker `k + 1` turning
/// together about `B_k`) are determined by the velocity constraints only through a gain
/// that vanishes at the flat position, so the Newton corrections of the couplers' Euler
/// rates stall at round-off over that gain: at 1e-10, with steps cut from 2.8e-3 s to
/// 1e-8 s, the largest corrections stay ±7.5e-10 rad/s (7.5 tolerances) whatever the step,
/// changing sign from one iteration to the next and moving between couplers (a walk at the
/// round-off floor, not a converging iteration).
#[test]
fn a_failure_at_the_flat_position_names_the_dependent_rows() {
    let flat = first_flat_time();
    for (rtol, bound) in [(1e-10, 1.2e-7), (1e-12, 8e-10)] {
        let (error, reached, failure) = tip_error(rtol, 1.0);
        let failure = failure.expect("the run stops at the flat position");
        println!("rtol {rtol:e}: flat at {flat} s; stopped at {reached} s: {failure}");
        assert!(
            reached > flat - 0.02 && reached <= flat,
            "stopped at {reached} s, flat at {flat} s"
        );
        assert!(failure.contains("singular position"), "{failure}");
        assert!(failure.contains("\"c0\" (equation 1)"), "{failure}");
        assert!(failure.contains("and 30 more"), "{failure}");
        assert!(failure.contains(&format!("t = {reached} s")), "{failure}");
        assert!(
            error < bound,
            "tip error before the flat position {error} m"
        );
    }
}
