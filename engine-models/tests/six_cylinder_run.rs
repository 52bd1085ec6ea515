//! The seed-000 inline six running on its mounts: the quiescent model's rigid-body modes, the
//! FCM's energy balance, and the OWCM against the FCM.

use engine_models::mounted::run::{RunOptions, run_fcm, run_owcm};
use engine_models::mounted::{MountedEngineSpec, Params, Variant};
use mbd_core::linear::modes;
use mbd_core::{Simulation, SimulationOptions};

mod support;
use support::{fcm_imperfect, largest_order_difference, orders};

/// The quiescent engine (crank locked to the block) has six rigid-body modes on its mounts,
/// all in the seed's band of a few Hz to a few tens of Hz (Table 3: 5.68-26.25 Hz measured;
/// the mount positions here are chosen, not yet identified, so only the band is checked:
/// 2-40 Hz), and no other freedom.
#[test]
fn the_quiescent_engine_has_six_mount_modes() {
    let spec = MountedEngineSpec::seed();
    for params in [Params::Original, Params::Optimized] {
        let (model, mounts) = spec.quiescent_model(params).unwrap();
        assert_eq!(mounts, ["mount_rl", "mount_rr", "mount_front"]);
        let mut sim = Simulation::new(&model, &SimulationOptions::default()).unwrap();
        let r = modes(&model, &sim.operating_point()).unwrap();
        let f: Vec<f64> = r.modes.iter().map(|m| m.frequency_hz).collect();
        println!("{params:?}: {} freedoms, modes {f:.3?} Hz", r.dof);
        assert_eq!(r.dof, 6);
        assert!(f.iter().all(|f| (2.0..40.0).contains(f)), "{f:?}");
    }
}

/// Two cycles at 1200 rpm after one to settle, the imperfect engine, optimized set: the
/// FCM's energy balance closes to integration-error level. Every force is in the balance
/// (gas on piston and block, dynamometer, mounts); the integrals are Simpson's over 1°
/// outputs (halving the output step changes the residual by 1 % of itself: not the
/// quadrature). The residual is IDA's error, about tenfold down per decade of rtol: measured
/// 1.3e-4, 1.3e-5, 1.7e-6, 2.1e-7 of the gas work at rtol 1e-7 ... 1e-10; the test asks for
/// < 1e-4 at 1e-8 and a tenfold drop at 1e-10. The crank
/// train on the fixed block (the OWCM's first half) balances likewise; the OWCM as a whole
/// adds the work of the applied reactions on the moving block that nothing pays for
/// (reported).
#[test]
fn fcm_energy_balance_closes() {
    let spec = MountedEngineSpec::seed();
    let point = spec.operating_points[0];
    let cal = spec.calibrate(&point, Variant::Imperfect).unwrap();
    let mut last = None;
    for rtol in [1e-8, 1e-10] {
        // One cycle settled by the damper alone (no shooting, no settling dynamometer: the
        // figures above were measured so).
        let opts = RunOptions {
            settle_cycles: 1,
            shooting_cycles: 0,
            settling_speed_gain: 0.0,
            cycles: 2,
            rtol,
            ..Default::default()
        };
        let fcm = run_fcm(
            &spec,
            Params::Optimized,
            Variant::Imperfect,
            &point,
            &cal,
            &opts,
        )
        .unwrap();
        println!("rtol {rtol:e}: FCM {:?}", fcm.energy);
        // The gas work over two cycles is the calibrated torque's, 2061 N m × 8π, within the
        // speed's departure from the set speed (a few per cent).
        let nominal = point.torque * 8.0 * std::f64::consts::PI;
        assert!((fcm.energy.work_gas / nominal - 1.0).abs() < 0.05);
        let r = fcm.energy.residual_relative.abs();
        assert!(r < 1e-4, "{r}");
        if let Some(coarse) = last {
            assert!(r < 0.1 * coarse, "{r} at rtol {rtol:e} vs {coarse}");
        }
        last = Some(r);
        let owcm = run_owcm(
            &spec,
            Params::Optimized,
            Variant::Imperfect,
            &point,
            &cal,
            &opts,
        )
        .unwrap();
        println!(
            "  OWCM {:?}; crank train on the fixed block {:?}; reaction work {:.4} J",
            owcm.run.energy, owcm.crank_train, owcm.reaction_work
        );
        assert!(owcm.crank_train.residual_relative.abs() < 2e-4);
    }
}

