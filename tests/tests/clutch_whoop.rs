//! Clutch whoop (seed 002 §3.6, Figs 13-15): the seed engine with the clutch, the pedal held
//! down at a governed speed. The whoop frequency found in the time-domain response (the
//! resonance fitted to the half-order frequency response of the lever, `engine_models::runs::whoop`)
//! equals the lever's natural frequency from the linear analysis within 2 % (the issue's
//! bound), at three engine speeds; the seed's palliative moves it out of the 250-270 Hz band
//! and lowers the lever's response there.

use engine_models::engine::EngineSpec;
use engine_models::runs::whoop::{
    WHOOP_BAND, WhoopCase, WhoopEstimate, clutch_modes, orders_near, run_whoop, whoop_frequency,
};

fn whoop(rpm: f64, fix: bool) -> (f64, WhoopEstimate) {
    let spec = EngineSpec::seed();
    let case = WhoopCase {
        rpm,
        fix,
        cycles: 4,
    };
    let clutch = engine_models::clutch::ClutchSpec::seed_default();
    let (lever, _) = clutch_modes(&case.clutch(&clutch), &spec).unwrap();
    let options = mbd_core::SimulationOptions {
        rtol: engine_models::runs::whoop::WHOOP_RTOL,
        ..Default::default()
    };
    let run = run_whoop(&spec, &clutch, case, 5e-5, &options, None, |_| {}).unwrap();
    assert!(run.failure.is_none(), "{:?}", run.failure);
    (lever, whoop_frequency(&run, WHOOP_BAND).unwrap())
}

/// At 1505 rpm (1516 rpm governed) the ring is weak and the tolerance must resolve it (see
/// `WHOOP_RTOL`; measured: 530 Hz at rtol 1e-7, 259.1 Hz at 5e-8).
#[test]
fn the_whoop_is_the_lever_mode_at_three_speeds() {
    for rpm in [1505.0, 2000.0, 3660.0] {
        let (lever, est) = whoop(rpm, false);
        let err = est.frequency_hz / lever - 1.0;
        println!(
            "{:.0} rpm: whoop {:.2} Hz, lever mode {lever:.2} Hz ({:+.2} %), from {} lines",
            est.mean_rpm,
            est.frequency_hz,
            100.0 * err,
            est.fit_lines.len()
        );
        assert!((250.0..=270.0).contains(&lever), "lever mode {lever} Hz");
        assert!(
            err.abs() < 0.02,
            "{rpm} rpm: whoop {} Hz vs {lever} Hz",
            est.frequency_hz
        );
    }
}

#[test]
fn the_fix_moves_the_whoop_out_of_the_band_and_lowers_the_response_there() {
    let (_, base) = whoop(3660.0, false);
    let (lever, fixed) = whoop(3660.0, true);
    println!(
        "fix: lever mode {lever:.1} Hz, whoop {:.1} Hz; |H| near 260 Hz {:.4} -> {:.4}",
        fixed.frequency_hz,
        base.response_near(260.0).unwrap(),
        fixed.response_near(260.0).unwrap()
    );
    assert!(
        (450.0..=520.0).contains(&lever),
        "fixed lever mode {lever} Hz"
    );
    assert!(
        !(250.0..=270.0).contains(&fixed.frequency_hz),
        "the fixed whoop {} Hz is still in the band",
        fixed.frequency_hz
    );
    // The lever now follows the fork nearly quasi-statically at 250-270 Hz: measured 7x less
    // response per unit face motion; required at least 3x.
    let ratio = base.response_near(260.0).unwrap() / fixed.response_near(260.0).unwrap();
    assert!(
        ratio > 3.0,
        "the fix lowers the response near 260 Hz only {ratio:.2}x"
    );
}

#[test]
fn orders_near_a_frequency_are_the_half_orders_within_ten_percent() {
    // 3660 rpm = 61 Hz per order: 4 (244 Hz) and 4.5 (274.5 Hz) lie within 10 % of 260 Hz,
    // 3.5 (213.5 Hz) and 5 (305 Hz) do not.
    assert_eq!(orders_near(3660.0, 260.0, 0.1), vec![4.0, 4.5]);
}