/// The seed's Part I finds the OWCM within ±5 % of the FCM for the well-balanced six, and the
/// perfect engine an order of magnitude below the imperfect one. At 1200 rpm, imperfect,
/// optimized set, after 10 settling cycles (the last 3 shooting; 2 analysed): at orders 1
/// and 3, the largest complex difference over the nine channels is below 5 % of the largest
/// FCM amplitude (measured here 1.4 % and 1.1 %); the perfect engine's order 1 is below a
/// tenth of the imperfect's (RMS over the channels; measured here 0.00046: the remainder of
/// the start-up transient and integration noise, so an upper bound), and below a fifth of
/// what it is without the settling aids (damper, settling dynamometer, shooting; measured
/// 0.056: the aids take the transient out).
#[test]
fn owcm_is_within_five_per_cent_of_fcm_and_the_perfect_engine_far_below() {
    let spec = MountedEngineSpec::seed();
    let point = spec.operating_points[0];
    let opts = RunOptions {
        settle_cycles: 10,
        cycles: 2,
        points_per_cycle: 360,
        ..Default::default()
    };
    let cal = spec.calibrate(&point, Variant::Imperfect).unwrap();
    let fcm = run_fcm(
        &spec,
        Params::Optimized,
        Variant::Imperfect,
        &point,
        &cal,
        &opts,
    )
    .unwrap();
    let owcm = run_owcm(
        &spec,
        Params::Optimized,
        Variant::Imperfect,
        &point,
        &cal,
        &opts,
    )
    .unwrap();
    let amp = |p: &(f64, f64)| p.0.hypot(p.1);
    for o in [1.0, 3.0] {
        let (a, b) = (orders(&fcm, 2, o), orders(&owcm.run, 2, o));
        let scale = a.iter().map(amp).fold(0.0, f64::max);
        let diff = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x.0 - y.0).hypot(x.1 - y.1))
            .fold(0.0, f64::max);
        println!(
            "order {o}: largest FCM amplitude {scale:.1} N, largest FCM-OWCM difference {diff:.2} N"
        );
        assert!(diff < 0.05 * scale, "order {o}: {diff} vs {scale}");
    }
    let cal = spec.calibrate(&point, Variant::Perfect).unwrap();
    let perfect = run_fcm(
        &spec,
        Params::Optimized,
        Variant::Perfect,
        &point,
        &cal,
        &opts,
    )
    .unwrap();
    let rms = |v: &[(f64, f64)]| v.iter().map(|p| amp(p).powi(2)).sum::<f64>().sqrt();
    let ratio = rms(&orders(&perfect, 2, 1.0)) / rms(&orders(&fcm, 2, 1.0));
    // The same without the settling aids (damper, dynamometer, shooting): the transient's
    // remainder is what the perfect engine shows at order 1, and the aids are what remove it.
    let undamped = run_fcm(
        &spec,
        Params::Optimized,
        Variant::Perfect,
        &point,
        &cal,
        &RunOptions {
            settling_damping: 0.0,
            settling_speed_gain: 0.0,
            shooting_cycles: 0,
            ..opts
        },
    )
    .unwrap();
    let ratio_undamped = rms(&orders(&undamped, 2, 1.0)) / rms(&orders(&fcm, 2, 1.0));
    println!(
        "perfect over imperfect, order 1: {ratio:.5} (without the settling damper {ratio_undamped:.5})"
    );
    assert!(ratio < 0.1, "{ratio}");
    assert!(
        ratio < 0.2 * ratio_undamped,
        "{ratio} vs {ratio_undamped} undamped"
    );
}

/// The looser first half of the damped settling (`settle_rtol` 1e-6 while the settling
/// damper is at or above half its rate, then the run's 1e-8) leaves the settled state: ten
/// settling cycles (the last 3 shooting) and two analysed, the FCM's imperfect engine,
/// against the same run at 1e-8 throughout. Every channel's orders 0.5, 1, 2 and 3 agree
/// within 0.6 % of the channel's largest of them (measured 0.086 %), and the looser run
/// takes at least 10 % fewer steps (measured 4 282 against 5 161).
#[test]
fn the_looser_settling_leaves_the_settled_orders() {
    let run = fcm_imperfect();
    let base = RunOptions {
        settle_cycles: 10,
        cycles: 2,
        ..Default::default()
    };
    assert!(base.settle_rtol > base.rtol);
    let loose = run(&base);
    let tight = run(&RunOptions {
        settle_rtol: base.rtol,
        ..base
    });
    let worst = largest_order_difference(&loose, &tight, 2, &[0.5, 1.0, 2.0, 3.0]);
    let (s_loose, s_tight) = (loose.statistics.steps, tight.statistics.steps);
    println!(
        "largest order difference {:.3} %, steps {s_loose} against {s_tight}",
        100.0 * worst
    );
    assert!(worst < 6e-3, "{worst}");
    assert!(
        (s_loose as f64) < 0.9 * s_tight as f64,
        "{s_loose} vs {s_tight}"
    );
}
